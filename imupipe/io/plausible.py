"""Samples no sensor can produce: masked as invalid, counted and named, never allowed to lose a whole trial.

A single corrupted row (a bit flip, a cut write, ``Gyr_X = 1e300``) would otherwise run through the Kalman filter and
leave every later orientation NaN. Each reader calls :func:`mask_implausible` on the signal blocks of one file: the
rows where a value is infinite, beyond any wearable IMU's range, or where an on-board orientation is not a rotation
have all their signals set to NaN; the trial then treats them as absent samples (``valid = False``).

The limits are generous on purpose (about ten times the range of an Xsens MTw): they catch corruption, not hard
motion.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, MutableMapping, Sequence
from pathlib import Path

import numpy as np

from imupipe.errors import InputFormatError

#: Largest plausible |specific force| component [m/s^2]: ~200 g (MTw range 160 m/s^2; high-g IMUs 200 g).
MAX_ABS_ACC_MPS2 = 2000.0
#: Largest plausible |angular rate| component [rad/s]: ~11,500 deg/s (MTw range 2000 deg/s = 34.9 rad/s).
MAX_ABS_GYR_RAD_S = 200.0
#: Largest plausible |magnetic field| component [a.u., Gauss or raw counts of an "arbitrary" unit].
MAX_ABS_MAG_AU = 1e6
#: Largest | |q| - 1 | of an on-board quaternion still taken for a rotation [-] (MT Manager writes 6 decimals).
QUAT_NORM_TOL = 2e-2

#: Block name -> (limit, unit, label of its columns) for the limit checks.
_LIMITS = {
    "Acc": (MAX_ABS_ACC_MPS2, "m/s^2", ("Acc_X", "Acc_Y", "Acc_Z")),
    "Gyr": (MAX_ABS_GYR_RAD_S, "rad/s", ("Gyr_X", "Gyr_Y", "Gyr_Z")),
    "Mag": (MAX_ABS_MAG_AU, "a.u.", ("Mag_X", "Mag_Y", "Mag_Z")),
}


def implausible_rows(
    blocks: MutableMapping[str, np.ndarray], labels: Mapping[str, Sequence[str]] | None = None
) -> tuple[np.ndarray, str | None]:
    """Rows of the ``Acc``/``Gyr``/``Mag`` blocks ((N, 3) each, in m/s^2, rad/s, a.u.) with an infinite or
    out-of-range value, and a description of the first one (``"Gyr_X = 1e+300 beyond +-200 rad/s"``, the column
    named by ``labels[block]`` when given, else Xsens' name), or None. NaN is missing, not implausible."""
    bad_any: np.ndarray | None = None
    first: tuple[int, str] | None = None
    for name, (limit, unit, xsens_labels) in _LIMITS.items():
        block = blocks.get(name)
        names = tuple((labels or {}).get(name, xsens_labels))
        if block is None:
            continue
        # The common case, decided without a temporary (fmax / fmin skip NaN, keep inf): max |value| <= limit.
        with np.errstate(invalid="ignore"):
            top, bottom = (
                np.fmax.reduce(block, axis=None, initial=-np.inf),
                np.fmin.reduce(block, axis=None, initial=np.inf),
            )
        if max(top, -bottom) <= limit:
            continue
        with np.errstate(invalid="ignore"):
            bad = np.abs(block) > limit  # +-inf included; NaN compares False
        rows = np.flatnonzero(bad.any(axis=1))
        if rows.size == 0:
            continue
        row = int(rows[0])
        col = int(np.flatnonzero(bad[row])[0])
        if first is None or row < first[0]:
            first = (row, f"{names[col]} = {block[row, col]:g} beyond +-{limit:g} {unit}")
        bad_any = bad.any(axis=1) if bad_any is None else bad_any | bad.any(axis=1)
    if bad_any is None:
        return np.zeros(0, dtype=np.intp), None
    return np.flatnonzero(bad_any), first[1] if first is not None else None


def mask_rows(
    p: Path,
    blocks: MutableMapping[str, np.ndarray],
    rows: np.ndarray,
    what: str,
    line_of: Callable[[int], int] | None,
) -> str:
    """Set ``rows`` of every block to NaN; the warning naming the file, the first line and the count."""
    for block in blocks.values():
        block[rows] = np.nan
    where = f"line {line_of(int(rows[0]))}" if line_of is not None else f"row {int(rows[0]) + 1}"
    return f"{p}: {where}: {what}; {rows.size} row(s) masked as invalid"


def not_unit_quaternion_rows(quat: np.ndarray) -> tuple[np.ndarray, int]:
    """Rows of (N, 4) quaternions whose norm is off 1 by more than :data:`QUAT_NORM_TOL` (NaN rows are missing,
    not counted), and the number of rows that hold a value."""
    with np.errstate(invalid="ignore", over="ignore"):
        norm2 = np.einsum("ij,ij->i", quat, quat)
        holds = ~np.isnan(norm2)
        off = np.abs(np.subtract(norm2, 1.0, out=norm2), out=norm2)  # | |q|^2 - 1 |, in place: no temporaries
        bad = np.flatnonzero(~(off <= QUAT_NORM_TOL) & holds)
    return bad, int(np.count_nonzero(holds))


def unit_quaternion_check(quat: np.ndarray | None, where: Callable[[int], str], what: str) -> np.ndarray:
    """The rows of (N, 4) orientation columns that are not a rotation (to be masked), or an
    :class:`~imupipe.errors.InputFormatError` when they are at least half of the rows that hold a value: then the
    columns are not quaternions at all (a wrong mapping, Euler angles) rather than a few corrupt samples.

    Args:
        quat: (N, 4) ``w, x, y, z`` values or None (no orientation columns: no row is bad).
        where: Row index -> the message's location prefix, e.g. ``"<file>: line 12"``.
        what: The columns and the finding, e.g. ``"sensor imu1: columns qw, qx, qy, qz are not a unit quaternion"``.
    """
    if quat is None:
        return np.zeros(0, dtype=np.intp)
    bad, finite = not_unit_quaternion_rows(quat)
    if bad.size and 2 * bad.size >= finite:
        raise InputFormatError(f"{where(int(bad[0]))}: {what} ({bad.size} of {finite} rows)")
    return bad


def mask_record(
    p: Path,
    blocks: MutableMapping[str, np.ndarray],
    quat: np.ndarray | None,
    quat_bad: np.ndarray,
    line_of: Callable[[int], int] | None,
    *,
    who: str = "",
    labels: Mapping[str, Sequence[str]] | None = None,
) -> tuple[np.ndarray, list[str]]:
    """Mask one sensor's impossible rows: ``quat_bad`` (orientation rows that are not a rotation) and the rows of
    ``blocks`` (``Acc``/``Gyr``/``Mag``) with an infinite or out-of-range value. Every signal of a masked row is
    set to NaN in place (``quat`` too). Returns the sorted masked rows and one warning per cause, each naming the
    file, the first line and the count (``who``, e.g. ``"sensor imu1: "``, prefixes the cause)."""
    warnings: list[str] = []
    masked = [np.zeros(0, dtype=np.intp), quat_bad.astype(np.intp)]
    if quat_bad.size:
        warnings.append(mask_rows(p, {}, quat_bad, f"{who}orientation is not a rotation", line_of))
    rows, what = implausible_rows(blocks, labels)
    if rows.size:
        warnings.append(mask_rows(p, {}, rows, f"{who}{what}", line_of))
        masked.append(rows)
    masked_rows = np.unique(np.concatenate(masked))
    if masked_rows.size:
        for block in blocks.values():
            block[masked_rows] = np.nan
        if quat is not None:
            quat[masked_rows] = np.nan
    return masked_rows, warnings
