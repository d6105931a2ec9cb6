"""How far a sensor moves between two instants at rest: its acceleration in the world, integrated twice.

The accelerometer measures the specific force ``f = R^T (a - g)`` in the sensor frame (``g = -9.81 e_z`` m/s^2).
With the fused orientation ``R = world_from_sensor`` the sensor origin's acceleration in the world is
``a = R f + g``; its tilt is accurate (gravity is observed), its heading is the fusion's (shared magnetic north in
9-axis fusion, arbitrary per sensor in 6-axis fusion), so a horizontal displacement is expressed in that sensor's
own heading frame. Between two instants at which the sensor is at rest (a still run, a standing turn-round, the
seated moment of a chair rise), :func:`displacement_m` integrates ``a`` to a velocity, removes the straight line
that makes it zero at both ends (that is what rest means; it cancels a constant acceleration error exactly:
accelerometer bias, the leak of g through a constant tilt error), and integrates again.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..constants import GRAVITY_MPS2


def acceleration_in_world(
    world_from_sensor: Rotation, acc_in_sensor_mps2: np.ndarray, valid: np.ndarray | None = None
) -> np.ndarray:
    """(N, 3) acceleration of the sensor origin in the world [m/s^2], ``R f - g e_z``, from the specific force
    ``f`` (N, 3) [m/s^2] in the sensor frame; NaN rows where the force or the orientation is invalid."""
    f = np.asarray(acc_in_sensor_mps2, dtype=float)
    a = world_from_sensor.apply(np.nan_to_num(f))
    a[:, 2] -= GRAVITY_MPS2
    ok = np.all(np.isfinite(f), axis=1)
    if valid is not None:
        ok &= np.asarray(valid, dtype=bool)
    a[~ok] = np.nan
    return a


def vertical_acceleration_in_world(
    world_from_sensor: Rotation, acc_in_sensor_mps2: np.ndarray, valid: np.ndarray | None = None
) -> np.ndarray:
    """(N,) upward acceleration of the sensor origin in the world [m/s^2]: ``e_z . (R_world_from_sensor f) - g``
    from the specific force ``f`` (N, 3) [m/s^2]; NaN where the force or the orientation is invalid."""
    return acceleration_in_world(world_from_sensor, acc_in_sensor_mps2, valid)[:, 2]


def displacement_m(time_s: np.ndarray, acc_mps2: np.ndarray, start_index: int, stop_index: int) -> np.ndarray:
    """Displacement [m] from sample ``start_index`` to ``stop_index - 1`` of a point at rest at both, from its
    acceleration (N,) or (N, k) [m/s^2] (module docstring).

    Trapezoidal integration to a velocity, minus the straight line that makes it zero at both ends, then to a
    displacement. Missing samples are interpolated; NaN (per column) when fewer than half the samples are finite.

    Returns:
        A float for (N,) input, else a (k,) array.
    """
    t = np.asarray(time_s, dtype=float)[start_index:stop_index]
    acc = np.asarray(acc_mps2, dtype=float)
    cols = (
        acc[start_index:stop_index].reshape(t.size, -1)
        if acc.ndim == 2
        else acc[start_index:stop_index, None]
    )
    out = np.full(cols.shape[1], np.nan)
    for j in range(cols.shape[1]):
        vel = _rest_to_rest_velocity(t, cols[:, j])
        if vel is not None:
            out[j] = float(np.sum(_displacement_steps(t, vel)))
    return out if acc.ndim == 2 else float(out[0])  # type: ignore[return-value]


def _rest_to_rest_velocity(t: np.ndarray, acc_mps2: np.ndarray) -> np.ndarray | None:
    """(M,) velocity [m/s] from (M,) acceleration, zero at both ends (the trapezoidal integral minus its straight
    line); missing samples interpolated; None when fewer than half are finite."""
    fin = np.isfinite(acc_mps2)
    if t.size < 3 or fin.sum() < max(3, t.size // 2):
        return None
    a = np.interp(t, t[fin], acc_mps2[fin])
    vel = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    vel -= vel[-1] * (t - t[0]) / (t[-1] - t[0])
    return vel


def _displacement_steps(t: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """(M - 1,) displacement over each sample interval [m]: the trapezoid of the velocity (m/s) over ``t`` [s]."""
    return 0.5 * (vel[1:] + vel[:-1]) * np.diff(t)


def height_change_m(
    time_s: np.ndarray, vertical_acc_mps2: np.ndarray, start_index: int, stop_index: int
) -> float:
    """Height change [m] of a sensor from sample ``start_index`` to ``stop_index - 1``, at rest at both, from its
    upward acceleration (N,) [m/s^2] (:func:`displacement_m`); NaN when fewer than half the samples are finite."""
    return float(displacement_m(time_s, vertical_acc_mps2, start_index, stop_index))


def one_way_height_change_m(
    time_s: np.ndarray, vertical_acc_mps2: np.ndarray, start_index: int, stop_index: int, min_change_m: float
) -> float:
    """:func:`height_change_m`, or NaN when the sensor both rises and falls by ``min_change_m`` [m] or more
    between the two rests: such a movement holds more than one transition (a 5xSTS done without a still moment
    between its seated rests goes up and down five times), and its net change is the double integration's drift,
    not a posture cue.

    The path integrates the velocity of :func:`displacement_m`; its largest rise and fall come from its running
    minimum and maximum.
    """
    t = np.asarray(time_s, dtype=float)[start_index:stop_index]
    vel = _rest_to_rest_velocity(t, np.asarray(vertical_acc_mps2, dtype=float)[start_index:stop_index])
    if vel is None:
        return float("nan")
    steps = _displacement_steps(t, vel)
    path = np.concatenate([[0.0], np.cumsum(steps)])
    rise = float(np.max(path - np.minimum.accumulate(path)))
    fall = float(np.max(np.maximum.accumulate(path) - path))
    if rise >= min_change_m and fall >= min_change_m:
        return float("nan")
    return float(
        np.sum(steps)
    )  # displacement_m's sum of the same steps (not path[-1]: cumsum rounds otherwise)
