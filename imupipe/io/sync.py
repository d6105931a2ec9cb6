"""Packet counters and the common time base: 16-bit unwrap, alignment of sensors, gap reports, placement.

Equal counter values across the sensors of one Awinda station are the same sample instant, so a sensor's rows are
placed on the common time base by counter, never by row: row ``k`` of the common span holds counter ``lo + k``;
counters absent from the file (dropped packets) are NaN rows with ``valid = False``, or, for gaps of at most
``max_interp_gap`` packets, interpolated (linear; slerp for quaternions) and marked ``interpolated``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from imupipe.errors import XsensFormatError
from imupipe.io.record import SIGNALS
from imupipe.io.streams import SensorGapReport, SyncedSensor
from imupipe.rotations import rotation_from_wxyz, wxyz_from_rotation

if TYPE_CHECKING:
    from imupipe.io.record import PlacedSignals, SensorRecord

__all__ = [
    "SIGNALS",
    "align_counters",
    "counter_from_column",
    "gap_report",
    "synced_sensor",
    "unwrap_counter",
]


class _Lines(Protocol):
    def __getitem__(self, row: int) -> int: ...


def unwrap_counter(p: Path, raw: np.ndarray, lines: np.ndarray | _Lines) -> np.ndarray:
    """Unwrap a 16-bit counter: a step is the difference modulo 65536 taken in [-32768, 32767]; it must be > 0.

    A drop of more than 32768 followed by counting upward is a wrap; a smaller drop (or a repeat) is an error.
    """
    step = np.diff(raw)
    if step.size == 0 or (step.min() > 0 and step.max() <= 32767):
        return raw.astype(np.int64)  # no wrap: the counters themselves (a copy)
    step = ((step + 32768) % 65536) - 32768
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0])
        what = "repeats" if step[i] == 0 else "jumps backwards (not a 16-bit wrap)"
        raise XsensFormatError(
            f"{p}: line {lines[i + 1]}: PacketCounter {what}: {int(raw[i])} then {int(raw[i + 1])}"
        )
    return np.concatenate([raw[:1], raw[0] + np.cumsum(step)]).astype(np.int64)


def counter_from_column(
    p: Path, name: str, values: np.ndarray, lines: np.ndarray | _Lines
) -> tuple[np.ndarray, np.ndarray]:
    """(raw 16-bit counters as int64, unwrapped counters) from the parsed counter column.

    Raises:
        XsensFormatError: A counter that is empty, not an integer 0-65535, repeated or running backwards.
    """
    in_range = (values >= 0) & (values <= 65535)  # False on NaN
    counter_raw = values.astype(np.int64) if in_range.all() else None
    if counter_raw is None or not np.array_equal(counter_raw, values):
        bad = np.flatnonzero(~in_range | (values != np.round(values)))
        i = int(bad[0])
        raise XsensFormatError(f"{p}: line {lines[i]}: {name} must be an integer 0-65535, got {values[i]}")
    return counter_raw, unwrap_counter(p, counter_raw, lines)


def align_counters(records: Sequence[SensorRecord]) -> list[np.ndarray]:
    """Unwrapped counters of all sensors on one axis: each 16-bit counter's start is put within half a wrap of the
    first such file's; counters from a time column (``counter_wraps`` False) are already on one axis."""
    wrapping = [r for r in records if r.counter_wraps]
    ref = int(wrapping[0].counter[0]) if wrapping else 0
    out = []
    for r in records:
        shift = round((ref - int(r.counter[0])) / 65536.0) * 65536 if r.counter_wraps else 0
        out.append(r.counter + shift if shift else r.counter)
    return out


def gap_report(rec: SensorRecord, counter: np.ndarray) -> SensorGapReport:
    """First/last counter, dropped packets and gaps of one sensor (``counter``: its rows' counters on the trial's
    axis, masked rows included: they are in the file, not dropped)."""
    step = np.diff(counter)
    at = np.flatnonzero(step > 1)
    gaps = tuple(zip(counter[at].tolist(), counter[at + 1].tolist(), (step[at] - 1).tolist(), strict=True))
    return SensorGapReport(
        device_id=rec.device_id,
        path=rec.path,
        rows=rec.n_rows,
        first_counter=int(counter[0]),
        last_counter=int(counter[-1]),
        dropped_packets=int(np.sum(step[at] - 1)),
        gaps=gaps,
        columns=rec.columns,
        device_id_source=rec.device_id_source,
        masked_rows=int(rec.masked_rows.size),
        timing=dict(rec.timing),
    )


def _interpolate(values: np.ndarray, present: np.ndarray, fill: np.ndarray, quat: bool) -> np.ndarray:
    """Fill rows ``fill`` of ``values`` (M, k) from the nearest present rows on each side (linear / slerp)."""
    out = values.copy()
    idx = np.flatnonzero(present)
    target = np.flatnonzero(fill)
    hi = np.searchsorted(idx, target)
    left, right = idx[hi - 1], idx[hi]
    frac = ((target - left) / (right - left))[:, None]
    if not quat:
        out[target] = (1.0 - frac) * values[left] + frac * values[right]
        return out
    ok = np.all(np.isfinite(values[left]), axis=1) & np.all(np.isfinite(values[right]), axis=1)
    r0, r1 = rotation_from_wxyz(values[left[ok]]), rotation_from_wxyz(values[right[ok]])
    delta = (r0.inv() * r1).as_rotvec()
    out[target[ok]] = wxyz_from_rotation(r0 * type(r0).from_rotvec(delta * frac[ok]))
    out[target[~ok]] = np.nan
    return out


def _short_gaps(counter: np.ndarray, max_gap: int) -> np.ndarray:
    """(last - first + 1,) True on the counters missing in gaps of at most ``max_gap`` packets."""
    first = int(counter[0])
    fill = np.zeros(int(counter[-1]) - first + 1, dtype=bool)
    if max_gap > 0:
        step = np.diff(counter)
        for i in np.flatnonzero((step > 1) & (step - 1 <= max_gap)):
            fill[counter[i] - first + 1 : counter[i + 1] - first] = True
    return fill


def synced_sensor(
    rec: SensorRecord, counter: np.ndarray, lo: int, hi: int, max_interp_gap: int
) -> SyncedSensor:
    """One sensor's signals on the common span ``lo..hi`` (counters on the trial's axis, from
    :func:`align_counters`).

    A record with :attr:`~imupipe.io.record.SensorRecord.placed` signals is cropped (its absent rows set to NaN),
    not gathered: the same values."""
    first = int(counter[0])
    fill = _short_gaps(counter, max_interp_gap)
    present = np.zeros(fill.size, dtype=bool)
    present[counter - first] = True
    crop = slice(lo - first, hi - first + 1)
    valid = present[crop].copy()
    if rec.placed is not None:
        signals = _cropped(rec, rec.placed, counter, lo, hi, fill, present, valid)
    else:
        signals = _gathered(rec, counter, lo, hi, fill, present, valid)
    return SyncedSensor(
        device_id=rec.device_id,
        valid=valid,
        interpolated=fill[crop].copy(),
        acc_in_sensor_mps2=signals["acc_in_sensor_mps2"],
        gyr_in_sensor_rad_s=signals["gyr_in_sensor_rad_s"],
        mag_in_sensor_au=signals["mag_in_sensor_au"],
        global_from_sensor_quat_wxyz=signals["global_from_sensor_quat_wxyz"],
    )


def _gathered(
    rec: SensorRecord,
    counter: np.ndarray,
    lo: int,
    hi: int,
    fill: np.ndarray,
    present: np.ndarray,
    valid: np.ndarray,
) -> dict[str, np.ndarray | None]:
    """The span's rows of a record's per-row signals (``fill``, ``present``: on the record's counters from
    ``counter[0]``; ``valid``: on the span)."""
    n, first = hi - lo + 1, int(counter[0])
    i0, i1 = int(np.searchsorted(counter, lo)), int(np.searchsorted(counter, hi, side="right"))
    crop = slice(lo - first, hi - first + 1)
    contiguous = i1 - i0 == n  # every counter of the common span present: use the rows themselves
    interpolating = not contiguous and bool(fill.any())
    if not contiguous and not interpolating:
        # Row k of the span takes file row source[k]; absent rows are then set to NaN. One gather per signal.
        source = np.zeros(n, dtype=np.intp)
        source[counter[i0:i1] - lo] = np.arange(i0, i1)
        absent = np.flatnonzero(~valid)
    signals: dict[str, np.ndarray | None] = {}
    for name in SIGNALS:
        values = getattr(rec, name)
        if values is None:
            signals[name] = None
        elif contiguous:
            signals[name] = values[i0:i1]
        elif interpolating:
            full = np.full((fill.size, values.shape[1]), np.nan)
            full[counter - first] = values
            signals[name] = _interpolate(full, present, fill, quat=name.endswith("quat_wxyz"))[crop]
        else:
            placed = values.take(source, axis=0)
            placed[absent] = np.nan
            signals[name] = placed
    return signals


def _cropped(
    rec: SensorRecord,
    placed: PlacedSignals,
    counter: np.ndarray,
    lo: int,
    hi: int,
    fill: np.ndarray,
    present: np.ndarray,
    valid: np.ndarray,
) -> dict[str, np.ndarray | None]:
    """The span of signals on the record's counter axis: a slice of them, absent rows (no row in the file,
    masked) NaN, short gaps interpolated as for rows."""
    first = int(counter[0])
    row0 = placed.first_counter + first - int(rec.counter[0])  # counter of placed row 0 on the trial's axis
    crop = slice(lo - first, hi - first + 1)
    interpolating = bool(fill[crop].any())
    absent = np.flatnonzero(~valid)  # set to NaN by index: a few hundred rows of 60,000, not a mask pass each
    signals: dict[str, np.ndarray | None] = {}
    for name in SIGNALS:
        values = getattr(placed, name)
        if values is None:
            signals[name] = None
        elif interpolating:
            full = values[first - row0 : first - row0 + fill.size].copy()
            full[~present] = np.nan
            signals[name] = _interpolate(full, present, fill, quat=name.endswith("quat_wxyz"))[crop]
        else:
            span = values[lo - row0 : hi - row0 + 1]
            if absent.size:
                span[absent] = np.nan  # NaN as the gather of rows writes it (an empty row's may carry a sign)
            signals[name] = span
    return signals
