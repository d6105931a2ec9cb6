"""Is the controller's orbit the recorded motion? Where it lies against the fitted VHC, in words and numbers.

A polynomial VHC is fitted over the recorded range of the generator; beyond it the polynomial is extrapolated,
not the person's motion, so an orbit (and its multipliers, and any simulation on it) outside that range
describes another motion. The zeros of alpha on the fitted path (:mod:`imupipe.dynamics.singular`) say whether
a motion with the passive joint can follow it at all, and which other passive joint would allow it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from imupipe.dynamics.reduced import VirtualConstraint, reduced_dynamics
from imupipe.dynamics.singular import describe, passive_joint_survey, singular_points
from imupipe.dynamics.transverse import TransverseSystem


def orbit_validity(
    system: TransverseSystem,
    theta_range: tuple[float, float],
    *,
    theta0_given: bool,
    fitted: VirtualConstraint | None = None,
) -> dict[str, Any]:
    """Where the orbit lies against the fitted VHC (``control.json`` ``validity``).

    The fitted generator range, the zeros of alpha in it (and whether any rate passes them), the same for every
    other choice of passive joint, the orbit's range and the fraction of it outside the data, with sentences
    saying what that means.

    Args:
        system: The transverse linearisation the controller was designed on (model, constraint, orbit).
        theta_range: The fitted range of the generator [rad].
        theta0_given: Whether the orbit's start was set by the user (``control.theta0_rad``).
        fitted: The fitted path when the controller drives another constraint (the nearest feasible one): the
            zeros of alpha are those of the fitted path. None: the system's own constraint is the fitted one.

    Returns:
        ``theta_range_fitted``, ``alpha_zeros_in_fitted_range``, ``singular_points``, ``passive_joint_survey``,
        ``passive_joints_allowing_the_path``, ``orbit_theta_range``, ``orbit_fraction_outside_fitted_range``,
        ``orbit_within_fitted_range``, ``orbit_distance_to_alpha_zero_rad``, the integral series' convergence,
        ``diagnosis`` and ``passive_joint_diagnosis`` (sentences).
    """
    orbit = system.orbit
    lo, hi = float(min(theta_range)), float(max(theta_range))
    path = system.vhc if fitted is None else fitted
    points = singular_points(reduced_dynamics(system.model, path), lo, hi)
    zeros = [p.theta for p in points]
    survey = passive_joint_survey(system.model, path, lo, hi)
    th = np.asarray(orbit.theta, float)
    tol = 1e-9 * max(1.0, hi - lo)  # an end event located to ~1e-12 rad is not "outside"
    outside = float(np.mean((th < lo - tol) | (th > hi + tol)))
    o_lo, o_hi = float(th.min()), float(th.max())
    margin = float(min(abs(z - t) for z in zeros for t in (o_lo, o_hi))) if zeros else None
    within = outside == 0.0
    gen = system.vhc.generator
    passive = system.model.passive_joint
    if within:
        text = f"the orbit stays inside the fitted {gen} range"
    else:
        text = (
            f"the orbit ({gen} in [{o_lo:.4g}, {o_hi:.4g}] rad) lies {100 * outside:.0f} % outside the fitted"
            f" range [{lo:.4g}, {hi:.4g}] rad: there the VHC is the cubic extrapolated, not the recorded motion,"
            " so the orbit, its multipliers and any simulation on it are not the person's motion"
        )
    if points:
        text += "; " + describe(points, gen, passive)
        if not all(p.passable for p in points):
            text += (
                f", so no motion with a passive {passive} follows the fitted path from one end to the other"
                f" (a torque at the {passive} is needed there)"
            )
            if fitted is not None:
                text += "; the controller drives the nearest constraint that allows it (feasible_constraint)"
    feasible = [j for j, pts in survey.items() if all(p.passable for p in pts)]
    others = "; ".join(describe(pts, gen, j) for j, pts in survey.items() if j != passive)
    survey_text = (f"other passive joints: {others}. " if others else "") + (
        f"Passive joints the whole fitted path allows: {', '.join(feasible)}"
        if feasible
        else "No single passive joint allows the whole fitted path (the zeros of alpha are points of the path,"
        " so another generator does not move them)"
    )
    return {
        "theta_range_fitted": [lo, hi],
        "theta0_source": "control.theta0_rad" if theta0_given else "start of the fitted range",
        "alpha_zeros_in_fitted_range": zeros,
        "singular_points": [p.to_json() for p in points],
        "passive_joint_survey": {j: [p.to_json() for p in pts] for j, pts in survey.items()},
        "passive_joints_allowing_the_path": feasible,
        "orbit_theta_range": [o_lo, o_hi],
        "orbit_fraction_outside_fitted_range": outside,
        "orbit_within_fitted_range": within,
        "orbit_distance_to_alpha_zero_rad": margin,
        "integral_series_converged": bool(orbit.integral.is_accurate),
        "integral_series_tail": float(orbit.integral.series_tail),
        "diagnosis": text,
        "passive_joint_diagnosis": survey_text,
    }
