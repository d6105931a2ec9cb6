"""Synthetic IMU recordings with a known orientation trajectory, made here for the fusion tests.

The sensor starts still for 2 s, then turns about a fixed oblique axis (a smooth sinusoid, up to ~60 deg/s) and
sways about the vertical. Gyro, accelerometer and magnetometer are the exact signals of that trajectory
(no linear acceleration: specific force = R^T g_up) plus white noise and a constant gyro bias.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

#: Earth field in the NWU world frame [a.u.]: north-pointing, dipping down 60 deg, norm 1.
FIELD_IN_WORLD_AU = np.array([np.cos(np.radians(60.0)), 0.0, -np.sin(np.radians(60.0))])
GRAVITY_UP_MPS2 = np.array([0.0, 0.0, 9.81])


@dataclass(frozen=True)
class SynthImu:
    time_s: np.ndarray
    world_from_sensor: Rotation
    acc: np.ndarray
    gyr: np.ndarray
    mag: np.ndarray
    bias_rad_s: np.ndarray


def make_recording(
    duration_s: float = 20.0,
    rate_hz: float = 100.0,
    *,
    bias_deg_s: tuple[float, float, float] = (0.4, -0.3, 0.25),
    gyro_noise_rad_s: float = 2e-3,
    acc_noise_mps2: float = 0.02,
    mag_noise_au: float = 0.005,
    seed: int = 0,
) -> SynthImu:
    """A recording; ``gyr[k]`` is the mean body rate over ``(t_{k-1}, t_k]`` (+ bias + noise)."""
    rng = np.random.default_rng(seed)
    n = int(round(duration_s * rate_hz))
    t = np.arange(n) / rate_hz
    ramp = np.clip((t - 2.0) / 1.0, 0.0, 1.0)
    axis = np.array([0.3, 0.5, 0.81]) / np.linalg.norm([0.3, 0.5, 0.81])
    swing = ramp * 0.6 * np.sin(2 * np.pi * 0.25 * (t - 2.0))
    yaw = ramp * 0.4 * np.sin(2 * np.pi * 0.1 * (t - 2.0))
    start = Rotation.from_euler("xyz", [20.0, -30.0, 40.0], degrees=True)
    rot = Rotation.from_rotvec(np.outer(yaw, [0, 0, 1])) * Rotation.from_rotvec(np.outer(swing, axis)) * start
    body_rate = np.zeros((n, 3))
    body_rate[1:] = (rot[:-1].inv() * rot[1:]).as_rotvec() * rate_hz
    bias = np.radians(np.asarray(bias_deg_s, dtype=float))
    gyr = body_rate + bias + rng.normal(0.0, gyro_noise_rad_s, (n, 3))
    acc = rot.inv().apply(GRAVITY_UP_MPS2) + rng.normal(0.0, acc_noise_mps2, (n, 3))
    mag = rot.inv().apply(FIELD_IN_WORLD_AU) + rng.normal(0.0, mag_noise_au, (n, 3))
    return SynthImu(time_s=t, world_from_sensor=rot, acc=acc, gyr=gyr, mag=mag, bias_rad_s=bias)


def error_deg(quat_wxyz: np.ndarray, truth: Rotation) -> np.ndarray:
    """(N,) geodesic error [deg] of estimated quaternions against the truth."""
    est = Rotation.from_quat(np.column_stack([quat_wxyz[:, 1:], quat_wxyz[:, :1]]))
    return np.degrees((est * truth.inv()).magnitude())
