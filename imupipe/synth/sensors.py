"""Simulated MTw signals: mounting, skin-motion artefacts, ideal IMU readings, magnetic field, errors, drops.

Frames: ``world`` is NWU (x magnetic north, z up); ``segment`` as in :mod:`imupipe.synth.kinematics`; ``sensor``
the MTw's own frame. The sensor's true orientation is

    world_from_sensor(t) = world_from_segment(t) * Exp(a(t)) * segment_from_sensor

with a(t) the skin-motion artefact (rotation vector in the segment frame, zero at rest). Readings, all in the
sensor frame: specific force f = R_ws^T (p'' - g) (at rest +9.81 along the up axis), angular rate
ω = S^T (Exp(a)^T φ' y + J_r(a) a'), with S = segment_from_sensor, J_r the right Jacobian of SO(3), and the
magnetic field R_ws^T (m_earth + m_dipole(p)).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from imupipe.conventions import GRAVITY_IN_WORLD_MPS2

#: Nominal MTw placement: the sensor axes (x, y, z) as columns in the segment frame. Sensor x along the segment
#: (up when standing), z out of the skin: shin anterior (+x), thigh and arm lateral on the right (-y), trunk on
#: the lower back (-x).
_NOMINAL_SEGMENT_FROM_SENSOR_COLUMNS: dict[str, tuple[tuple[float, ...], ...]] = {
    "shank": ((0, 0, 1), (0, -1, 0), (1, 0, 0)),
    "thigh": ((0, 0, 1), (-1, 0, 0), (0, -1, 0)),
    "trunk": ((0, 0, 1), (0, 1, 0), (-1, 0, 0)),
    "arm": ((0, 0, 1), (-1, 0, 0), (0, -1, 0)),
}


def nominal_sensor_from_segment(segment: str) -> Rotation:
    """The nominal mounting rotation (segment frame -> sensor frame) of an MTw on ``segment``."""
    cols = np.array(_NOMINAL_SEGMENT_FROM_SENSOR_COLUMNS[segment], dtype=float).T
    return Rotation.from_matrix(cols).inv()


def random_unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 3) unit vectors, uniform on the sphere."""
    v = rng.standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _skew(v: np.ndarray) -> np.ndarray:
    """(N, 3, 3) cross-product matrices of (N, 3) vectors."""
    z = np.zeros(v.shape[0])
    return np.stack(
        [
            np.stack([z, -v[:, 2], v[:, 1]], axis=-1),
            np.stack([v[:, 2], z, -v[:, 0]], axis=-1),
            np.stack([-v[:, 1], v[:, 0], z], axis=-1),
        ],
        axis=1,
    )


def so3_right_jacobian(rotvec: np.ndarray) -> np.ndarray:
    """J_r(a) (N, 3, 3): body angular velocity of Exp(a(t)) is J_r(a) a'.

    J_r(a) = I - (1 - cos|a|)/|a|^2 [a]x + (|a| - sin|a|)/|a|^3 [a]x^2 (series near 0).
    """
    a = np.atleast_2d(rotvec)
    th = np.linalg.norm(a, axis=1)
    small = th < 1e-6
    ths = np.where(small, 1.0, th)
    c1 = np.where(small, 0.5 - th**2 / 24.0, (1.0 - np.cos(ths)) / ths**2)
    c2 = np.where(small, 1.0 / 6.0 - th**2 / 120.0, (ths - np.sin(ths)) / ths**3)
    k = _skew(a)
    return np.eye(3)[None] - c1[:, None, None] * k + c2[:, None, None] * (k @ k)


def ideal_readings(
    world_from_segment: Rotation,
    segment_rate_rad_s: np.ndarray,
    sensor_from_segment: Rotation,
    artefact_rotvec: np.ndarray,
    artefact_rotvec_rate: np.ndarray,
    sensor_acc_in_world_mps2: np.ndarray,
) -> tuple[Rotation, np.ndarray, np.ndarray]:
    """True sensor orientation and its error-free readings.

    Args:
        world_from_segment: N segment orientations.
        segment_rate_rad_s: (N,) φ' of the segment [rad/s] (rotation about the segment's y axis).
        sensor_from_segment: The constant mounting rotation.
        artefact_rotvec: (N, 3) artefact a(t) in the segment frame [rad]; artefact_rotvec_rate its derivative.
        sensor_acc_in_world_mps2: (N, 3) acceleration of the sensor origin relative to the world, in world.

    Returns:
        world_from_sensor (N rotations), specific force (N, 3) [m/s^2] and angular rate (N, 3) [rad/s], both in
        the sensor frame.
    """
    artefact = Rotation.from_rotvec(artefact_rotvec)
    segment_from_sensor = sensor_from_segment.inv()
    world_from_sensor = world_from_segment * artefact * segment_from_sensor
    omega_seg = segment_rate_rad_s[:, None] * np.array([0.0, 1.0, 0.0])
    jr = so3_right_jacobian(artefact_rotvec)
    omega_art = artefact.inv().apply(omega_seg) + np.einsum("nij,nj->ni", jr, artefact_rotvec_rate)
    gyr = sensor_from_segment.apply(omega_art)
    acc = world_from_sensor.inv().apply(sensor_acc_in_world_mps2 - GRAVITY_IN_WORLD_MPS2)
    return world_from_sensor, acc, gyr


def earth_field_in_world(dip_rad: float) -> np.ndarray:
    """Unit Earth magnetic field in NWU: north and down by the dip angle [a.u.]."""
    return np.array([np.cos(dip_rad), 0.0, -np.sin(dip_rad)])


def dipole_field_in_world(
    position_in_world_m: np.ndarray, dipole_in_world_m: np.ndarray, strength_au: float, ref_distance_m: float
) -> np.ndarray:
    """Field (N, 3) [a.u.] of a vertical magnetic dipole: k (3 (m.r) r - m) / |r|^3, |field| on axis at
    ``ref_distance_m`` equal to ``strength_au`` (k = strength * ref^3 / 2)."""
    r = np.atleast_2d(position_in_world_m) - np.asarray(dipole_in_world_m)[None, :]
    dist = np.linalg.norm(r, axis=1, keepdims=True)
    rhat = r / dist
    m = np.array([0.0, 0.0, 1.0])
    k = 0.5 * strength_au * ref_distance_m**3
    return k * (3.0 * (rhat @ m)[:, None] * rhat - m[None, :]) / dist**3


def bias_walk(
    rng: np.random.Generator, n: int, dt_s: float, initial_std: float, walk_density_rts: float
) -> np.ndarray:
    """(n, 3) constant bias drawn with ``initial_std`` plus a random walk of density [unit/sqrt(s)]."""
    b0 = rng.standard_normal(3) * initial_std
    steps = rng.standard_normal((n, 3)) * walk_density_rts * np.sqrt(dt_s)
    steps[0] = 0.0
    return b0[None, :] + np.cumsum(steps, axis=0)


def dropped_rows(
    rng: np.random.Generator, n_rows: int, rate_hz: float, bursts_per_s: float, mean_burst_samples: float
) -> np.ndarray:
    """(n_rows,) True where a packet is dropped: Poisson bursts of geometric length; first/last rows kept."""
    drop = np.zeros(n_rows, dtype=bool)
    if bursts_per_s <= 0 or n_rows < 3:
        return drop
    n_bursts = rng.poisson(bursts_per_s * n_rows / rate_hz)
    starts = rng.integers(1, n_rows - 1, size=n_bursts)
    lengths = rng.geometric(1.0 / max(mean_burst_samples, 1.0), size=n_bursts)
    for s, length in zip(starts, lengths, strict=True):
        drop[s : s + int(length)] = True
    drop[0] = drop[-1] = False
    return drop
