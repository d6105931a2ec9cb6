"""Static-pose detection: the upright stance at the start of a trial, common to every sensor.

A sample is *still* when, for every sensor, the angular rate norm (raw gyro; from the orientations, the tilt
rate only, so that heading drift does not count as motion; moving average over ``static_smoothing_s``) is below ``static_gyro_max_rad_s`` and, where accelerometers are given, the specific
force norm is within ``static_acc_tol_mps2`` of g. The static window is the first still run of at least
``static_min_duration_s`` that starts within ``static_search_s`` of the first sample (the subject stands still at
the start, seed 004 §6.3.2), or the explicit ``static_window_s = (start_s, end_s)``. Each sensor's vertical in its
own frame is the average over the window of ``R_world_from_sensor^T e_z`` (the fused orientation's own vertical,
so a constant tilt error of the filter cancels between calibration and angles).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import GRAVITY_MPS2
from ..errors import CalibrationError
from .params import AnglesParams


@dataclass(frozen=True)
class StaticWindow:
    """The static-pose window on the common time base.

    Attributes:
        start_index: First sample of the window.
        stop_index: One past the last sample.
        start_s: Time of the first sample [s].
        end_s: Time of the last sample [s].
        source: ``"detected"`` or ``"params"``.
    """

    start_index: int
    stop_index: int
    start_s: float
    end_s: float
    source: str


def angular_rate_in_sensor(
    time_s: np.ndarray, world_from_sensor: Rotation, half_width: int = 1, valid: np.ndarray | None = None
) -> np.ndarray:
    """Angular rate of the sensor relative to the world, in the sensor frame [rad/s], (N, 3), from orientations.

    The rotation vector of ``R_{k-h}^T R_{k+h}`` over ``t_{k+h} - t_{k-h}`` (h = ``half_width`` samples,
    shrinking at the ends): a central difference that also low-passes white orientation noise. Samples whose
    difference involves an invalid orientation (``valid`` False, or a non-finite quaternion) are NaN.
    """
    t = np.asarray(time_s, dtype=float)
    n = t.shape[0]
    out = np.full((n, 3), np.nan)
    if n < 2:
        return out
    q = world_from_sensor.as_quat()
    ok = np.all(np.isfinite(q), axis=1)
    if valid is not None:
        ok &= np.asarray(valid, dtype=bool)
    rot = Rotation.from_quat(np.where(ok[:, None], q, np.array([0.0, 0.0, 0.0, 1.0])))
    k = np.arange(n)
    lo = np.maximum(k - max(1, half_width), 0)
    hi = np.minimum(k + max(1, half_width), n - 1)
    out = (rot[lo].inv() * rot[hi]).as_rotvec() / (t[hi] - t[lo])[:, None]
    out[~(ok[lo] & ok[hi])] = np.nan
    return out


def tilt_rate_in_sensor(
    time_s: np.ndarray, world_from_sensor: Rotation, half_width: int = 1, valid: np.ndarray | None = None
) -> np.ndarray:
    """Rate at which the world vertical moves in the sensor frame [rad/s], (N,): the tilt part of the angular
    rate only, blind to rotations about the vertical (heading drift, magnetic disturbances, turning)."""
    t = np.asarray(time_s, dtype=float)
    n = t.shape[0]
    if n < 2:
        return np.full(n, np.nan)
    q = world_from_sensor.as_quat()
    ok = np.all(np.isfinite(q), axis=1)
    if valid is not None:
        ok &= np.asarray(valid, dtype=bool)
    rot = Rotation.from_quat(np.where(ok[:, None], q, np.array([0.0, 0.0, 0.0, 1.0])))
    up = rot.inv().apply(np.array([0.0, 0.0, 1.0]))
    k = np.arange(n)
    lo = np.maximum(k - max(1, half_width), 0)
    hi = np.minimum(k + max(1, half_width), n - 1)
    chord = np.linalg.norm(up[hi] - up[lo], axis=1)
    out = 2.0 * np.arcsin(np.clip(0.5 * chord, 0.0, 1.0)) / (t[hi] - t[lo])
    out[~(ok[lo] & ok[hi])] = np.nan
    return out


def _moving_average(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average of (N,) over the finite samples of each window (NaN where a window has none)."""
    x = np.asarray(x, dtype=float)
    fin = np.isfinite(x)
    if width <= 1:
        return np.where(fin, x, np.nan)
    kernel = np.ones(width)
    total = np.convolve(np.where(fin, x, 0.0), kernel, mode="same")
    count = np.convolve(fin.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1.0), np.nan)


def still_mask(
    rate_s: float,
    gyro_norm_by_sensor: dict[str, np.ndarray],
    acc_norm_by_sensor: dict[str, np.ndarray] | None,
    params: AnglesParams,
) -> np.ndarray:
    """(N,) True where every sensor is still (see the module docstring)."""
    width = max(1, int(round(params.static_smoothing_s * rate_s)))
    masks = []
    for norm in gyro_norm_by_sensor.values():
        masks.append(_moving_average(np.asarray(norm, dtype=float), width) < params.static_gyro_max_rad_s)
    for norm in (acc_norm_by_sensor or {}).values():
        dev = _moving_average(np.abs(np.asarray(norm, dtype=float) - GRAVITY_MPS2), width)
        masks.append(dev < params.static_acc_tol_mps2)
    return np.logical_and.reduce(masks)


def find_static_window(
    time_s: np.ndarray,
    gyro_norm_by_sensor: dict[str, np.ndarray],
    acc_norm_by_sensor: dict[str, np.ndarray] | None,
    params: AnglesParams,
) -> StaticWindow:
    """The static-pose window (explicit from params or detected).

    Args:
        time_s: (N,) common time base [s].
        gyro_norm_by_sensor: Name -> (N,) angular rate norm [rad/s] (NaN where missing).
        acc_norm_by_sensor: Name -> (N,) specific force norm [m/s^2], or None (not used).
        params: Thresholds (``static_*``).

    Raises:
        CalibrationError: No still run long enough (or the explicit window holds no sample).
    """
    t = np.asarray(time_s, dtype=float)
    if t.shape[0] < 2:
        raise CalibrationError(f"static pose: only {t.shape[0]} samples; need a standing-still period")
    if params.static_window_s is not None:
        start_s, end_s = params.static_window_s
        idx = np.flatnonzero((t >= start_s) & (t <= end_s))
        if idx.size < 2:
            raise CalibrationError(
                f"static pose: static_window_s=({start_s}, {end_s}) holds {idx.size} samples of a trial spanning "
                f"{t[0]:.2f}..{t[-1]:.2f} s"
            )
        return StaticWindow(int(idx[0]), int(idx[-1]) + 1, float(t[idx[0]]), float(t[idx[-1]]), "params")
    rate_s = 1.0 / float(np.median(np.diff(t)))
    still = still_mask(rate_s, gyro_norm_by_sensor, acc_norm_by_sensor, params)
    need = int(np.ceil(params.static_min_duration_s * rate_s))
    edges = np.diff(np.concatenate([[0], still.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)
    for a, b in zip(starts, stops, strict=True):
        if t[a] - t[0] > params.static_search_s:
            break
        if b - a >= need:
            return StaticWindow(int(a), int(b), float(t[a]), float(t[b - 1]), "detected")
    longest = float(np.max(stops - starts) / rate_s) if starts.size else 0.0
    raise CalibrationError(
        f"static pose: no still period of {params.static_min_duration_s:.2f} s within the first "
        f"{params.static_search_s:.1f} s (longest still run {longest:.2f} s with gyro < "
        f"{params.static_gyro_max_rad_s} rad/s, |acc|-g < {params.static_acc_tol_mps2} m/s^2); give "
        "static_window_s"
    )


def vertical_in_sensor(
    world_from_sensor: Rotation, window: StaticWindow, valid: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """The world vertical (up) in the sensor frame averaged over the valid samples of the window, and its RMS
    spread [rad].

    Raises:
        CalibrationError: No valid orientation in the window.
    """
    sl = slice(window.start_index, window.stop_index)
    part = world_from_sensor.as_quat()[sl]
    ok = np.all(np.isfinite(part), axis=1)
    if valid is not None:
        ok &= np.asarray(valid, dtype=bool)[sl]
    if not ok.any():
        raise CalibrationError(
            f"static pose: no valid orientation in the static window {window.start_s:.2f}..{window.end_s:.2f} s"
        )
    up = Rotation.from_quat(part[ok]).inv().apply(np.array([0.0, 0.0, 1.0]))
    mean = up.mean(axis=0)
    mean /= np.linalg.norm(mean)
    spread = float(np.sqrt(np.mean(np.arccos(np.clip(up @ mean, -1.0, 1.0)) ** 2)))
    return mean, spread
