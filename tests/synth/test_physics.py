"""The simulated MTw readings are the physics of the true motion: gyro, accelerometer, magnetometer."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imupipe.conventions import GRAVITY_MPS2
from imupipe.rotations import rotation_from_wxyz
from imupipe.synth import CLEAN, generate_trial
from imupipe.synth.sensors import dipole_field_in_world, so3_right_jacobian

ARTEFACTS = CLEAN.with_(artefact_rotation_rad=0.05, artefact_translation_m=0.01, heading_rad=-2.0)


def _integrate_gyro(start: Rotation, gyr: np.ndarray, dt_s: float) -> Rotation:
    """Compose R_k = R_{k-1} Exp(ω_k dt): each sample is the mean rate over the interval ending at it."""
    out = [start]
    r = start
    for step in Rotation.from_rotvec(gyr[1:] * dt_s):
        r = r * step
        out.append(r)
    return Rotation.concatenate(out)


@pytest.fixture(scope="module")
def clean():
    return generate_trial(CLEAN)


@pytest.fixture(scope="module")
def artefact_1khz():
    return generate_trial(ARTEFACTS.with_(rate_hz=1000.0, n_repetitions=1))


@pytest.mark.parametrize("cfg", [CLEAN, ARTEFACTS], ids=["clean", "artefacts"])
def test_integrated_gyro_reproduces_true_orientation(cfg):
    trial = generate_trial(cfg)
    for s in trial.sensors.values():
        truth = rotation_from_wxyz(s.world_from_sensor_quat_wxyz)
        est = _integrate_gyro(truth[0], s.gyr_in_sensor_rad_s, 1.0 / cfg.rate_hz)
        # Exact up to rounding over ~5000 compositions (was 1e-4 with instantaneous rates and a 2-sample rule).
        assert (truth.inv() * est).magnitude().max() < 1e-9, s.segment


def test_gyro_is_the_interval_rotation_with_artefacts(artefact_1khz):
    """Sample k is Log(R_{k-1}^T R_k) / dt: the mean body rate over the interval ending at t_k."""
    trial = artefact_1khz
    dt = 1.0 / trial.rate_hz
    for s in trial.sensors.values():
        r = rotation_from_wxyz(s.world_from_sensor_quat_wxyz)
        fd = (r[:-1].inv() * r[1:]).as_rotvec() / dt
        assert np.abs(fd - s.gyr_in_sensor_rad_s[1:]).max() < 1e-9, s.segment
        # Not the rate at the sample itself: half a sample later than the midpoint average of the old convention.
        mid = 0.5 * (s.gyr_in_sensor_rad_s[1:-1] + s.gyr_in_sensor_rad_s[2:])
        assert np.abs(fd[1:] - mid).max() > 1e-6, s.segment
        assert np.abs(s.gyr_in_sensor_rad_s).max() > 0.1  # the check is not vacuous


def test_gyro_interval_mean_at_100hz_lags_the_sample_by_half_an_interval(clean):
    """Sample k is the rate at t_k - dt/2, not at t_k: the mean of samples k and k+1 matches the centred
    difference at t_k to O(dt^2), while sample k alone is off by the half-sample lag (10x larger)."""
    dt = 1.0 / clean.rate_hz
    for s in clean.sensors.values():
        r = rotation_from_wxyz(s.world_from_sensor_quat_wxyz)
        centred = (r[:-2].inv() * r[2:]).as_rotvec() / (2 * dt)  # rate at t_k
        interval = s.gyr_in_sensor_rad_s[1:-1]  # rate at t_k - dt/2
        nxt = s.gyr_in_sensor_rad_s[2:]  # rate at t_k + dt/2
        np.testing.assert_allclose(0.5 * (interval + nxt), centred, atol=2e-4)
        assert np.abs(interval - centred).max() > 10 * np.abs(0.5 * (interval + nxt) - centred).max()


def test_accelerometer_at_rest_reads_gravity_up_in_sensor_frame(clean):
    rest = clean.time_s < clean.config.initial_standing_s
    for s in clean.sensors.values():
        r = rotation_from_wxyz(s.world_from_sensor_quat_wxyz[rest])
        up_in_sensor = r.inv().apply([0.0, 0.0, 1.0])
        np.testing.assert_allclose(s.acc_in_sensor_mps2[rest], GRAVITY_MPS2 * up_in_sensor, atol=1e-12)
        np.testing.assert_allclose(s.gyr_in_sensor_rad_s[rest], 0.0, atol=1e-15)
        # The mount is not trivial: gravity is not along a single sensor axis.
        assert np.sort(np.abs(s.acc_in_sensor_mps2[rest][0]))[1] > 0.1


def test_specific_force_equals_differentiated_position_minus_gravity(artefact_1khz):
    trial = artefact_1khz
    dt = 1.0 / trial.rate_hz
    for s in trial.sensors.values():
        p = s.position_in_world_m
        acc_fd = (p[2:] - 2 * p[1:-1] + p[:-2]) / dt**2  # mean acceleration over (t_{k-1}, t_{k+1}], weighted
        r = rotation_from_wxyz(s.world_from_sensor_quat_wxyz[1:-1])
        f_fd = r.inv().apply(acc_fd - np.array([0.0, 0.0, -GRAVITY_MPS2]))
        # Samples k and k+1 are the means over (t_{k-1}, t_k] and (t_k, t_{k+1}]: together centred on t_k.
        f_pair = 0.5 * (s.acc_in_sensor_mps2[1:-1] + s.acc_in_sensor_mps2[2:])
        err = np.abs(f_fd - f_pair).max(axis=1)
        # Minimum jerk starts with a jump in jerk: the central difference is O(dt) there, O(dt^2) elsewhere.
        t = trial.time_s[1:-1]
        edges = np.array([e for tr in trial.motion.transitions for e in (tr.start_s, tr.end_s)])
        near_edge = np.min(np.abs(t[:, None] - edges[None, :]), axis=1) < 2.5 * dt
        assert err[~near_edge].max() < 2e-4, s.segment
        assert err[near_edge].max() < 1e-2, s.segment
        dyn = np.linalg.norm(acc_fd, axis=1).max()
        assert dyn > 0.3, s.segment  # really moving


def test_sensor_positions_are_anatomical(clean):
    """Standing, sensors sit at plausible heights; the shank sensor is lowest and the trunk sensor highest."""
    rest = 0
    z = {s.segment: s.position_in_world_m[rest, 2] for s in clean.sensors.values()}
    assert 0.2 < z["shank"] < z["thigh"] < z["trunk"] < 1.4
    assert 0.9 < z["arm"] < 1.4


def test_magnetometer_norm_and_dip_without_disturbance(clean):
    dip = clean.config.mag_dip_rad
    for s in clean.sensors.values():
        np.testing.assert_allclose(np.linalg.norm(s.mag_in_sensor_au, axis=1), 1.0, atol=1e-12)
        world = rotation_from_wxyz(s.world_from_sensor_quat_wxyz).apply(s.mag_in_sensor_au)
        np.testing.assert_allclose(np.arcsin(-world[:, 2]), dip, atol=1e-9)
        np.testing.assert_allclose(world[:, 1], 0.0, atol=1e-9)  # points to magnetic north (NWU +x)
        assert np.all(world[:, 0] > 0)


def test_chair_disturbance_distorts_norm_and_dip_while_seated():
    trial = generate_trial(CLEAN.with_(mag_disturbance_au=0.3))
    t = trial.time_s
    seated = (t > trial.motion.transitions[0].end_s) & (t < trial.motion.transitions[1].start_s)
    standing = t < trial.config.initial_standing_s
    s = next(v for v in trial.sensors.values() if v.segment == "thigh")
    norm = np.linalg.norm(s.mag_in_sensor_au, axis=1)
    assert np.abs(norm[standing] - 1).max() < 0.02
    assert np.abs(norm[seated] - 1).max() > 0.08
    world = rotation_from_wxyz(s.world_from_sensor_quat_wxyz).apply(s.mag_in_sensor_au)
    dip = np.arcsin(-world[:, 2] / norm)
    assert np.abs(dip[seated] - trial.config.mag_dip_rad).max() > np.radians(3)


def test_dipole_field_magnitude_and_falloff():
    centre = np.array([1.0, 2.0, 0.5])
    on_axis = centre + np.array([[0, 0, 0.25], [0, 0, 0.5]])
    f = dipole_field_in_world(on_axis, centre, 0.3, 0.25)
    np.testing.assert_allclose(np.linalg.norm(f, axis=1), [0.3, 0.3 / 8], rtol=1e-12)
    side = dipole_field_in_world(centre + np.array([[0.25, 0, 0]]), centre, 0.3, 0.25)
    np.testing.assert_allclose(side[0], [0, 0, -0.15], atol=1e-12)


def test_right_jacobian_against_finite_differences():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(10, 3)) * 0.5
    da = rng.normal(size=(10, 3))
    h = 1e-6
    fd = (Rotation.from_rotvec(a).inv() * Rotation.from_rotvec(a + h * da)).as_rotvec() / h
    np.testing.assert_allclose(np.einsum("nij,nj->ni", so3_right_jacobian(a), da), fd, atol=1e-5)
    np.testing.assert_allclose(so3_right_jacobian(np.zeros((1, 3)))[0], np.eye(3))
