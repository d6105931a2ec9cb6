"""Which constraint the controller drives, and where its motion starts: the fitted VHC, or the nearest one a
passive joint allows (:mod:`imupipe.control.feasible`), with the recorded rates that problem is asked to match.

With the fitted constraint the orbit of the reduced dynamics starts where the user says (``theta0_rad``, the
start of the fitted range by default). With the feasible one it is the motion the feasibility problem found:
from the recorded start (or from rest), through the fitted range, to its end.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from imupipe.control.feasible import FeasibleVhc, FeasibleVhcProblem, solve_refined
from imupipe.dynamics.fitted_constraint import FittedConstraint
from imupipe.dynamics.model import PlanarModel
from imupipe.dynamics.recorded_phases import recorded_motion
from imupipe.dynamics.reduced import VirtualConstraint
from imupipe.dynamics.singular import path_passability
from imupipe.errors import ModelError
from imupipe.kinematics.result import AnglesResult
from imupipe.motion.monotone import PhaseLike

#: ``control.feasible_min_rate_floor_rad_s``'s default: the feasible motion's smallest rate inside its range is at
#: least this, whatever the person's own speed (up to the recorded mean rate) [rad/s]. The design's authority over
#: the timing coordinate ``I`` is ``b1 = 2 thetad g_v / alpha`` (eq. 4.64, proportional to the rate at each point
#: of the path), while the unplanned push of a start offset - ``theta``'s extra acceleration, the gravity torque
#: about the passive joint the path does not plan for over ``alpha`` (13-15 N m / 6 kg m^2) - does not depend on
#: the rate: it is an absolute figure, so the crawl it must not overrun is one too. Measured from +0.02 rad on
#: every joint (``benchmarks/CLOSED_LOOP_START.md``): the slow rises of seed 201 (quasi_static, tall_slow) crawling
#: at 0.11-0.18 rad/s (a quarter or 0.4 of their mean rate) leave the orbit; at 0.2 and 0.25 rad/s they converge;
#: the trials crawling at 0.165-0.2 rad/s converge. 0.25 leaves a margin over the largest failing 0.18.
DEFAULT_MIN_RATE_FLOOR_RAD_S = 0.25

#: The floor never lifts the smallest rate above this fraction of the person's recorded mean rate [-]: a floor
#: near the mean forces a near-constant-rate motion from rest (0.75 x the mean was refused by the feasible
#: solve on two of the three issue-12 trials); half the mean converged on both slow rises.
FLOOR_MAX_MEAN_FRACTION = 0.5


@dataclass(frozen=True)
class FeasibleSettings:
    """How the nearest feasible constraint is sought (the ``control.feasible_*`` settings; no defaults here:
    the config schema holds them).

    Attributes:
        degree: Polynomial degree of the result; None: the fitted degree + 2.
        end_at_rest: Require the motion to end at rest.
        alpha_margin: Minimum ``|alpha|`` relative to its scale along the fitted path [-].
        min_rate_rad_s: Minimum ``|thetad|`` inside the range [rad/s]; None: ``min_rate_fraction`` x the
            recorded mean rate.
        min_rate_fraction: See ``min_rate_rad_s`` [-].
        min_rate_floor_rad_s: With ``min_rate_rad_s`` None, the fraction's rate is raised to at least this, capped
            at :data:`FLOOR_MAX_MEAN_FRACTION` x the recorded mean rate [rad/s]; 0: no floor
            (:func:`feasible_min_rate`).
        max_rate_rad_s: Maximum ``|thetad|`` [rad/s]; None: the recorded peak rate of the generator.
        rom_deg: ``{joint: (lowest, highest)}`` [deg], the joints' range of motion
            (:mod:`imupipe.control.feasible_rom`); ``{}``: none.
        y_weight, yd_weight: With ``control.Q`` empty, the LQR weights on every ``y`` and every ``yd`` of the
            feasible motion's transverse state ``[I, y, yd]`` (``I`` weighs 1) [-] (:func:`feasible_q_weights`).
        n_intervals: Collocation intervals of the first solve [-].
        max_intervals: Most intervals the grid is doubled to while the solution fails a check between its
            points [-] (:func:`imupipe.control.feasible.solve_refined`).
    """

    degree: int | None
    end_at_rest: bool
    alpha_margin: float
    min_rate_rad_s: float | None
    min_rate_fraction: float
    min_rate_floor_rad_s: float
    max_rate_rad_s: float | None
    rom_deg: Mapping[str, Sequence[float]]
    y_weight: float
    yd_weight: float
    n_intervals: int
    max_intervals: int


@dataclass(frozen=True)
class OrbitStart:
    """Where the orbit of the fitted constraint starts (the ``control`` settings for it).

    Attributes:
        theta0_rad: theta at the start [rad]; None: the start of the fitted range.
        thetadot0_rad_s: Its rate [rad/s].
        stop_at_rest: End the orbit at its first rest point.
    """

    theta0_rad: float | None
    thetadot0_rad_s: float
    stop_at_rest: bool


@dataclass(frozen=True)
class ControlPlan:
    """The constraint the controller drives and the motion along it.

    Attributes:
        constraint: ``"fitted"`` or ``"feasible"``.
        reason: Why (``control.json`` ``constraint_reason``).
        polynomials: ``{joint: [c0, c1, ...]}`` of the driven constraint (monomials in theta [rad]).
        theta0_rad, thetadot0_rad_s: The orbit's start [rad], [rad/s].
        theta_end_rad: Where a finite motion ends [rad]; None: a closed orbit (or the first rest point).
        stop_at_rest: End the orbit at its first rest point.
        theta0_given: Whether the start was set by the user (the fitted constraint with ``theta0_rad``).
        feasible_block: ``control.json`` ``feasible_constraint`` (None with the fitted constraint).
        q_weights: The diagonal of the LQR's ``Q`` on ``[I, y, yd]`` (empty: the identity).
        q_source: Where ``q_weights`` come from (``control.json`` ``Q_source``).
    """

    constraint: str
    reason: str
    polynomials: dict[str, list[float]]
    theta0_rad: float
    thetadot0_rad_s: float
    theta_end_rad: float | None
    stop_at_rest: bool
    theta0_given: bool
    feasible_block: dict[str, Any] | None = None
    q_weights: tuple[float, ...] = ()
    q_source: str = "control.Q"


def choose_constraint(
    setting: str, model: PlanarModel, fitted: VirtualConstraint, theta_range: tuple[float, float]
) -> tuple[str, str]:
    """The constraint to drive and why.

    Args:
        setting: ``control.constraint``: ``"fitted"``, ``"feasible"`` or ``"auto"``.
        model: The planar model (its passive joint).
        fitted: The fitted constraint.
        theta_range: Its fitted theta range [rad].

    Returns:
        ``(constraint, why)``: ``setting``, or for ``"auto"`` the fitted path when a motion with the passive
        joint follows it over the fitted range and the nearest feasible one otherwise
        (:func:`imupipe.dynamics.singular.path_passability`).
    """
    if setting != "auto":
        return setting, f"control.constraint = {setting!r}"
    passable, why = path_passability(model, fitted, *theta_range)
    return ("fitted" if passable else "feasible"), f"control.constraint = 'auto': {why}"


def feasible_constraint(
    settings: FeasibleSettings,
    model: PlanarModel,
    fitted: VirtualConstraint,
    theta_range: tuple[float, float],
    angles: AnglesResult,
    phases: Sequence[PhaseLike],
    kind: str,
) -> tuple[FeasibleVhc, dict[str, Any]]:
    """The nearest VHC the passive joint allows over the fitted range, and its ``control.json`` block.

    Args:
        settings: The ``control.feasible_*`` settings.
        model: The planar model (its passive joint).
        fitted: The fitted constraint.
        theta_range: Its fitted theta range [rad].
        angles: The recorded angles (every model joint available).
        phases: The motion stage's generator phases.
        kind: The phase kind the controller drives.

    Returns:
        The solution (:class:`imupipe.control.feasible.FeasibleVhc`) and its block: the problem's recorded inputs,
        the deviation per joint, durations, the check, and where each rate came from.

    Raises:
        ModelError: The recorded phases do not move the generator (and no minimum rate is set), or the problem
            has no solution (:meth:`FeasibleVhcProblem.solve`, refined by :func:`~imupipe.control.feasible.solve_refined`).
    """
    s = settings
    polys = fitted.polynomials()
    rec = recorded_motion(model, fitted, angles, phases, kind, theta_range)
    min_rate, min_rate_source = feasible_min_rate(s, rec["mean_rate_rad_s"])
    if not min_rate > 0:
        raise ModelError(
            f"control: the recorded {kind} phases do not move the generator {fitted.generator} (mean rate"
            f" {rec['mean_rate_rad_s']:.3g} rad/s); set control.feasible_min_rate_rad_s"
        )
    start_rate = rec["start_rate_rad_s"] if rec["start_rate_rad_s"] >= min_rate else 0.0
    max_rate = s.max_rate_rad_s if s.max_rate_rad_s is not None else rec["peak_rate_rad_s"]
    problem = FeasibleVhcProblem(
        model,
        fitted.generator,
        polys,
        rec["theta_start"],
        rec["theta_end"],
        degree=s.degree,
        start_rate_rad_s=start_rate,
        end_at_rest=s.end_at_rest,
        alpha_margin=s.alpha_margin,
        min_rate_rad_s=min_rate,
        max_rate_rad_s=max_rate,
        generator_weights=None if fitted.is_joint_generator else fitted.weights_by_joint(),
        rom_deg=s.rom_deg,
        n_intervals=s.n_intervals,
    )
    result = solve_refined(problem, s.max_intervals)
    block = result.to_json()
    block["fitted_vhc_polynomials"] = {j: _trimmed(v) for j, v in polys.items()}
    block["recorded"] = {
        k: rec[k] for k in ("start_rate_rad_s", "mean_rate_rad_s", "peak_rate_rad_s", "duration_s")
    }
    block["min_rate_source"] = min_rate_source
    block["max_rate_source"] = (
        "control.feasible_max_rate_rad_s"
        if s.max_rate_rad_s is not None
        else "recorded peak rate of the generator"
    )
    block["start_source"] = (
        "recorded rate at the phase start"
        if start_rate
        else f"from rest (recorded start rate {rec['start_rate_rad_s']:.3g} rad/s below"
        f" the minimum rate {min_rate:.3g} rad/s)"
    )
    return result, block


def feasible_min_rate(settings: FeasibleSettings, mean_rate_rad_s: float) -> tuple[float, str]:
    """The feasible motion's smallest ``|thetad|`` inside its range and where it came from.

    Args:
        settings: The ``control.feasible_*`` settings.
        mean_rate_rad_s: The recorded mean ``|theta rate|`` of the driven phases [rad/s].

    Returns:
        ``(rate [rad/s], source)``: ``min_rate_rad_s`` when set; else ``max(min_rate_fraction x mean,
        min(min_rate_floor_rad_s, FLOOR_MAX_MEAN_FRACTION x mean))``: a slow person's fraction is raised to the
        floor (:data:`DEFAULT_MIN_RATE_FLOOR_RAD_S`: the start's unplanned push is absolute, the authority over
        the timing scales with the rate), never above half the person's own mean rate. A mean that is not positive and
        finite gives 0 (the caller refuses it).
    """
    s = settings
    if s.min_rate_rad_s is not None:
        return float(s.min_rate_rad_s), "control.feasible_min_rate_rad_s"
    mean = float(mean_rate_rad_s) if np.isfinite(mean_rate_rad_s) and mean_rate_rad_s > 0 else 0.0
    by_fraction = s.min_rate_fraction * mean
    source = f"control.feasible_min_rate_fraction = {s.min_rate_fraction:g} x the recorded mean rate {mean:.3g} rad/s"
    floor = min(float(s.min_rate_floor_rad_s), FLOOR_MAX_MEAN_FRACTION * mean)
    if floor > by_fraction:
        return floor, (
            f"control.feasible_min_rate_floor_rad_s = {s.min_rate_floor_rad_s:g} rad/s"
            + (
                f" (capped at {FLOOR_MAX_MEAN_FRACTION:g} x the recorded mean rate: {floor:.3g} rad/s)"
                if floor < s.min_rate_floor_rad_s
                else ""
            )
            + f", above {source} ({by_fraction:.3g} rad/s): the controller's authority over the timing of a slow"
            " crawl is too small for a start offset's push"
        )
    return by_fraction, source


def plan_control(
    setting: str,
    start: OrbitStart,
    feasible: FeasibleSettings,
    model: PlanarModel,
    fitted: FittedConstraint,
    angles: AnglesResult,
    phases: Sequence[PhaseLike],
    kind: str,
    q_weights: Sequence[float] = (),
) -> ControlPlan:
    """The constraint to drive (:func:`choose_constraint`), the motion along it and the LQR's ``Q`` weights.

    Args:
        setting: ``control.constraint``.
        start: The orbit's start on the fitted constraint.
        feasible: How the feasible constraint is sought.
        model: The planar model.
        fitted: The fitted constraint and its theta range.
        angles: The recorded angles the model is driven with.
        phases: The motion stage's generator phases.
        kind: The phase kind the controller drives.
        q_weights: ``control.Q`` (the diagonal on ``[I, y, yd]``); empty: the identity, or on the feasible
            motion :func:`feasible_q_weights`.

    Returns:
        The plan: with the feasible constraint its polynomials and the motion its problem found (start rate,
        end, rest); with the fitted one the fitted polynomials and ``start``.
    """
    vhc, theta_range = fitted.constraint, fitted.theta_range
    constraint, reason = choose_constraint(setting, model, vhc, theta_range)
    if constraint == "feasible":
        result, block = feasible_constraint(feasible, model, vhc, theta_range, angles, phases, kind)
        p = result.problem
        return ControlPlan(
            constraint,
            reason,
            result.polynomials,
            p.theta_start,
            float(result.thetadot[0]),
            p.theta_end,
            p.end_at_rest,
            theta0_given=False,
            feasible_block=block,
            **_weights(q_weights, feasible_q_weights(feasible, model.n)),
        )
    theta0 = start.theta0_rad if start.theta0_rad is not None else float(theta_range[0])
    return ControlPlan(
        constraint,
        reason,
        vhc.polynomials(),
        theta0,
        start.thetadot0_rad_s,
        None,
        start.stop_at_rest,
        theta0_given=start.theta0_rad is not None and constraint == "fitted",
        **_weights(q_weights, None),
    )


def feasible_q_weights(settings: FeasibleSettings, n_joints: int) -> tuple[float, ...]:
    """The diagonal of ``Q`` on the feasible motion's ``[I, y (n-1), yd (n-1)]`` when ``control.Q`` is empty:
    ``(1, y_weight..., yd_weight...)``.

    The feasible motion from rest crawls with ``|alpha|`` on its margin, so the design's authority over ``I``
    (eq. 4.62-4.64, ``~2 thetad* / alpha``) is small: a start offset that leans the body over the passive joint
    runs it ahead. Holding ``y`` (the other joints' offsets from the path, which place the centre of mass over the
    passive joint) stiffly takes that out: on the issue-12 trials (``benchmarks/CLOSED_LOOP_START.md``) ``y``
    1000 / ``yd`` 30 converges from +0.02 rad on every joint (also from +0.03, +0.01, -0.02 and the exact start)
    with at most 302 N m, ``y`` never beyond its start value, the rate never above the motion's own peak;
    with ``Q = I`` two of the three do not converge.
    """
    m = n_joints - 1
    return (1.0, *([float(settings.y_weight)] * m), *([float(settings.yd_weight)] * m))


def _weights(given: Sequence[float], feasible: tuple[float, ...] | None) -> dict[str, Any]:
    if len(given):
        return {"q_weights": tuple(float(v) for v in given), "q_source": "control.Q"}
    if feasible is not None:
        return {
            "q_weights": feasible,
            "q_source": "control.feasible_y_weight and feasible_yd_weight (control.Q empty, the feasible motion)",
        }
    return {"q_weights": (), "q_source": "identity (control.Q empty)"}


def _trimmed(coefficients: Sequence[float]) -> list[float]:
    """Polynomial coefficients without trailing zeros (a held joint's constant stays ``[value]``)."""
    c = [float(x) for x in coefficients]
    while len(c) > 1 and c[-1] == 0.0:
        c.pop()
    return c
