"""The degree of a per-phase constraint phi_j(theta): the lowest one the data resolve (seed 004 eq. 5.1).

The seed fits every phi_j as a cubic. A relation the cubic cannot follow (an arm swinging forward and back
while the thigh rises, a trunk leaning while the thigh stalls) leaves a shape error that no averaging removes;
a higher degree everywhere would fit noise. :func:`select_degree` keeps the lowest degree that the highest
determinable fit does not improve beyond the angle's own uncertainty (a chi-square test of the nested fits);
:mod:`imupipe.vhc.fit` calls it per phase and coordinate with the RMS of ``q_std`` (the pooled fits, the
controller's constraint, keep the configured degree).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.stats import chi2

from imupipe.vhc.basis import SyncFunction, constrained_lstsq, legendre_design


def lstsq_function(
    theta_rad: np.ndarray,
    y_rad: np.ndarray,
    lo: float,
    hi: float,
    degree: int,
    rest: Sequence[tuple[float, float]],
) -> SyncFunction:
    """The degree-``degree`` least-squares phi through finite samples, under the equality points ``rest``.

    Args:
        theta_rad: Finite generator samples (M,) [rad].
        y_rad: The coordinate's finite samples (M,) [rad].
        lo: Lower end of the scaling range [rad].
        hi: Upper end [rad].
        degree: Polynomial degree d.
        rest: Equality points (theta_rest, q_rest) [rad] the function passes through.
    """
    a = legendre_design(theta_rad, lo, hi, degree)
    cm = legendre_design(np.array([t for t, _ in rest]), lo, hi, degree) if rest else None
    dv = np.array([v for _, v in rest]) if rest else None
    return SyncFunction(lo, hi, constrained_lstsq(a, y_rad, cm, dv))


#: A residual this small [rad] is rounding, not misfit: a held (constant) coordinate with a zero sigma.
_ROUNDING_RAD = 1e-9


#: Confidence level of the degree test (:func:`select_degree`): a true degree is raised by noise alone in at
#: most 1 % of the fits.
LEVEL = 0.99


def select_degree(
    theta_rad: np.ndarray,
    y_rad: np.ndarray,
    lo: float,
    hi: float,
    *,
    min_degree: int,
    max_degree: int,
    noise_rad: float,
    rest: Sequence[tuple[float, float]] = (),
) -> SyncFunction:
    """The lowest-degree least-squares phi that the highest determinable degree does not significantly improve.

    With ``phi_top`` the fit of the highest degree the samples determine (at most ``max_degree``), degrees
    ``min_degree, min_degree + 1, ...`` are fitted in turn and the first that passes the chi-square test of the
    nested fits against the known noise is kept::

        sum_i (phi_d(theta_i) - phi_top(theta_i))^2 / sigma_q^2 <= chi2_{top - d}(LEVEL)

    Without equality points the left side is ``(RSS_d - RSS_top) / sigma_q^2`` (Pythagoras of nested least
    squares), which for a relation of degree d and white noise of sigma_q is chi-square with ``top - d``
    degrees of freedom: the F-test of the extra terms with the variance known instead of estimated. A sigma
    above the white noise (the fused ``q_std`` also holds the slow artefact) makes the test conservative: the
    degree rises only for a shape the noise cannot explain (an arm swinging while the trunk leans, a trunk
    leaning while the thigh stalls). None passing: ``phi_top``.

    Args:
        theta_rad: Finite generator samples (M,) [rad].
        y_rad: The coordinate's finite samples (M,) [rad].
        lo: Lower end of the scaling range [rad].
        hi: Upper end [rad].
        min_degree: First degree tried (the configured degree, seed: 3).
        max_degree: Highest degree tried.
        noise_rad: The coordinate's 1-sigma uncertainty sigma_q [rad] (RMS of ``q_std`` over the samples).
        rest: Equality points (theta_rest, q_rest) [rad] every candidate passes through.

    Returns:
        The chosen function (its ``degree`` says which).
    """
    top = min(max_degree, theta_rad.size - 1)
    if top <= min_degree:
        return lstsq_function(theta_rad, y_rad, lo, hi, min_degree, rest)
    f_top = lstsq_function(theta_rad, y_rad, lo, hi, top, rest)
    ref = f_top(theta_rad)
    var = max(float(noise_rad), _ROUNDING_RAD) ** 2
    for d in range(min_degree, top):
        f = lstsq_function(theta_rad, y_rad, lo, hi, d, rest)
        if float(np.sum((f(theta_rad) - ref) ** 2)) / var <= chi2.ppf(LEVEL, top - d):
            return f
    return f_top
