"""The numba kernels against scipy (quaternion algebra) and filterpy (one predict + update step, RTS smoother)."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter, rts_smoother
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from imupipe.fusion import kernels as kn
from imupipe.fusion.filter import N_SUMS, allocate_forward, forward_pass, unpack_covariances
from imupipe.fusion.smoother import rts_pass

G = 9.80665


def _wxyz(rot: Rotation) -> np.ndarray:
    q = rot.as_quat()
    return np.array([q[3], q[0], q[1], q[2]])


def _rot(q_wxyz: np.ndarray) -> Rotation:
    return Rotation.from_quat([q_wxyz[1], q_wxyz[2], q_wxyz[3], q_wxyz[0]])


@pytest.mark.parametrize("angle", [0.0, 1e-7, 1e-3, 0.09, 0.11, 1.0, 3.0])
def test_quaternion_helpers_match_scipy(angle: float) -> None:
    rng = np.random.default_rng(1)
    axis = rng.normal(size=3)
    v = axis / np.linalg.norm(axis) * angle
    q = np.array(kn.quat_exp(*v))
    assert np.allclose(q, _wxyz(Rotation.from_rotvec(v)), atol=1e-14)
    assert np.allclose(kn.quat_log(*q), v, atol=1e-12)
    a, b = Rotation.random(random_state=2), Rotation.random(random_state=3)
    ab = np.array(kn.quat_mul(*_wxyz(a), *_wxyz(b)))
    assert np.allclose(ab * np.sign(ab[0]), _wxyz(a * b) * np.sign(_wxyz(a * b)[0]), atol=1e-14)
    m = np.empty((3, 3))
    kn.quat_to_matrix(*_wxyz(a), m)
    assert np.allclose(m, a.as_matrix(), atol=1e-14)
    # left Jacobian: Exp(v + d) ~ Exp(J_l(v) d) Exp(v) (central finite differences)
    jac = np.empty((3, 3))
    kn.left_jacobian(*v, jac)
    eps = 1e-6
    num = np.empty((3, 3))
    for i in range(3):
        d = np.zeros(3)
        d[i] = eps
        plus = (Rotation.from_rotvec(v + d) * Rotation.from_rotvec(v).inv()).as_rotvec()
        minus = (Rotation.from_rotvec(v - d) * Rotation.from_rotvec(v).inv()).as_rotvec()
        num[:, i] = (plus - minus) / (2 * eps)
    assert np.allclose(jac, num, atol=1e-8)


def _model(q_wxyz: np.ndarray, u: np.ndarray, dt: float, gyro_var: float, scale_var: float, bias_var: float):  # type: ignore[no-untyped-def]
    """F, Q of the error-state model written out densely in numpy (module docstring of kernels)."""
    v = u * dt
    t = np.linalg.norm(v)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    jl = np.eye(3) + (1 - np.cos(t)) / t**2 * k + (t - np.sin(t)) / t**3 * k @ k
    f = np.eye(6)
    f[:3, 3:] = -_rot(q_wxyz).as_matrix() @ jl * dt
    q = np.diag([gyro_var * dt + scale_var * t**2] * 3 + [bias_var * dt] * 3)
    return f, q


ACC_WHITE_VAR, MAG_WHITE_VAR = 0.01, 2e-4


def _two_rows(use_mag: bool, seed: int):  # type: ignore[no-untyped-def]
    """Forward pass over two rows, the first without a sample: posterior at row 1 = one predict + update."""
    rng = np.random.default_rng(seed)
    q0 = _wxyz(Rotation.random(random_state=seed))
    b0 = rng.normal(0, 0.01, 3)
    a = rng.normal(size=(6, 6))
    p0 = a @ a.T * 1e-4 + np.eye(6) * 1e-5
    gyr = rng.normal(0, 1.0, (2, 3))
    world_from_true = _rot(q0) * Rotation.from_rotvec(rng.normal(0, 0.05, 3))
    acc = np.vstack([np.full(3, np.nan), world_from_true.inv().apply([0.3, -0.2, G])])
    field = np.array([0.4, 0.0, -0.8])
    mag = np.vstack([np.full(3, np.nan), world_from_true.inv().apply(field)])
    time_s = np.array([0.0, 0.0137])
    fw = allocate_forward(2)
    gyro_var, scale_var, bias_var, acc_var, mag_var = 3e-8, 1e-5, 4e-10, 0.04, 1e-3
    # the statistics' (white) variances differ from the filter's: the NIS is computed with them
    forward_pass(
        time_s, np.array([False, True]), gyr, acc, mag, 0, 2, q0, b0, p0,
        gyro_var, scale_var, bias_var, 0.25, 1.0, np.full(2, acc_var), np.full(2, ACC_WHITE_VAR), np.zeros(2, bool),
        G, use_mag, mag_var, MAG_WHITE_VAR, 0.0, 1.0, 10.0, -1.1, 10.0,
        fw.quat_post_wxyz, fw.bias_post_rad_s, fw.cov_post_packed, fw.quat_prior_wxyz, fw.a_block, fw.process_var,
        fw.acc_innov_mps2, fw.acc_nis, fw.acc_flag, fw.mag_innov_rad, fw.mag_nis, fw.mag_flag, np.zeros(N_SUMS),
    )  # fmt: skip
    f, q = _model(q0, gyr[1] - b0, time_s[1], gyro_var, scale_var, bias_var)
    return fw, q0, b0, p0, f, q, acc[1], mag[1], acc_var, mag_var


def _correction(fw) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The injected error-state correction of row 1: posterior (-) prior."""
    dtheta = (_rot(fw.quat_post_wxyz[1]) * _rot(fw.quat_prior_wxyz[1]).inv()).as_rotvec()
    return np.concatenate([dtheta, fw.bias_post_rad_s[1] - fw.bias_post_rad_s[0]])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_predict_and_tilt_update_equal_filterpy(seed: int) -> None:
    fw, q0, b0, p0, f, q, acc, _, acc_var, _ = _two_rows(False, seed)
    kf = KalmanFilter(dim_x=6, dim_z=2)
    kf.x = np.zeros(6)
    kf.P = p0.copy()
    kf.F, kf.Q = f, q
    kf.predict()
    assert np.allclose(fw.a_block[1], f[:3, 3:], rtol=0, atol=1e-14)
    assert np.allclose(fw.process_var[1], [q[0, 0], q[3, 3]], rtol=1e-14, atol=0)
    p_prior = p0.copy()
    kn.propagate_covariance(p_prior, fw.a_block[1], q[0, 0], q[3, 3], np.empty((3, 3)))
    assert np.max(np.abs(p_prior - kf.P)) < 1e-14
    # the measured tilt as the kernel defines it, recomputed here from the prior nominal orientation
    z = G * _rot(fw.quat_prior_wxyz[1]).apply(acc)[:2] / np.linalg.norm(acc)
    assert np.allclose(fw.acc_innov_mps2[1], z, atol=1e-12)
    kf.H = np.array([[0, -G, 0, 0, 0, 0], [G, 0, 0, 0, 0, 0]], dtype=float)
    kf.R = np.eye(2) * acc_var
    kf.update(z)
    assert np.max(np.abs(unpack_covariances(fw.cov_post_packed)[1] - kf.P)) < 1e-10
    assert np.max(np.abs(_correction(fw) - kf.x)) < 1e-10
    s_white = kf.S - np.eye(2) * acc_var + np.eye(2) * ACC_WHITE_VAR
    assert fw.acc_nis[1] == pytest.approx(float(kf.y @ np.linalg.solve(s_white, kf.y)), rel=1e-10)


def test_heading_update_equals_filterpy_when_tilt_is_uncorrelated() -> None:
    """With no tilt/heading correlation the optimal gain has zero tilt rows: the restricted update is Kalman's."""
    rng = np.random.default_rng(5)
    a = rng.normal(size=(6, 6))
    p = a @ a.T * 1e-4 + np.eye(6) * 1e-5
    p[:2, 2:] = 0.0
    p[2:, :2] = 0.0
    kf = KalmanFilter(dim_x=6, dim_z=1)
    kf.x, kf.P = np.zeros(6), p.copy()
    kf.H = np.array([[0, 0, -1.0, 0, 0, 0]])
    kf.R = np.array([[1e-3]])
    kf.update(np.array([0.02]))
    dx = np.empty(6)
    p_prior = p.copy()
    nis = kn.heading_update(p, 0.02, 1e-3, dx, np.empty((2, 6)))
    assert np.max(np.abs(p - kf.P)) < 1e-12
    assert np.max(np.abs(dx - kf.x)) < 1e-12
    assert nis == pytest.approx(0.02**2 / kf.S[0, 0], rel=1e-12)
    # the statistic with another (white) variance; the update itself is the same
    dx_white = np.empty(6)
    nis_white = kn.heading_update(p_prior, 0.02, 1e-3, dx_white, np.empty((2, 6)), MAG_WHITE_VAR)
    assert np.max(np.abs(p_prior - kf.P)) < 1e-12 and np.max(np.abs(dx_white - kf.x)) < 1e-12
    assert nis_white == pytest.approx(0.02**2 / (kf.S[0, 0] - 1e-3 + MAG_WHITE_VAR), rel=1e-12)


def test_heading_update_never_tilts() -> None:
    # the magnetometer update adds a rotation about world z only: 'up' seen in the sensor frame is unchanged
    fw, *_ = _two_rows(True, 3)
    fw_tilt_only, *_ = _two_rows(False, 3)
    assert fw.mag_flag[1] == 1
    assert fw_tilt_only.mag_flag[1] == 0
    up_in_sensor = _rot(fw.quat_post_wxyz[1]).inv().apply([0, 0, 1])
    assert np.allclose(up_in_sensor, _rot(fw_tilt_only.quat_post_wxyz[1]).inv().apply([0, 0, 1]), atol=1e-14)
    assert not np.allclose(fw.quat_post_wxyz[1], fw_tilt_only.quat_post_wxyz[1], atol=1e-6)


def test_rts_covariances_equal_filterpy_rts_smoother() -> None:
    """A 6-axis run (linear-Gaussian covariance recursion): smoothed covariances equal filterpy's to 1e-10."""
    rng = np.random.default_rng(7)
    n = 60
    t = np.cumsum(np.r_[0.0, rng.uniform(0.005, 0.03, n - 1)])
    gyr = rng.normal(0, 0.5, (n, 3))
    acc = rng.normal([0, 0, G], 0.3, (n, 3))
    has = rng.uniform(size=n) > 0.2
    has[0] = True
    gated = np.abs(np.linalg.norm(acc, axis=1) - G) > 0.5  # the caller's gate (fusion.noise): some rows
    assert 0 < gated.sum() < n // 2
    gap_var = 0.25  # rows without a sample (and steps > 15 ms) add gap_var * ((tau + dt)^2 - tau^2)
    fw = allocate_forward(n)
    p0 = np.diag([1e-4, 1e-4, 1e-6, 1e-5, 1e-5, 1e-5])
    forward_pass(
        t, has, gyr, acc, np.full((n, 3), np.nan), 0, n, np.array([1.0, 0, 0, 0]), np.zeros(3), p0,
        3e-8, 0.0, 4e-10, gap_var, 0.01, np.full(n, 0.04), np.full(n, 0.04), gated, G, False, 1.0, 1.0, 0.0, 1.0,
        1.0, 0.0, 1.0,
        fw.quat_post_wxyz, fw.bias_post_rad_s, fw.cov_post_packed, fw.quat_prior_wxyz, fw.a_block, fw.process_var,
        fw.acc_innov_mps2, fw.acc_nis, fw.acc_flag, fw.mag_innov_rad, fw.mag_nis, fw.mag_flag, np.zeros(N_SUMS),
    )  # fmt: skip
    fs = np.stack([np.eye(6)] * n)
    qs = np.zeros((n, 6, 6))
    t_last = t[0]
    for k in range(n - 1):
        fs[k, :3, 3:] = fw.a_block[k + 1]
        dt = t[k + 1] - t[k]
        bridged = (not has[k + 1]) or dt > 0.015
        tau = t[k] - t_last  # time since the last sample
        qs[k] = np.diag([3e-8 * dt + gap_var * dt * (2 * tau + dt) * bridged] * 3 + [4e-10 * dt] * 3)
        if has[k + 1]:
            t_last = t[k + 1]
    for k in range(1, n):
        assert np.allclose(fw.process_var[k], [qs[k - 1][0, 0], qs[k - 1][3, 3]], rtol=1e-13, atol=0)
    # filterpy's forward pass with the same model and the kernel's gating gives the same posteriors
    kf = KalmanFilter(dim_x=6, dim_z=2)
    kf.x, kf.P = np.zeros(6), p0.copy()
    kf.H = np.array([[0, -G, 0, 0, 0, 0], [G, 0, 0, 0, 0, 0]], dtype=float)
    kf.R = np.eye(2) * 0.04
    cov_post = unpack_covariances(fw.cov_post_packed)
    for k in range(n):
        if k > 0:
            kf.predict(F=fs[k - 1], Q=qs[k - 1])
        if fw.acc_flag[k] == 1:
            kf.update(fw.acc_innov_mps2[k])
        kf.x = np.zeros(6)  # the error state is injected into the nominal state and reset after every step
        assert np.max(np.abs(cov_post[k] - kf.P)) < 1e-10
    _, p_smooth, _, _ = rts_smoother(np.zeros((n, 6)), cov_post, fs, qs)
    quat_s, bias_s, diag_s = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 6))
    failures = rts_pass(
        0, n, fw.quat_post_wxyz, fw.bias_post_rad_s, fw.cov_post_packed, fw.quat_prior_wxyz, fw.a_block,
        fw.process_var, quat_s, bias_s, diag_s,
    )  # fmt: skip
    assert failures == 0
    assert np.max(np.abs(diag_s - np.diagonal(p_smooth, axis1=1, axis2=2))) < 1e-10


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3))
def test_exp_log_round_trip(v: list[float]) -> None:
    vec = np.array(v)
    if np.linalg.norm(vec) >= np.pi:  # Log returns the shortest rotation
        vec = vec / np.linalg.norm(vec) * (np.pi - 1e-3)
    q = kn.quat_exp(*vec)
    assert abs(np.linalg.norm(q) - 1.0) < 1e-14
    assert np.allclose(kn.quat_log(*q), vec, atol=1e-12)
