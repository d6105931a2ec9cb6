"""Kalman filter + Rauch-Tung-Striebel smoother over angle series: q, q-dot, q-ddot from one model.

Each angle is a state ``x = [q, qd, qdd]`` driven by white jerk (the constant-acceleration model): over a step
``dt`` [s]

    x[k+1] = F x[k] + w[k],   F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]],
    Q = s_j [[dt^5/20, dt^4/8, dt^3/6], [dt^4/8, dt^3/3, dt^2/2], [dt^3/6, dt^2/2, dt]],

with ``s_j`` the jerk power spectral density [rad^2/s^5], and one measurement ``z[k] = q[k] + v[k]``,
``v ~ N(0, r[k])`` [rad^2] (NaN = no measurement). The steady-state smoother passes angle content below about
``(s_j / r)^(1/6) / (2 pi)`` [Hz]. The equations are exactly filterpy's ``KalmanFilter.predict/update`` (Joseph
form) and ``rts_smoother``, vectorised over a batch of independent series so that 8 angles x 10k samples take
a fraction of a second (tested against filterpy to 1e-10).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SmoothedSeries:
    """Smoothed states of B series over N samples.

    Attributes:
        q: (B, N) angle [rad].
        qd: (B, N) angular rate [rad/s].
        qdd: (B, N) angular acceleration [rad/s^2].
        q_std: (B, N) 1-sigma of the smoothed angle [rad].
        covariance: (B, N, 3, 3) smoothed state covariance.
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    q_std: np.ndarray
    covariance: np.ndarray


def transition_matrix(dt_s: float) -> np.ndarray:
    """Constant-acceleration transition F (3, 3) over ``dt_s`` [s]."""
    return np.array([[1.0, dt_s, 0.5 * dt_s**2], [0.0, 1.0, dt_s], [0.0, 0.0, 1.0]])


def white_jerk_process_noise(dt_s: float, jerk_psd_rad2_s5: float) -> np.ndarray:
    """Discretised process noise Q (3, 3) of white jerk with PSD ``jerk_psd_rad2_s5`` [rad^2/s^5]."""
    d = dt_s
    q = np.array(
        [
            [d**5 / 20.0, d**4 / 8.0, d**3 / 6.0],
            [d**4 / 8.0, d**3 / 3.0, d**2 / 2.0],
            [d**3 / 6.0, d**2 / 2.0, d],
        ]
    )
    return jerk_psd_rad2_s5 * q


def initial_covariance(r0_rad2: np.ndarray, rate_std_rad_s: float, acc_std_rad_s2: float) -> np.ndarray:
    """Diagonal initial covariance (B, 3, 3) from the first measurement variance and prior rate/acceleration std."""
    b = r0_rad2.shape[0]
    p0 = np.zeros((b, 3, 3))
    p0[:, 0, 0] = r0_rad2
    p0[:, 1, 1] = rate_std_rad_s**2
    p0[:, 2, 2] = acc_std_rad_s2**2
    return p0


def kalman_rts(
    z_rad: np.ndarray,
    r_rad2: np.ndarray,
    dt_s: float,
    jerk_psd_rad2_s5: float,
    *,
    x0: np.ndarray | None = None,
    p0: np.ndarray | None = None,
) -> SmoothedSeries:
    """Filter and smooth B angle series at once.

    Args:
        z_rad: (B, N) measured angles [rad], NaN where missing.
        r_rad2: (B, N) measurement variance [rad^2] (ignored where z is NaN).
        dt_s: Sample interval [s].
        jerk_psd_rad2_s5: White-jerk PSD s_j [rad^2/s^5].
        x0: (B, 3) initial state; default ``[first finite z, 0, 0]``.
        p0: (B, 3, 3) initial covariance; default ``diag(r at the first sample, (2 rad/s)^2, (20 rad/s^2)^2)``.

    Returns:
        The smoothed series; all-NaN rows for series without any measurement.
    """
    z = np.atleast_2d(np.asarray(z_rad, dtype=float))
    r = np.broadcast_to(np.atleast_2d(np.asarray(r_rad2, dtype=float)), z.shape)
    n_series, n = z.shape
    has = np.isfinite(z)
    any_meas = has.any(axis=1)
    if x0 is None:
        first = np.argmax(has, axis=1)
        z_first = np.where(any_meas, z[np.arange(n_series), first], 0.0)
        x0 = np.column_stack([z_first, np.zeros(n_series), np.zeros(n_series)])
    if p0 is None:
        first = np.argmax(has, axis=1)
        r_first = np.where(any_meas, r[np.arange(n_series), first], 1.0)
        p0 = initial_covariance(np.maximum(r_first, 1e-12), 2.0, 20.0)
    f = transition_matrix(dt_s)
    qn = white_jerk_process_noise(dt_s, jerk_psd_rad2_s5)

    x_prior = np.empty((n, n_series, 3))
    p_prior = np.empty((n, n_series, 3, 3))
    x_post = np.empty((n, n_series, 3))
    p_post = np.empty((n, n_series, 3, 3))
    x = np.array(x0, dtype=float)
    p = np.array(p0, dtype=float)
    eye = np.eye(3)
    z_t = np.where(has, z, 0.0).T
    r_t = np.where(has, r, 1.0).T
    has_t = has.T
    for k in range(n):
        # filterpy order per step: predict, then update (batch_filter); the first step predicts from x0 too.
        x = x @ f.T
        p = f @ p @ f.T + qn
        x_prior[k] = x
        p_prior[k] = p
        s = p[:, 0, 0] + r_t[k]
        gain = p[:, :, 0] / s[:, None]
        gain = np.where(has_t[k][:, None], gain, 0.0)
        x = x + gain * (z_t[k] - x[:, 0])[:, None]
        i_kh = eye - gain[:, :, None] * eye[0][None, None, :]
        p = i_kh @ p @ np.transpose(i_kh, (0, 2, 1)) + (r_t[k] * has_t[k])[:, None, None] * (
            gain[:, :, None] * gain[:, None, :]
        )
        x_post[k] = x
        p_post[k] = p

    xs = x_post.copy()
    ps = p_post.copy()
    for k in range(n - 2, -1, -1):
        c = p_post[k] @ f.T @ np.linalg.inv(p_prior[k + 1])
        xs[k] = x_post[k] + np.einsum("bij,bj->bi", c, xs[k + 1] - x_prior[k + 1])
        ps[k] = p_post[k] + c @ (ps[k + 1] - p_prior[k + 1]) @ np.transpose(c, (0, 2, 1))

    xs = np.transpose(xs, (1, 0, 2))
    ps = np.transpose(ps, (1, 0, 2, 3))
    xs[~any_meas] = np.nan
    ps[~any_meas] = np.nan
    return SmoothedSeries(
        q=xs[:, :, 0],
        qd=xs[:, :, 1],
        qdd=xs[:, :, 2],
        q_std=np.sqrt(np.maximum(ps[:, :, 0, 0], 0.0)),
        covariance=ps,
    )
