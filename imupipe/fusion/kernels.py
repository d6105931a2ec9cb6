"""Numba building blocks of the error-state filter: quaternion algebra and the linearised error-state model.

Conventions (used by every fusion module):

* ``q`` is ``world_from_sensor`` as a unit quaternion ``(w, x, y, z)`` (Hamilton product), so a vector in the
  sensor frame maps to the world frame as ``v_world = q * v_sensor * q^-1`` and ``R(q) = world_from_sensor``.
* The attitude error is expressed in the world frame (a *global* error): ``q_true = Exp(dtheta) * q_est``, so
  ``dtheta = (dtheta_x, dtheta_y)`` is tilt and ``dtheta_z`` is heading. The error state is
  ``dx = (dtheta [rad], dbias [rad/s])``, six components; the gyro bias is expressed in the sensor frame.
* Prediction over a step of ``dt`` seconds with bias-corrected rate ``u = omega - b``:
  ``q_{k+1} = q_k * Exp(u dt)`` (exact for a constant rate over the step) and

  ``F = [[I, A], [0, I]]`` with ``A = -R(q_k) J_l(u dt) dt``, ``Q = diag(q_a I, s_b^2 dt I)``,
  ``q_a = s_g^2 dt + s_f^2 |u dt|^2 (+ the gap term of the forward pass)``,

  where ``J_l`` is the left Jacobian of SO(3), ``s_g`` the gyro noise density [rad/s/sqrt(Hz)], ``s_f`` the
  relative rate error [-] and ``s_b`` the bias random walk [rad/s^2/sqrt(Hz)]. The gyro noise term uses
  ``R J_l J_l^T R^T ~ I`` (isotropic noise).
* Accelerometer (tilt) measurement: ``z = g * (R a)_xy / |a|`` (the measured gravity direction in the world frame,
  scaled to g, horizontal part), predicted 0, ``H = [[0, -g, 0, 0, 0, 0], [g, 0, 0, 0, 0, 0]]``; its noise
  variance per sample (the body's acceleration as a coloured disturbance) is :mod:`imupipe.fusion.noise`'s.
* Magnetometer heading measurement: ``z = wrap(atan2(f_y, f_x) - heading_ref)`` with ``f = R m`` the field in
  the world frame, predicted 0, ``H = [0, 0, -1, 0, 0, 0]``: a pure heading measurement (tilt belongs to the
  accelerometer; the coupling of a tilt error into the heading of a dipping field is left out of H, and a
  version with it measured worse). The gain is restricted to heading and bias (tilt rows zeroed, Joseph
  update), so a disturbed field can never tilt the estimate.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def quat_mul(aw, ax, ay, az, bw, bx, by, bz):  # type: ignore[no-untyped-def]
    """Hamilton product a * b of two quaternions given by components; returns a (w, x, y, z) tuple."""
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


@njit(cache=True)
def quat_exp(vx, vy, vz):  # type: ignore[no-untyped-def]
    """Unit quaternion Exp(v) of a rotation vector v [rad]; returns (w, x, y, z)."""
    t2 = vx * vx + vy * vy + vz * vz
    if t2 < 1e-2:  # Taylor series, truncation error < 1e-16 (one sample at 100 Hz is always here)
        c = 1.0 - t2 / 8.0 * (1.0 - t2 / 48.0 * (1.0 - t2 / 120.0 * (1.0 - t2 / 224.0)))
        s = 0.5 * (1.0 - t2 / 24.0 * (1.0 - t2 / 80.0 * (1.0 - t2 / 168.0 * (1.0 - t2 / 288.0))))
        return (c, s * vx, s * vy, s * vz)
    angle = math.sqrt(t2)
    s = math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), s * vx, s * vy, s * vz)


@njit(cache=True)
def quat_log(w, x, y, z):  # type: ignore[no-untyped-def]
    """Rotation vector [rad] of a unit quaternion (shortest rotation); returns (vx, vy, vz)."""
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-12:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    f = 2.0 * math.atan2(n, w) / n
    return (f * x, f * y, f * z)


@njit(cache=True)
def quat_normalise(w, x, y, z):  # type: ignore[no-untyped-def]
    """The quaternion ``(w, x, y, z)`` scaled to unit norm."""
    n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    return (w * n, x * n, y * n, z * n)


@njit(cache=True)
def quat_to_matrix(w, x, y, z, out):  # type: ignore[no-untyped-def]
    """Write the rotation matrix R(q) (3, 3) of a unit quaternion into ``out``."""
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - w * z)
    out[0, 2] = 2.0 * (x * z + w * y)
    out[1, 0] = 2.0 * (x * y + w * z)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - w * x)
    out[2, 0] = 2.0 * (x * z - w * y)
    out[2, 1] = 2.0 * (y * z + w * x)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def left_jacobian(vx, vy, vz, out):  # type: ignore[no-untyped-def]
    """Write the SO(3) left Jacobian J_l(v) = I + (1 - cos t)/t^2 [v]x + (t - sin t)/t^3 [v]x^2 into ``out``."""
    t2 = vx * vx + vy * vy + vz * vz
    if t2 < 1e-2:  # Taylor series of (1 - cos t)/t^2 and (t - sin t)/t^3, truncation error < 1e-14
        c1 = 0.5 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0))))
        c2 = (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0)))) / 6.0
    else:
        t = math.sqrt(t2)
        c1 = (1.0 - math.cos(t)) / t2
        c2 = (t - math.sin(t)) / (t2 * t)
    # [v]x and [v]x^2 = v v^T - t2 I
    out[0, 0] = 1.0 + c2 * (vx * vx - t2)
    out[1, 1] = 1.0 + c2 * (vy * vy - t2)
    out[2, 2] = 1.0 + c2 * (vz * vz - t2)
    out[0, 1] = -c1 * vz + c2 * vx * vy
    out[1, 0] = c1 * vz + c2 * vx * vy
    out[0, 2] = c1 * vy + c2 * vx * vz
    out[2, 0] = -c1 * vy + c2 * vx * vz
    out[1, 2] = -c1 * vx + c2 * vy * vz
    out[2, 1] = c1 * vx + c2 * vy * vz


@njit(cache=True)
def transition_block(q_post, u_rad_s, dt_s, rot, jac, a_out):  # type: ignore[no-untyped-def]
    """Write A = -R(q_post) J_l(u dt) dt (3, 3), the attitude/bias block of F, into ``a_out``."""
    quat_to_matrix(q_post[0], q_post[1], q_post[2], q_post[3], rot)
    left_jacobian(u_rad_s[0] * dt_s, u_rad_s[1] * dt_s, u_rad_s[2] * dt_s, jac)
    for i in range(3):
        for j in range(3):
            a_out[i, j] = -dt_s * (rot[i, 0] * jac[0, j] + rot[i, 1] * jac[1, j] + rot[i, 2] * jac[2, j])


@njit(cache=True)
def propagate_covariance(p, a, q_att, q_bias, tmp):  # type: ignore[no-untyped-def]
    """In place P <- F P F^T + Q for F = [[I, A], [0, I]], Q = diag(q_att I, q_bias I), block-wise.

    ``tmp`` is (3, 3) scratch. Paa' = Paa + A Pba + Pab A^T + A Pbb A^T + Qa, Pab' = Pab + A Pbb, Pbb' = Pbb + Qb.
    """
    # tmp = A Pbb
    for i in range(3):
        for j in range(3):
            tmp[i, j] = a[i, 0] * p[3, 3 + j] + a[i, 1] * p[4, 3 + j] + a[i, 2] * p[5, 3 + j]
    # Paa += A Pba + Pab A^T + (A Pbb) A^T   (use old Pab before updating it)
    for i in range(3):
        for j in range(i, 3):
            s = 0.0
            for m in range(3):
                s += a[i, m] * p[3 + m, j] + p[i, 3 + m] * a[j, m] + tmp[i, m] * a[j, m]
            p[i, j] += s
            if j != i:
                p[j, i] = p[i, j]
        p[i, i] += q_att
    # Pab += A Pbb ; Pba = Pab^T
    for i in range(3):
        for j in range(3):
            p[i, 3 + j] += tmp[i, j]
            p[3 + j, i] = p[i, 3 + j]
        p[3 + i, 3 + i] += q_bias


@njit(cache=True)
def tilt_update(p, z0, z1, g, var, dx, scratch, var_stat=-1.0):  # type: ignore[no-untyped-def]
    """Kalman update for the tilt measurement z = H dx + v, H = [[0,-g,0,0,0,0],[g,0,0,0,0,0]], cov(v) = var I.

    Updates ``p`` in place (P - K S K^T, symmetrised), writes the correction into ``dx`` (6,) and returns the
    normalised innovation squared z^T S^-1 z, with S computed for the noise variance ``var_stat`` when it is
    given (>= 0; the white variance of :mod:`imupipe.fusion.noise`), else ``var``. ``scratch`` is (4, 6) work
    space.
    """
    s00 = g * g * p[1, 1] + var
    s01 = -g * g * p[1, 0]
    s11 = g * g * p[0, 0] + var
    det = s00 * s11 - s01 * s01
    i00 = s11 / det
    i01 = -s01 / det
    i11 = s00 / det
    if var_stat >= 0.0:
        t00 = s00 - var + var_stat
        t11 = s11 - var + var_stat
        tdet = t00 * t11 - s01 * s01
        nis = (z0 * z0 * t11 - 2.0 * z0 * z1 * s01 + z1 * z1 * t00) / tdet
    else:
        nis = z0 * (i00 * z0 + i01 * z1) + z1 * (i01 * z0 + i11 * z1)
    w0 = i00 * z0 + i01 * z1
    w1 = i01 * z0 + i11 * z1
    # P H^T columns: c0 = -g P[:,1], c1 = g P[:,0]; K = [c0 c1] S^-1
    k0 = scratch[0]
    k1 = scratch[1]
    c0 = scratch[2]
    c1 = scratch[3]
    for i in range(6):
        c0[i] = -g * p[i, 1]
        c1[i] = g * p[i, 0]
    for i in range(6):
        k0[i] = c0[i] * i00 + c1[i] * i01
        k1[i] = c0[i] * i01 + c1[i] * i11
        dx[i] = c0[i] * w0 + c1[i] * w1
    for i in range(6):
        for j in range(i, 6):
            v = p[i, j] - (k0[i] * c0[j] + k1[i] * c1[j])
            p[i, j] = v
            p[j, i] = v
    return nis


@njit(cache=True)
def heading_update(p, z, var, dx, scratch, var_stat=-1.0):  # type: ignore[no-untyped-def]
    """Heading-only Kalman update for z = -dtheta_z + v, cov(v) = var, with the tilt rows of the gain zeroed.

    Joseph form, exact for the restricted gain: P <- (I - K H) P (I - K H)^T + K var K^T
    = P + K P[2, :] + P[:, 2] K^T + S K K^T with S = P22 + var. Writes the correction into ``dx`` (6,) and returns
    z^2 / S (S with ``var_stat`` in place of ``var`` when it is given, >= 0). ``scratch`` is (2, 6) work space.
    """
    s = p[2, 2] + var
    k = scratch[0]
    col = scratch[1]
    for i in range(6):
        col[i] = p[i, 2]
        k[i] = -p[i, 2] / s
    k[0] = 0.0
    k[1] = 0.0
    for i in range(6):
        dx[i] = k[i] * z
    for i in range(6):
        for j in range(i, 6):
            v = p[i, j] + k[i] * col[j] + col[i] * k[j] + s * k[i] * k[j]
            p[i, j] = v
            p[j, i] = v
    if var_stat >= 0.0:
        return z * z / (s - var + var_stat)
    return z * z / s


@njit(cache=True)
def inject(q, b, dx):  # type: ignore[no-untyped-def]
    """Apply an error-state correction in place: q <- Exp(dtheta) * q (normalised), b <- b + dbias."""
    ew, ex, ey, ez = quat_exp(dx[0], dx[1], dx[2])
    w, x, y, z = quat_mul(ew, ex, ey, ez, q[0], q[1], q[2], q[3])
    w, x, y, z = quat_normalise(w, x, y, z)
    q[0] = w
    q[1] = x
    q[2] = y
    q[3] = z
    b[0] += dx[3]
    b[1] += dx[4]
    b[2] += dx[5]
