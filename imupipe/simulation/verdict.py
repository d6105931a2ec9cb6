"""Does a simulated closed loop converge to its motion? One verdict in words and numbers for simulation.json.

A controller with closed-loop multipliers inside the unit circle is locally stabilising (seed 004 eq. 4.69); the
nonlinear loop from a perturbed start shows whether the start lies in the region where that holds:

* a closed orbit converges when the distance to the orbit (eq. 4.30) in the last simulated period is below the
  one in the first;
* a finite motion converges when the transverse state ``x_perp = [I, y, yd]`` (eq. 4.59) at its arrival (the
  first sample whose projection reaches the end) is smaller than at the start. Orbital stabilisation does not
  correct the time along the motion, so the arrival is early or late; that is reported, not judged.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: A finite motion that arrives earlier than this fraction of its duration ran ahead of it [-].
EARLY_FRACTION = 0.2

#: Below this ``|x_perp|`` at the start the sampled loop's zero-order hold alone leaves as much at the arrival
#: (measured 0.019-0.024 at 1 kHz on the feasible sit-to-stand from its exact start): the verdict then judges
#: the hold, not the controller [-].
HOLD_FLOOR = 0.03

#: A finite motion that does not converge is blamed on the sampled hold when the same loop from the motion's exact
#: start (``simulation.json`` ``exact_start``) arrives with at least this fraction of the perturbed loop's
#: ``|x_perp|``: the offset then adds little to what the hold alone leaves [-].
HOLD_SHARE = 0.5


def closed_loop_verdict(doc: Mapping[str, Any], perturbation_rad: float | None = None) -> dict[str, Any]:
    """``{"converging": bool | None, "verdict": sentence}`` of a ``simulation.json`` document.

    Args:
        doc: :meth:`ClosedLoopResult.to_json` (plus ``"status"``), or the document of a diverged loop
            (``"status": "diverged"``, ``"reason"``).
        perturbation_rad: The start's offset of every joint [rad], named in the sentence; None: not named.

    Returns:
        ``converging``: True / False, None when the document has no figures to judge. With a model error
        (``doc["mass_mismatch"]`` non-zero) the sentence says how much (and, with the loop's mass estimate,
        ``doc["mass_scale_estimate"]``, what the loop measured).
    """
    start = "" if perturbation_rad is None else f" from {perturbation_rad:g} rad off every joint"
    start += _model_error(doc)
    if doc.get("status") == "diverged":
        return {
            "converging": False,
            "verdict": f"the closed loop{start} diverged: {doc.get('reason', 'left the orbit')}",
        }
    if "transverse_norm_at_arrival" in doc:
        x0, x1 = float(doc["transverse_norm_initial"]), float(doc["transverse_norm_at_arrival"])
        delay = float(doc.get("arrival_delay_s", 0.0))
        when = f"{abs(delay):.3g} s {'early' if delay < 0 else 'late'}" if delay else "on time"
        if not doc.get("arrived", True):
            return {
                "converging": False,
                "verdict": f"the finite motion{start} does not arrive at its end within the simulated time"
                f" (|x_perp| {x0:.3g} -> {x1:.3g})",
            }
        ok = x1 < x0
        what = "converges" if ok else "does not converge within the motion"
        tail = (
            ""
            if ok
            else _model_error_advice(doc)
            or _hold_advice(doc, x1)
            or _advice(x0, delay, float(doc.get("period_s", 0.0)), doc.get("start"))
        )
        return {
            "converging": ok,
            "verdict": f"the finite motion{start} {what}: |x_perp| {x0:.3g} at the start, {x1:.3g} at the"
            f" arrival ({when}){tail}",
        }
    per_period = doc.get("orbit_distance_per_period") or []
    if len(per_period) >= 2:
        d0, d1 = float(per_period[0]), float(per_period[-1])
        ok = d1 < d0
        what = "converges to" if ok else "does not converge to"
        return {
            "converging": ok,
            "verdict": f"the closed loop{start} {what} the orbit: distance {d0:.3g} in the first period,"
            f" {d1:.3g} in the last of {len(per_period)}",
        }
    return {"converging": None, "verdict": "one period simulated: no trend to judge"}


def _advice(x0: float, delay_s: float, period_s: float, start: Mapping[str, float] | None = None) -> str:
    """The likely cause of a finite motion that does not converge, as the verdict's tail (seed 004 §4.6).

    Args:
        x0: ``|x_perp|`` at the start [-].
        delay_s: The arrival's shift [s] (< 0: early).
        period_s: The motion's duration [s] (0: unknown).
        start: ``simulation.json`` ``start`` (:func:`imupipe.simulation.start.start_departure`); None: unknown.

    Returns:
        ``": ..."``: with a start below :data:`HOLD_FLOOR` the hold of the sampled loop; with an arrival earlier
        than :data:`EARLY_FRACTION` of the duration the offset's unplanned push along the motion (with its
        numbers from ``start``: the centre of mass's shift, the passive joint's gravity torque, theta's
        acceleration against the motion's), which the controller's authority over the timing cannot take out;
        otherwise the start outside the region of the linear design.
    """
    if x0 < HOLD_FLOOR:
        return (
            f": a start this close to the motion (|x_perp| {x0:.3g}) may be within what a sampled loop's"
            " zero-order hold alone leaves at the arrival (a higher simulation.control_rate_hz, or"
            " simulation.hold_compensation, lowers it)"
        )
    if period_s > 0 and delay_s < -EARLY_FRACTION * period_s:
        return (
            ": the offset runs the body ahead through the motion"
            + _push(start)
            + " and the controller has too little authority over its timing (the energy coordinate I, eq."
            " 4.62-4.64, scales with the motion's rate over alpha) to take that out along this slow motion:"
            " the start lies outside the region where the linear design holds for these weights; holding the"
            " lean instead (stiffer weights on y, the offsets that place the centre of mass over the passive"
            " joint: control.feasible_y_weight / feasible_yd_weight with control.Q empty, or the y entries of"
            " control.Q), a faster crawl of the feasible motion (control.feasible_min_rate_floor_rad_s: the"
            " authority grows with the rate) or a smaller simulation.perturbation_rad may bring it back"
        )
    return (
        ": the start lies outside the region where the linear design holds (a smaller"
        " simulation.perturbation_rad, or other control.Q / control.R weights)"
    )


def _hold_advice(doc: Mapping[str, Any], x_arrival: float) -> str:
    """The verdict's tail when the sampled hold, not the start's offset, leaves the arrival's ``|x_perp|``: the
    same loop from the exact start (``doc["exact_start"]``, :func:`imupipe.pipeline.control_chain.simulate`)
    arrives with at least :data:`HOLD_SHARE` of it; ``""`` otherwise or without that run."""
    exact = doc.get("exact_start")
    if not isinstance(exact, Mapping) or not exact.get("arrived", False):
        return ""
    x_exact = float(exact.get("transverse_norm_at_arrival", 0.0))
    if not x_exact >= HOLD_SHARE * x_arrival:
        return ""
    rate = exact.get("control_rate_hz")
    at = f" at {float(rate):g} Hz" if rate else ""
    return (
        f": from the motion's exact start the same sampled loop arrives at |x_perp| {x_exact:.3g}, so the"
        f" zero-order hold{at} leaves it, not the start's offset (simulation.hold_compensation = true evaluates"
        " the law half a sample ahead; a higher simulation.control_rate_hz lowers it)"
    )


def _push(start: Mapping[str, float] | None) -> str:
    """``" (...)"``: the start's unplanned push in numbers, or ``""`` without them."""
    if not start or "theta_accel_rad_s2" not in start:
        return ""
    parts = []
    if "com_shift_m" in start:
        parts.append(
            f"it moves the centre of mass {100 * abs(start['com_shift_m']):.2g} cm"
            f" {'forward' if start['com_shift_m'] > 0 else 'back'}"
        )
    if "passive_gravity_torque_change_nm" in start:
        parts.append(
            f"leaves the passive joint {abs(start['passive_gravity_torque_change_nm']):.3g} N m of gravity torque"
            " the motion does not plan for"
        )
    parts.append(
        f"theta starts at {start['theta_accel_rad_s2']:.3g} rad/s^2 against the motion's"
        f" {start['planned_theta_accel_rad_s2']:.3g}"
        + (f" (alpha {start['alpha_kg_m2']:.3g} kg m^2)" if "alpha_kg_m2" in start else "")
    )
    return " (" + ", ".join(parts) + ")"


def _model_error(doc: Mapping[str, Any]) -> str:
    """``" on a plant whose segment masses are +20 % off the model's (...)"``, or ``""`` without a model error."""
    mismatch = float(doc.get("mass_mismatch") or 0.0)
    if not mismatch:
        return ""
    text = f" on a plant whose segment masses are {100 * mismatch:+.3g} % off the controller's model"
    estimate = doc.get("mass_scale_estimate")
    if isinstance(estimate, Mapping) and "final" in estimate:
        value = float(estimate.get("at_arrival", estimate["final"]))
        text += f" (the loop's mass estimate: {value:.3g} x the model's, the truth {1 + mismatch:.3g})"
    else:
        text += " (the controller does not estimate it: simulation.mass_estimate_time_constant_s = 0)"
    return text


def _model_error_advice(doc: Mapping[str, Any]) -> str:
    """The verdict's tail for a plant off the model that the loop does not estimate; ``""`` otherwise.

    Every segment mass ``s`` times the model's leaves ``(s - 1)`` of the law's torque unmatched, which the
    transverse LQR's proportional gains balance only with a standing offset ``y``
    (:mod:`imupipe.simulation.mass_estimate`).
    """
    mismatch = float(doc.get("mass_mismatch") or 0.0)
    if not mismatch or isinstance(doc.get("mass_scale_estimate"), Mapping):
        return ""
    return (
        f": the law leaves {100 * abs(mismatch):.3g} % of the torque it commands unmatched on this plant (mostly"
        " gravity), which its proportional gains balance only with a standing offset of the joints from the"
        " motion; simulation.mass_estimate_time_constant_s (e.g. 0.05 s) has the sampled loop measure the body's"
        " mass scale and match it"
    )
