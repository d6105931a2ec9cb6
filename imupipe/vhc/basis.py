"""Polynomial synchronisation functions phi(theta) in a well-conditioned basis (seed 004 eq. 5.1).

Inside, phi is a Legendre series in the scaled generator x = (2 theta - (lo + hi)) / (hi - lo) in [-1, 1] over
the phase's theta range [lo, hi]: the design matrix stays well conditioned at any degree, unlike raw powers of
theta (their columns are nearly collinear over a range like [-1.6, -0.1] rad). At the boundary the series is
converted exactly (polynomial algebra, no refit) to the contract's powers of the unscaled theta in [rad]::

    phi(theta) = sum_k c_k theta^k,   k = 0..d (low to high)

Derivatives phi'(theta), phi''(theta) are analytic (derivatives of the series, chain rule 2 / (hi - lo)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.polynomial import Legendre, Polynomial
from numpy.polynomial import legendre as leg


def scale(theta_rad: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Scaled generator x = (2 theta - (lo + hi)) / (hi - lo): [lo, hi] -> [-1, 1]."""
    return (2.0 * np.asarray(theta_rad, dtype=float) - (lo + hi)) / (hi - lo)


def legendre_design(theta_rad: np.ndarray, lo: float, hi: float, degree: int) -> np.ndarray:
    """Design matrix (N, degree + 1): Legendre polynomials P_0..P_d of the scaled theta."""
    return leg.legvander(scale(theta_rad, lo, hi), degree)


def monomial_design(theta_rad: np.ndarray, degree: int) -> np.ndarray:
    """Design matrix (N, degree + 1) of raw powers theta^0..theta^d (for the conditioning comparison)."""
    return np.vander(np.asarray(theta_rad, dtype=float), degree + 1, increasing=True)


@dataclass(frozen=True)
class SyncFunction:
    """One synchronisation function q_j = phi_j(theta) as a Legendre series over [lo, hi] (angles in [rad]).

    Attributes:
        lo: Lower end of the theta range [rad].
        hi: Upper end [rad] (hi > lo).
        legendre_coef: Coefficients (d + 1,) of P_0..P_d in the scaled x.
    """

    lo: float
    hi: float
    legendre_coef: np.ndarray

    @property
    def degree(self) -> int:
        """Polynomial degree of the function."""
        return int(self.legendre_coef.size - 1)

    @classmethod
    def identity(cls, lo: float, hi: float, degree: int) -> SyncFunction:
        """phi(theta) = theta exactly (the generator's own coordinate)."""
        c = np.zeros(degree + 1)
        c[0], c[1] = 0.5 * (lo + hi), 0.5 * (hi - lo)
        return cls(lo, hi, c)

    def _series(self) -> Legendre:
        return Legendre(self.legendre_coef, domain=[self.lo, self.hi])

    def __call__(self, theta_rad: np.ndarray) -> np.ndarray:
        """phi(theta) [rad]."""
        return leg.legval(scale(theta_rad, self.lo, self.hi), self.legendre_coef)

    def d1(self, theta_rad: np.ndarray) -> np.ndarray:
        """phi'(theta) [rad/rad], analytic."""
        return self._series().deriv(1)(np.asarray(theta_rad, dtype=float))

    def d2(self, theta_rad: np.ndarray) -> np.ndarray:
        """phi''(theta) [1/rad], analytic."""
        return self._series().deriv(2)(np.asarray(theta_rad, dtype=float))

    def monomial_coefficients(self) -> np.ndarray:
        """Exact powers of the unscaled theta, c_0..c_d low to high (contract ``vhc.json``)."""
        return self._monomial.copy()

    @cached_property
    def _monomial(self) -> np.ndarray:
        # converted once, by two small matrix products (numpy's series conversion composes polynomial objects:
        # ~1 ms a call, and vhc.json asks for 8 coordinates per phase)
        return monomial_from_legendre(self.legendre_coef, self.lo, self.hi)


def monomial_from_legendre(legendre_coef: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Powers of the unscaled theta, c_0..c_d (low to high), of ``sum_k a_k P_k(x)`` with x the scaled theta.

    Two exact linear maps: the monomial coefficients of each P_k in x (``leg2poly`` of the unit series), then
    the substitution ``x = s theta + o`` (``s = 2 / (hi - lo)``, ``o = -(lo + hi) / (hi - lo)``) by the
    binomial expansion of each power; the result equals ``Legendre(a, domain=[lo, hi]).convert(kind=Polynomial)``
    to rounding.
    """
    a = np.asarray(legendre_coef, dtype=float)
    d = a.size - 1
    in_x = _legendre_to_power(d) @ a
    s, o = 2.0 / (hi - lo), -(lo + hi) / (hi - lo)
    out = np.zeros(d + 1)
    for j in range(d + 1):  # (s theta + o)^j = sum_i C(j, i) s^i o^(j - i) theta^i
        for i in range(j + 1):
            out[i] += in_x[j] * math.comb(j, i) * s**i * o ** (j - i)
    return out


_POWER: dict[int, np.ndarray] = {}


def _legendre_to_power(d: int) -> np.ndarray:
    """(d + 1, d + 1): column k holds the coefficients of P_k in powers of x, low to high."""
    m = _POWER.get(d)
    if m is None:
        m = np.zeros((d + 1, d + 1))
        for k in range(d + 1):
            col = leg.leg2poly(np.eye(d + 1)[k])
            m[: col.size, k] = col
        _POWER[d] = m
    return m


def monomial_roundoff_bound(coef: np.ndarray, lo: float, hi: float) -> float:
    """Bound [rad] on the rounding error of evaluating contract coefficients anywhere in [lo, hi].

    4 (d + 1) eps max_theta sum_k |c_k| |theta|^k: Horner's error bound plus the coefficients' own rounding.
    Small when theta stays near 0 (a thigh range of [-1.5, 0] rad: ~1e-14 rad); large for a narrow range far
    from 0, where the powers of theta cancel (the reason the fit itself runs in the scaled basis).
    """
    c = np.abs(np.asarray(coef, dtype=float))
    th = np.linspace(lo, hi, 64)
    return float(4 * c.size * np.finfo(float).eps * np.max(Polynomial(c)(np.abs(th))))


def polyval_monomial(coef: np.ndarray, theta_rad: np.ndarray) -> np.ndarray:
    """sum_k c_k theta^k for contract coefficients (low to high)."""
    return Polynomial(np.asarray(coef, dtype=float))(np.asarray(theta_rad, dtype=float))


def constrained_lstsq(
    a: np.ndarray, b: np.ndarray, c: np.ndarray | None = None, d: np.ndarray | None = None
) -> np.ndarray:
    """argmin ||a x - b||_2 subject to c x = d, by the null-space method.

    x = x_p + N z with x_p the minimum-norm solution of c x = d and N an orthonormal basis of ker(c) (from the
    SVD), then z the least-squares solution of (a N) z = b - a x_p. Equivalent to the KKT system
    [[a^T a, c^T], [c, 0]] [x; lam] = [a^T b; d] but without squaring the condition number of a.
    """
    if c is None or c.size == 0:
        return np.linalg.lstsq(a, b, rcond=None)[0]
    assert d is not None
    xp, null = particular_and_null_space(c, d)
    if null.shape[1] == 0:
        return xp
    z = np.linalg.lstsq(a @ null, b - a @ xp, rcond=None)[0]
    return xp + null @ z


def particular_and_null_space(c: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A solution ``x_p`` of ``c x = d`` (least squares, minimum norm) and an orthonormal basis ``N`` (columns)
    of the null space of ``c`` (singular values below 1e-12 of the largest count as zero): every solution is
    ``x_p + N z``. The shared step of the constrained least squares from the data and from its normal equations.
    """
    xp = np.linalg.lstsq(c, d, rcond=None)[0]
    _, s, vt = np.linalg.svd(c)
    rank = int(np.sum(s > s[0] * 1e-12)) if s.size else 0
    return xp, vt[rank:].T
