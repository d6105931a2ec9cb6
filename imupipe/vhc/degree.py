"""The degree of a per-phase constraint phi_j(theta): the lowest one the data resolve (seed 004 eq. 5.1).

The seed fits every phi_j as a cubic. A relation the cubic cannot follow (an arm swinging forward and back
while the thigh rises, a trunk leaning while the thigh stalls) leaves a shape error that no averaging removes;
a higher degree everywhere would fit noise. :func:`select_degree` keeps the lowest degree that the highest
determinable fit would change by less than the angle's own uncertainty; :mod:`imupipe.vhc.fit` calls it per
phase and coordinate with the RMS of ``q_std`` (the pooled fits, the controller's constraint, keep the
configured degree).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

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
    """The lowest-degree least-squares phi that a higher degree would change by less than the noise.

    With ``phi_top`` the fit of the highest degree the samples determine (at most ``max_degree``), degrees
    ``min_degree, min_degree + 1, ...`` are fitted in turn and the first with

        sqrt(mean((phi_d(theta_i) - phi_top(theta_i))^2)) <= sigma_q

    is kept: the shape the extra terms would add is below the angle's own 1-sigma uncertainty, so the data do
    not resolve it (a discrepancy principle on the nested fits: without equality points the left side is
    ``sqrt((RSS_d - RSS_top) / M)`` by Pythagoras). White noise moves nested fits apart by only about
    ``sigma_q sqrt((top - d) / M)``, so noise alone never raises the degree; a relation the cubic cannot follow
    (an arm swinging while the trunk leans) does. None within it: ``phi_top``.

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
    tol = max(float(noise_rad), _ROUNDING_RAD)
    for d in range(min_degree, top):
        f = lstsq_function(theta_rad, y_rad, lo, hi, d, rest)
        if float(np.sqrt(np.mean((f(theta_rad) - ref) ** 2))) <= tol:
            return f
    return f_top
