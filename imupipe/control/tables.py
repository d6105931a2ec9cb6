"""Tables the transverse controller evaluates at run time: the orbit polygon (projection onto the moving Poincare
section, seed 004 Sec. 4.5.3), the gain table ``K(tau)`` (eq. 4.76) and Chebyshev series of the integral of motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev as cheb


@dataclass(frozen=True)
class OrbitTable:
    """The orbit ``(theta*(tau), thetad*(tau))`` sampled on a uniform grid, for the projection ``tau(x)``.

    Attributes:
        t_s: Grid ``(N,)`` [s] from 0 to ``period_s`` (for a periodic orbit the last point closes the curve).
        theta: ``theta*`` at the grid [rad], (N,).
        thetadot: ``thetad*`` at the grid [rad/s], (N,).
        weights: ``(w_theta, w_thetad)`` of the weighted distance [1/rad^2, s^2/rad^2].
        periodic: True for a closed orbit (``tau`` is taken modulo the period in the warm start).
    """

    t_s: np.ndarray
    theta: np.ndarray
    thetadot: np.ndarray
    weights: tuple[float, float]
    periodic: bool

    @staticmethod
    def from_samples(t_s: np.ndarray, theta: np.ndarray, thetadot: np.ndarray, periodic: bool) -> OrbitTable:
        """Table with the default weights ``1 / half-range^2`` of each phase-plane axis."""
        s_th = max(0.5 * float(np.ptp(theta)), 1e-6)
        s_thd = max(0.5 * float(np.ptp(thetadot)), 1e-6)
        return OrbitTable(
            np.asarray(t_s, float),
            np.asarray(theta, float),
            np.asarray(thetadot, float),
            (1.0 / s_th**2, 1.0 / s_thd**2),
            periodic,
        )

    @property
    def period_s(self) -> float:
        """Time span of the table [s]: the orbit's period or the finite motion's duration."""
        return float(self.t_s[-1] - self.t_s[0])

    def segment_projections(self, theta: float, thetadot: float) -> tuple[np.ndarray, np.ndarray]:
        """Weighted squared distance ``(N-1,)`` to every segment and the ``tau`` [s] of each foot point."""
        w0, w1 = self.weights
        d0, d1 = np.diff(self.theta), np.diff(self.thetadot)
        e0, e1 = theta - self.theta[:-1], thetadot - self.thetadot[:-1]
        den = np.maximum(w0 * d0 * d0 + w1 * d1 * d1, 1e-300)
        s = np.clip((w0 * e0 * d0 + w1 * e1 * d1) / den, 0.0, 1.0)
        r0, r1 = e0 - s * d0, e1 - s * d1
        dist2 = w0 * r0 * r0 + w1 * r1 * r1
        tau = self.t_s[:-1] + s * np.diff(self.t_s)
        return dist2, tau

    def project(
        self, theta: float, thetadot: float, tau_prev: float | None = None, window_s: float | None = None
    ) -> float:
        """``tau`` [s] of the orbit point nearest to ``(theta, thetad)`` (Sec. 4.5.3).

        Args:
            theta: Generator angle [rad].
            thetadot: Generator velocity [rad/s].
            tau_prev: Warm start: the previous ``tau`` [s]; the search keeps to segments within ``window_s``
                of it (modulo the period for a closed orbit), so ``tau`` stays continuous in time where the
                orbit comes close to itself. None searches the whole orbit (what the exported C does).
            window_s: Half-width of the warm-start window [s]; default a quarter of the period.
        """
        dist2, tau = self.segment_projections(theta, thetadot)
        if tau_prev is not None:
            half = 0.25 * self.period_s if window_s is None else window_s
            gap = np.abs(tau - tau_prev)
            if self.periodic:
                gap = np.minimum(gap, self.period_s - gap)
            dist2 = np.where(gap <= half, dist2, np.inf)
        return float(tau[int(np.argmin(dist2))])


@dataclass(frozen=True)
class GainTable:
    """``K(tau)`` (eq. 4.76) on a uniform grid, linear interpolation, ``v = K(tau) x_perp``.

    Attributes:
        t_s: Uniform grid ``(N,)`` [s] from 0 to the period/duration.
        gains: ``K`` at the grid, ``(N, m, k)`` (m inputs, k = 2n - 1 transverse states).
    """

    t_s: np.ndarray
    gains: np.ndarray

    def __call__(self, tau: float) -> np.ndarray:
        """``K(tau)`` ``(m, k)``; ``tau`` is clipped to the grid."""
        t = self.t_s
        h = (t[-1] - t[0]) / (t.size - 1)
        s = (min(max(float(tau), float(t[0])), float(t[-1])) - t[0]) / h
        j = min(int(np.floor(s)), t.size - 2)
        w = s - j
        return (1.0 - w) * self.gains[j] + w * self.gains[j + 1]

    def flat_values(self) -> np.ndarray:
        """The gains as one row per grid point, entries ``K[i, j]`` row-major: ``(N, m k)``."""
        return self.gains.reshape(self.gains.shape[0], -1)


@dataclass(frozen=True)
class ChebyshevSeries:
    """``f(x) = sum_k c_k T_k(a + b x)`` (the integral's series, in a form casadi can also evaluate).

    Attributes:
        coefficients: ``c_k`` (K,).
        offset: ``a`` of the affine map of the domain onto ``[-1, 1]``.
        scale: ``b`` of the map.
    """

    coefficients: np.ndarray
    offset: float
    scale: float

    @staticmethod
    def from_numpy(series: cheb.Chebyshev) -> ChebyshevSeries:
        """The series of a numpy Chebyshev object (its coefficients and its domain map)."""
        off, scl = series.mapparms()
        return ChebyshevSeries(np.asarray(series.coef, float), float(off), float(scl))

    def __call__(self, x: float) -> float:
        """``f(x)``; ``x`` mapped into ``[-1, 1]`` (clipped: the caller checks the domain)."""
        u = min(max(self.offset + self.scale * x, -1.0), 1.0)
        k = np.arange(self.coefficients.size)
        return float(np.cos(k * np.arccos(u)) @ self.coefficients)
