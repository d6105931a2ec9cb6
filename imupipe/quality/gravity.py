"""Does the gyro agree with gravity? The integrated gyro between two still windows against the change of the
measured gravity direction.

At rest the accelerometer measures gravity, so the up direction in the sensor frame is known at the end of a
still window (``up_a``) and at the start of the next (``up_b``). The gyro, integrated over the movement between
them (``q_ab = prod_k Exp((omega_k - b) dt_k)``, the rotation of the sensor at ``b`` relative to the sensor at
``a``, with ``b`` the mean rate over both windows), predicts ``up_b = R(q_ab)^T up_a``. The disagreement is the
angle between the prediction and the measurement; only tilt is observable (a turn about the vertical leaves
``up`` unchanged). Clean MTw data agree within a few degrees. A reversed gyro axis (a left-handed gyro frame)
turns the sensor the wrong way about that axis, twice the tilt it should; a gyro in deg/s read as rad/s turns it
57 times too far, one in rad/s divided by 57 hardly at all: tens of degrees over a sit-to-stand.

When the data as read disagree, each candidate fix -- one axis reversed, the whole gyro in the other unit -- is
tried on the same movements; a candidate that brings the disagreement below ``fix_explains_rad`` while every
other one (and the data as read) stays above ``gyro_gravity_warn_rad`` explains the data unambiguously.

Cost: one pass over the movements' samples per candidate (numba), linear in the samples.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from imupipe.constants import DEG_PER_RAD, RAD_PER_DEG
from imupipe.fusion.kernels import quat_exp, quat_mul, quat_normalise
from imupipe.fusion.still import mask_of_runs
from imupipe.quality.params import QualityParams

#: Candidate fixes of the gyro: name -> factor per axis applied to the rate as read.
CANDIDATES: dict[str, tuple[float, float, float]] = {
    "x axis reversed": (-1.0, 1.0, 1.0),
    "y axis reversed": (1.0, -1.0, 1.0),
    "z axis reversed": (1.0, 1.0, -1.0),
    "all axes reversed": (-1.0, -1.0, -1.0),
    "deg/s read as rad/s": (RAD_PER_DEG,) * 3,
    "rad/s converted as if deg/s": (DEG_PER_RAD,) * 3,
}

#: Length of the stretch of a still window whose mean gravity direction anchors a movement [s].
ANCHOR_S = 0.25
#: Longest run of rows without a gyro sample inside a movement that is still integrated [s] (bridged linearly).
MAX_GAP_S = 0.25


@dataclass(frozen=True)
class GravityCheck:
    """The gyro against gravity for one sensor.

    Attributes:
        status: ``"checked"``; ``"no evidence"`` (no movement between two still windows turned the sensor by
            ``min_tilt_change_rad``); ``"no gyroscope"``; ``"no still windows"`` (fewer than two).
        movements: Movements used (between consecutive still windows, each turning the sensor enough).
        median_rad: Median disagreement over them [rad] (NaN unless checked).
        worst_rad: Largest disagreement [rad] (NaN unless checked).
        median_tilt_change_rad: Median change of the measured gravity direction over them [rad].
        candidates_rad: Candidate fix -> its median disagreement [rad], computed only when ``median_rad``
            exceeds the warning threshold; inf where the candidate cannot be judged (it would turn the sensor
            more than half a turn along every movement, where its prediction wraps).
        fits: The candidates within ``fix_explains_rad``, best first (several when the movements cannot tell
            them apart, e.g. a sensor turning about one axis only: that axis reversed or all axes reversed).
        explained_by: The candidate that explains the data unambiguously (the only fit, every other candidate
            beyond ``gyro_gravity_warn_rad``), or None.
    """

    status: str
    movements: int = 0
    median_rad: float = math.nan
    worst_rad: float = math.nan
    median_tilt_change_rad: float = math.nan
    candidates_rad: dict[str, float] = field(default_factory=dict)
    fits: tuple[str, ...] = ()
    explained_by: str | None = None


@njit(cache=True, nogil=True)
def _integrate(rate_rad_s, time_s, first, last, factor, out_wxyz):  # type: ignore[no-untyped-def]
    """For each movement m, the product of ``Exp(factor * rate[k] * dt_k)`` over rows ``first[m] + 1 ..
    last[m]`` (the rate of row k is the mean over the interval ending at it), written to ``out_wxyz[m]``."""
    for m in range(first.shape[0]):
        w, x, y, z = 1.0, 0.0, 0.0, 0.0
        for k in range(first[m] + 1, last[m] + 1):
            dt = time_s[k] - time_s[k - 1]
            ew, ex, ey, ez = quat_exp(
                factor[0] * rate_rad_s[k, 0] * dt,
                factor[1] * rate_rad_s[k, 1] * dt,
                factor[2] * rate_rad_s[k, 2] * dt,
            )
            w, x, y, z = quat_mul(w, x, y, z, ew, ex, ey, ez)
        out_wxyz[m, 0], out_wxyz[m, 1], out_wxyz[m, 2], out_wxyz[m, 3] = quat_normalise(w, x, y, z)


def _rotate_inverse(quat_wxyz: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R(q)^T v`` row by row for (M, 4) unit quaternions and (M, 3) vectors."""
    w, u = quat_wxyz[:, :1], -quat_wxyz[:, 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between unit vectors, row by row [rad] (atan2 form: accurate near 0 and pi)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1))


@njit(cache=True, nogil=True)
def _window_means(acc, lo, hi, out):  # type: ignore[no-untyped-def]
    """``out[m]``: the mean of the rows ``lo[m] .. hi[m] - 1`` of (N, 3) ``acc`` whose three values are finite,
    summed in row order (numpy's ``mean(axis=0)`` of those rows, bit for bit); NaN where no row is finite."""
    for m in range(lo.shape[0]):
        s0, s1, s2, count = 0.0, 0.0, 0.0, 0
        for k in range(lo[m], hi[m]):
            x, y, z = acc[k, 0], acc[k, 1], acc[k, 2]
            if math.isfinite(x) and math.isfinite(y) and math.isfinite(z):
                s0 += x
                s1 += y
                s2 += z
                count += 1
        if count == 0:
            out[m, 0], out[m, 1], out[m, 2] = math.nan, math.nan, math.nan
        else:
            out[m, 0], out[m, 1], out[m, 2] = s0 / count, s1 / count, s2 / count


def _unit_means(acc: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(M, 3) unit mean direction of the finite rows ``lo[m]:hi[m]`` of (N, 3) ``acc`` (NaN: no finite row)."""
    out = np.empty((lo.shape[0], 3))
    _window_means(acc, lo, hi, out)
    with np.errstate(invalid="ignore", divide="ignore"):
        return out / np.linalg.norm(out, axis=1, keepdims=True)


@njit(cache=True, nogil=True)
def _longest_missing(has, first, last, out_rows):  # type: ignore[no-untyped-def]
    """``out_rows[m]``: the longest run of rows without a sample (``has`` False) in rows ``first[m] ..
    last[m]`` (inclusive) [rows]."""
    for m in range(first.shape[0]):
        best, run = 0, 0
        for k in range(first[m], last[m] + 1):
            if has[k]:
                run = 0
            else:
                run += 1
                best = max(best, run)
        out_rows[m] = best


@njit(cache=True, nogil=True)
def _window_sums(x, first, last, out):  # type: ignore[no-untyped-def]
    """``out[m]``: the sum of ``x[first[m] + 1 .. last[m]]`` (inclusive), in row order."""
    for m in range(first.shape[0]):
        s = 0.0
        for k in range(first[m] + 1, last[m] + 1):
            s += x[k]
        out[m] = s


def _gaps_too_long(has: np.ndarray, time_s: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """(M,) True where the longest run of rows without a sample between rows ``first[m]`` and ``last[m]``,
    times the median step of those rows, exceeds :data:`MAX_GAP_S`.

    The median step lies between the trial's shortest and longest step, so it is computed (per movement) only
    where those two bounds do not already decide; on a regular time base that is a gap of exactly
    ``MAX_GAP_S`` of rows.
    """
    rows = np.zeros(first.shape[0], dtype=np.int64)
    if has.all() or first.size == 0:
        return rows > 0
    _longest_missing(has, first, last, rows)
    steps = np.diff(time_s)
    longest = rows.astype(float)
    too_long = longest * float(steps.min()) > MAX_GAP_S
    unsure = (longest * float(steps.max()) > MAX_GAP_S) & ~too_long
    for m in np.flatnonzero(unsure):
        a, b = int(first[m]), int(last[m])
        too_long[m] = longest[m] * float(np.median(steps[a:b])) > MAX_GAP_S
    return too_long


def _anchors(runs: np.ndarray, inset: int, span: int, *, at_end: bool) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``(lo, hi)`` of each still window's anchor (``runs`` (M, 2) ``(start, stop)``): ``span`` rows ending
    ``inset`` rows before its end (``at_end``) or starting ``inset`` rows after its start, shrunk to the window's
    middle when it is short."""
    start, stop = runs[:, 0], runs[:, 1]
    length = stop - start
    ins = np.minimum(inset, np.maximum(0, (length - 1) // 3))
    spn = np.maximum(1, np.minimum(span, length - 2 * ins))
    return (stop - ins - spn, stop - ins) if at_end else (start + ins, start + ins + spn)


def _bridged(time_s: np.ndarray, rate: np.ndarray, has: np.ndarray) -> np.ndarray:
    """The rate with rows lacking a sample interpolated linearly in time (0 where nothing is known)."""
    if has.all():
        return rate
    out = np.where(has[:, None], rate, 0.0)
    if has.any():
        for i in range(3):
            out[~has, i] = np.interp(time_s[~has], time_s[has], rate[has, i])
    return out


def check_gyro_against_gravity(
    time_s: np.ndarray,
    valid: np.ndarray,
    acc_in_sensor_mps2: np.ndarray,
    gyr_in_sensor_rad_s: np.ndarray | None,
    runs: tuple[tuple[int, int], ...],
    params: QualityParams,
    *,
    dt_s: float | None = None,
) -> GravityCheck:
    """Compare the integrated gyro with the change of the gravity direction over each movement between
    consecutive still windows (see the module docstring).

    Args:
        time_s: (N,) increasing sample times [s].
        valid: (N,) True where the row holds a sample.
        acc_in_sensor_mps2: (N, 3) specific force in the sensor frame [m/s^2].
        gyr_in_sensor_rad_s: (N, 3) angular rate in the sensor frame as read [rad/s], or None.
        runs: The sensor's still windows (:func:`imupipe.quality.rest.rest_windows`), in time order.
        params: Thresholds.
        dt_s: The median step of ``time_s`` [s], when the caller has it (None: computed).
    """
    if gyr_in_sensor_rad_s is None:
        return GravityCheck("no gyroscope")
    if len(runs) < 2:
        return GravityCheck("no still windows")
    t = np.asarray(time_s, dtype=float)
    acc = np.asarray(acc_in_sensor_mps2, dtype=float)
    gyr = np.asarray(gyr_in_sensor_rad_s, dtype=float)
    has = np.asarray(valid, dtype=bool) & np.isfinite(gyr).all(axis=1)
    rate = _bridged(t, gyr, has)
    if dt_s is None:
        dt_s = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    # The still test lags the motion by about half its smoothing: each window's anchor is a short stretch ending
    # that far inside it (at its middle when the window is short), where the sensor has not started moving.
    inset = max(1, int(round(0.5 * params.still_smoothing_s / dt_s)))
    span = max(1, int(round(ANCHOR_S / dt_s)))
    run_rows = np.asarray(runs, dtype=np.int64).reshape(-1, 2)
    still_rows = np.flatnonzero(mask_of_runs(t.size, run_rows) & has)
    # the gyro's rate at rest; the median, as the windows' ends catch the start and end of the movements
    bias = np.median(gyr[still_rows], axis=0) if still_rows.size else np.zeros(3)
    # one movement between each still window's tail anchor and the next window's head anchor
    tail = _anchors(run_rows[:-1], inset, span, at_end=True)
    head = _anchors(run_rows[1:], inset, span, at_end=False)
    ia, ib = (tail[0] + tail[1]) // 2, (head[0] + head[1]) // 2
    keep = ~(t[ib] - t[ia] > params.max_movement_s)
    keep[keep] = ~_gaps_too_long(has, t, ia[keep], ib[keep])
    if not keep.any():
        return GravityCheck("no evidence")
    f, la = np.ascontiguousarray(ia[keep]), np.ascontiguousarray(ib[keep])
    ua = _unit_means(acc, tail[0][keep], tail[1][keep])
    ub = _unit_means(acc, head[0][keep], head[1][keep])
    corrected = rate - bias

    def disagreement(factor: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
        q = np.empty((f.size, 4))
        _integrate(corrected, t, f, la, np.asarray(factor, dtype=float), q)
        turned = 2.0 * np.arctan2(np.linalg.norm(q[:, 1:], axis=1), np.abs(q[:, 0]))
        return _angle(_rotate_inverse(q, ua), ub), turned

    # Angle the gyro as read turns through along each movement (its path, not the net rotation) [rad]
    step = np.linalg.norm(corrected, axis=1) * np.concatenate([[0.0], np.diff(t)])
    path = np.empty(f.size)
    _window_sums(step, f, la, path)

    tilt = _angle(ua, ub)
    as_read, turned = disagreement((1.0, 1.0, 1.0))
    evidence = (tilt >= params.min_tilt_change_rad) | (turned >= params.min_tilt_change_rad)
    if not evidence.any():
        return GravityCheck("no evidence")
    median = float(np.median(as_read[evidence]))
    out = GravityCheck(
        "checked",
        movements=int(evidence.sum()),
        median_rad=median,
        worst_rad=float(np.max(as_read[evidence])),
        median_tilt_change_rad=float(np.median(tilt[evidence])),
    )
    if median <= params.gyro_gravity_warn_rad:
        return out
    candidates = {}
    for name, fac in CANDIDATES.items():
        # A candidate that turns the sensor further than the data as read is judged only on the movements it turns
        # through at most half a turn: beyond, its prediction wraps and can land near the truth by chance.
        usable = evidence & (max(abs(v) for v in fac) * path <= math.pi) if max(fac) > 1.0 else evidence
        candidates[name] = float(np.median(disagreement(fac)[0][usable])) if usable.any() else math.inf
    fits = tuple(
        sorted((n for n, v in candidates.items() if v <= params.fix_explains_rad), key=candidates.__getitem__)
    )
    others_far = all(v > params.gyro_gravity_warn_rad for n, v in candidates.items() if n not in fits)
    return dataclasses.replace(
        out,
        candidates_rad=candidates,
        fits=fits,
        explained_by=fits[0] if len(fits) == 1 and others_far else None,
    )
