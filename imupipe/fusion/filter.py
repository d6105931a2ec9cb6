"""The forward pass of the error-state Kalman filter over one sensor's samples (numba).

See :mod:`imupipe.fusion.kernels` for the state, the error definition and the linearised model. The loop keeps
everything the backward smoother needs: posterior and prior nominal states, the posterior error-state
covariance (packed) and the attitude/bias block ``A`` and process noise of each step's transition
``F = [[I, A], [0, I]]``.

Time steps are real: ``dt_k = t_k - t_{k-1}``. Rows without a sample (``has_sample[k]`` False) get no
measurement update; the caller fills their gyro rate (:mod:`imupipe.fusion.bridge`: a cubic through the samples on
both sides of a short gap), so a gap is bridged by prediction over the elapsed time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from imupipe.fusion.kernels import (
    heading_update,
    inject,
    propagate_covariance,
    quat_exp,
    quat_mul,
    quat_normalise,
    quat_to_matrix,
    tilt_update,
    transition_block,
)

#: Measurement flags per sample: no sample / used / rejected by the gate.
FLAG_ABSENT, FLAG_USED, FLAG_GATED = 0, 1, 2


@dataclass(frozen=True)
class ForwardPass:
    """Arrays written by :func:`forward_pass` (N rows; only rows ``[start, stop)`` are written).

    Covariances are stored packed (upper triangle, row-major, 21 numbers) and the prior covariances not at all:
    the smoother recomputes ``P_{k+1|k} = F P_k|k F^T + Q`` from ``a_block`` and ``process_var`` (this halves
    the memory the pass touches, which is what bounds its speed).

    Attributes:
        quat_post_wxyz: (N, 4) posterior world_from_sensor.
        bias_post_rad_s: (N, 3) posterior gyro bias (sensor frame).
        cov_post_packed: (N, 21) posterior error covariance, packed (see :func:`unpack_covariances`).
        quat_prior_wxyz: (N, 4) prior (predicted) world_from_sensor.
        a_block: (N, 3, 3) the block A of the transition from row k-1 to row k, stored at row k (k > start).
        process_var: (N, 2) attitude and bias process-noise variances of the step into row k.
        acc_innov_mps2: (N, 2) tilt innovation (world x, y) [m/s^2]; NaN where not used.
        acc_nis: (N,) normalised innovation squared of the tilt update (2 dof); NaN where not used.
        acc_flag: (N,) int8 FLAG_* of the accelerometer.
        mag_innov_rad: (N,) heading innovation [rad]; NaN where not used.
        mag_nis: (N,) normalised innovation squared of the heading update (1 dof).
        mag_flag: (N,) int8 FLAG_* of the magnetometer.
    """

    quat_post_wxyz: np.ndarray
    bias_post_rad_s: np.ndarray
    cov_post_packed: np.ndarray
    quat_prior_wxyz: np.ndarray
    a_block: np.ndarray
    process_var: np.ndarray
    acc_innov_mps2: np.ndarray
    acc_nis: np.ndarray
    acc_flag: np.ndarray
    mag_innov_rad: np.ndarray
    mag_nis: np.ndarray
    mag_flag: np.ndarray


def allocate_forward(n: int, start: int = 0, stop: int | None = None) -> ForwardPass:
    """Output arrays for :func:`forward_pass`: rows ``[start, stop)`` are left for the kernel to write, the
    others hold NaN (states, innovations) and 0 (flags)."""
    stop = n if stop is None else stop
    fw = ForwardPass(
        quat_post_wxyz=np.empty((n, 4)),
        bias_post_rad_s=np.empty((n, 3)),
        cov_post_packed=np.empty((n, 21)),
        quat_prior_wxyz=np.empty((n, 4)),
        a_block=np.empty((n, 3, 3)),
        process_var=np.empty((n, 2)),
        acc_innov_mps2=np.empty((n, 2)),
        acc_nis=np.empty(n),
        acc_flag=np.empty(n, dtype=np.int8),
        mag_innov_rad=np.empty(n),
        mag_nis=np.empty(n),
        mag_flag=np.empty(n, dtype=np.int8),
    )
    for arr in (fw.quat_post_wxyz, fw.bias_post_rad_s, fw.cov_post_packed, fw.quat_prior_wxyz, fw.acc_innov_mps2,
                fw.acc_nis, fw.mag_innov_rad, fw.mag_nis):  # fmt: skip
        arr[:start] = np.nan
        arr[stop:] = np.nan
    for flag in (fw.acc_flag, fw.mag_flag):
        flag[:start] = FLAG_ABSENT
        flag[stop:] = FLAG_ABSENT
    return fw


#: Layout of the ``sums`` array the forward pass accumulates its innovation statistics in.
SUM_ACC_USED, SUM_ACC_GATED, SUM_ACC_X, SUM_ACC_Y, SUM_ACC_SQ, SUM_ACC_NIS = 0, 1, 2, 3, 4, 5
SUM_MAG_USED, SUM_MAG_GATED, SUM_MAG, SUM_MAG_SQ, SUM_MAG_NIS, SUM_SAMPLES = 6, 7, 8, 9, 10, 11
N_SUMS = 12


def unpack_covariances(packed: np.ndarray) -> np.ndarray:
    """(N, 6, 6) symmetric matrices from (N, 21) packed upper triangles."""
    iu = np.triu_indices(6)
    out = np.zeros((packed.shape[0], 6, 6))
    out[:, iu[0], iu[1]] = packed
    out[:, iu[1], iu[0]] = packed
    return out


@njit(cache=True)
def pack(p, out):  # type: ignore[no-untyped-def]
    """Write the upper triangle of a 6x6 matrix into ``out`` (21,), row-major."""
    m = 0
    for i in range(6):
        for j in range(i, 6):
            out[m] = p[i, j]
            m += 1


@njit(cache=True)
def unpack(packed, p):  # type: ignore[no-untyped-def]
    """Inverse of :func:`pack`: fill the symmetric 6x6 ``p``."""
    m = 0
    for i in range(6):
        for j in range(i, 6):
            p[i, j] = packed[m]
            p[j, i] = packed[m]
            m += 1


@njit(cache=True, nogil=True)
def forward_pass(  # type: ignore[no-untyped-def]
    time_s,
    has_sample,
    gyr,
    acc,
    mag,
    start,
    stop,
    q0,
    b0,
    p0,
    gyro_var_rate,
    gyro_scale_var,
    bias_var_rate,
    gap_rate_var,
    dt_nominal_s,
    acc_var_rows,
    acc_white_var_rows,
    acc_gated_rows,
    gravity_mps2,
    use_mag,
    mag_var,
    mag_white_var,
    heading_ref_rad,
    mag_norm_ref,
    mag_norm_gate,
    mag_dip_ref_rad,
    mag_dip_gate_rad,
    quat_post,
    bias_post,
    cov_post_packed,
    quat_prior,
    a_block,
    process_var,
    acc_innov,
    acc_nis,
    acc_flag,
    mag_innov,
    mag_nis,
    mag_flag,
    sums,
):
    """Run the filter over rows ``start..stop-1`` (see the module docstring); writes the output arrays in place.

    Args:
        time_s: (N,) sample times [s]. has_sample: (N,) bool, a measurement row.
        gyr: (N, 3) angular rate in the sensor frame [rad/s], finite on [start, stop).
        acc: (N, 3) specific force in the sensor frame [m/s^2]. mag: (N, 3) field in the sensor frame [a.u.].
        start, stop: first row and one past the last row filtered. q0, b0, p0: prior at ``start``.
        gyro_var_rate: s_g^2 [rad^2/s]. gyro_scale_var: variance of the relative rate error (scale factor,
            misalignment) [-]; adds ``gyro_scale_var * |u dt|^2`` per step. bias_var_rate: s_b^2 [rad^2/s^3].
        gap_rate_var: variance of the bridged rate's error [rad^2/s^2], taken constant over a gap: steps into
            rows without a sample, or longer than 1.5 ``dt_nominal_s``, add to the attitude variance so that it
            has grown by ``gap_rate_var * tau^2`` a time ``tau`` after the last sample.
        acc_var_rows: (N,) variance of the tilt measurement per row [m^2/s^4]; acc_white_var_rows: (N,) the
            variance the normalised innovation statistic is computed with; acc_gated_rows: (N,) bool, rows whose
            accelerometer is not used (:func:`imupipe.fusion.noise.tilt_noise`). gravity_mps2: g [m/s^2].
        use_mag: do heading updates. mag_var: heading variance [rad^2]; mag_white_var: the one of its
            statistic (:func:`imupipe.fusion.noise.heading_variance`). heading_ref_rad: heading of the
            horizontal field in the world frame. mag_norm_ref, mag_norm_gate, mag_dip_ref_rad,
            mag_dip_gate_rad: reference field and gates.
        sums: (N_SUMS,) zeroed on entry; receives the innovation sums (``SUM_*`` layout).
    """
    p = p0.copy()
    q = q0.copy()
    b = b0.copy()
    rot = np.empty((3, 3))
    jac = np.empty((3, 3))
    a_blk = np.empty((3, 3))
    tmp = np.empty((3, 3))
    u = np.empty(3)
    dx = np.empty(6)
    scratch = np.empty((4, 6))
    g = gravity_mps2
    sin_dip_lo = math.sin(max(mag_dip_ref_rad - mag_dip_gate_rad, -0.5 * math.pi))
    sin_dip_hi = math.sin(min(mag_dip_ref_rad + mag_dip_gate_rad, 0.5 * math.pi))
    t_last_sample = time_s[start]
    for k in range(start, stop):
        if k > start:
            dt = time_s[k] - time_s[k - 1]
            for i in range(3):
                u[i] = gyr[k, i] - b[i]
            transition_block(q, u, dt, rot, jac, a_blk)
            ew, ex, ey, ez = quat_exp(u[0] * dt, u[1] * dt, u[2] * dt)
            w, x, y, z = quat_mul(q[0], q[1], q[2], q[3], ew, ex, ey, ez)
            q[0], q[1], q[2], q[3] = quat_normalise(w, x, y, z)
            q_att = gyro_var_rate * dt + gyro_scale_var * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * dt * dt
            if not has_sample[k] or dt > 1.5 * dt_nominal_s:
                # bridged: a rate error constant over the gap makes the angle variance grow as (s_r tau)^2,
                # tau = time since the last sample; this step adds s_r^2 ((tau + dt)^2 - tau^2)
                tau = time_s[k - 1] - t_last_sample
                q_att += gap_rate_var * dt * (2.0 * tau + dt)
            q_bias = bias_var_rate * dt
            propagate_covariance(p, a_blk, q_att, q_bias, tmp)
            a_block[k] = a_blk
            process_var[k, 0] = q_att
            process_var[k, 1] = q_bias
        quat_prior[k] = q
        acc_innov[k, 0] = math.nan
        acc_innov[k, 1] = math.nan
        acc_nis[k] = math.nan
        acc_flag[k] = 0
        mag_innov[k] = math.nan
        mag_nis[k] = math.nan
        mag_flag[k] = 0
        if has_sample[k]:
            t_last_sample = time_s[k]
            sums[SUM_SAMPLES] += 1.0
            ax, ay, az = acc[k, 0], acc[k, 1], acc[k, 2]
            an = math.sqrt(ax * ax + ay * ay + az * az)
            if an == an:  # finite
                if acc_gated_rows[k]:
                    acc_flag[k] = 2
                    sums[SUM_ACC_GATED] += 1.0
                else:
                    quat_to_matrix(q[0], q[1], q[2], q[3], rot)
                    s = g / an
                    z0 = s * (rot[0, 0] * ax + rot[0, 1] * ay + rot[0, 2] * az)
                    z1 = s * (rot[1, 0] * ax + rot[1, 1] * ay + rot[1, 2] * az)
                    nis = tilt_update(p, z0, z1, g, acc_var_rows[k], dx, scratch, acc_white_var_rows[k])
                    acc_nis[k] = nis
                    acc_innov[k, 0] = z0
                    acc_innov[k, 1] = z1
                    acc_flag[k] = 1
                    sums[SUM_ACC_USED] += 1.0
                    sums[SUM_ACC_X] += z0
                    sums[SUM_ACC_Y] += z1
                    sums[SUM_ACC_SQ] += z0 * z0 + z1 * z1
                    sums[SUM_ACC_NIS] += nis
                    inject(q, b, dx)
            if use_mag:
                mx, my, mz = mag[k, 0], mag[k, 1], mag[k, 2]
                mn = math.sqrt(mx * mx + my * my + mz * mz)
                if mn == mn and mn > 0.0:
                    quat_to_matrix(q[0], q[1], q[2], q[3], rot)
                    wx = rot[0, 0] * mx + rot[0, 1] * my + rot[0, 2] * mz
                    wy = rot[1, 0] * mx + rot[1, 1] * my + rot[1, 2] * mz
                    wz = rot[2, 0] * mx + rot[2, 1] * my + rot[2, 2] * mz
                    sin_dip = wz / mn  # dip within the gate <=> sin(dip) within (sin_dip_lo, sin_dip_hi)
                    if (
                        abs(mn / mag_norm_ref - 1.0) > mag_norm_gate
                        or not sin_dip_lo <= sin_dip <= sin_dip_hi
                    ):
                        mag_flag[k] = 2
                        sums[SUM_MAG_GATED] += 1.0
                    else:
                        nu = math.atan2(wy, wx) - heading_ref_rad
                        if nu > math.pi:
                            nu -= 2.0 * math.pi
                        elif nu < -math.pi:
                            nu += 2.0 * math.pi
                        nis = heading_update(p, nu, mag_var, dx, scratch, mag_white_var)
                        mag_nis[k] = nis
                        mag_innov[k] = nu
                        mag_flag[k] = 1
                        sums[SUM_MAG_USED] += 1.0
                        sums[SUM_MAG] += nu
                        sums[SUM_MAG_SQ] += nu * nu
                        sums[SUM_MAG_NIS] += nis
                        inject(q, b, dx)
        quat_post[k] = q
        bias_post[k] = b
        pack(p, cov_post_packed[k])
