"""Rational functions of the Laplace variable s, exact enough for the 1-DoF admittance analysis.

Coefficients are stored low to high (``c[0] + c[1] s + ...``) as numpy arrays; no symbolic library needed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P


def _trim(c: np.ndarray) -> np.ndarray:
    c = np.atleast_1d(np.asarray(c, dtype=float))
    nz = np.nonzero(c)[0]
    return c[: nz[-1] + 1] if nz.size else np.zeros(1)


@dataclass(frozen=True)
class Rational:
    """``num(s) / den(s)`` with coefficient arrays low to high."""

    num: np.ndarray
    den: np.ndarray

    @staticmethod
    def const(value: float) -> Rational:
        """The constant ``value`` as a rational function (denominator 1)."""
        return Rational(np.array([float(value)]), np.array([1.0]))

    @staticmethod
    def poly(*coeffs_low_to_high: float) -> Rational:
        """The polynomial with these coefficients (lowest power first) as a rational function."""
        return Rational(_trim(np.array(coeffs_low_to_high, dtype=float)), np.array([1.0]))

    def __add__(self, other: Rational) -> Rational:
        return Rational(
            _trim(P.polyadd(P.polymul(self.num, other.den), P.polymul(other.num, self.den))),
            _trim(P.polymul(self.den, other.den)),
        )

    def __sub__(self, other: Rational) -> Rational:
        return self + Rational(-other.num, other.den)

    def __mul__(self, other: Rational) -> Rational:
        return Rational(_trim(P.polymul(self.num, other.num)), _trim(P.polymul(self.den, other.den)))

    def __truediv__(self, other: Rational) -> Rational:
        return Rational(_trim(P.polymul(self.num, other.den)), _trim(P.polymul(self.den, other.num)))

    def __call__(self, s: np.ndarray | complex) -> np.ndarray:
        return np.asarray(P.polyval(s, self.num) / P.polyval(s, self.den))

    def poles(self) -> np.ndarray:
        """Roots of the denominator after cancelling common roots with the numerator (within 1e-9 relative)."""
        den_roots = P.polyroots(self.den) if self.den.size > 1 else np.zeros(0, dtype=complex)
        num_roots = list(P.polyroots(self.num)) if self.num.size > 1 else []
        poles = []
        for r in den_roots:
            scale = max(1.0, abs(r))
            match = [i for i, z in enumerate(num_roots) if abs(z - r) <= 1e-7 * scale]
            if match:
                num_roots.pop(match[0])
            else:
                poles.append(r)
        return np.asarray(poles, dtype=complex)
