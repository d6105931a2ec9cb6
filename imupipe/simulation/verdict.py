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


def closed_loop_verdict(doc: Mapping[str, Any], perturbation_rad: float | None = None) -> dict[str, Any]:
    """``{"converging": bool | None, "verdict": sentence}`` of a ``simulation.json`` document.

    Args:
        doc: :meth:`ClosedLoopResult.to_json` (plus ``"status"``), or the document of a diverged loop
            (``"status": "diverged"``, ``"reason"``).
        perturbation_rad: The start's offset of every joint [rad], named in the sentence; None: not named.

    Returns:
        ``converging``: True / False, None when the document has no figures to judge.
    """
    start = "" if perturbation_rad is None else f" from {perturbation_rad:g} rad off every joint"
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
        tail = "" if ok else _advice(x0, delay, float(doc.get("period_s", 0.0)))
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


def _advice(x0: float, delay_s: float, period_s: float) -> str:
    """The likely cause of a finite motion that does not converge, as the verdict's tail (seed 004 §4.6).

    Args:
        x0: ``|x_perp|`` at the start [-].
        delay_s: The arrival's shift [s] (< 0: early).
        period_s: The motion's duration [s] (0: unknown).

    Returns:
        ``": ..."``: with a start below :data:`HOLD_FLOOR` the hold of the sampled loop; with an arrival earlier
        than :data:`EARLY_FRACTION` of the duration the offset's energy, which the controller cannot take out
        along this motion (stiffer weights trade it for a large transient and torque); otherwise the start
        outside the region of the linear design.
    """
    if x0 < HOLD_FLOOR:
        return (
            f": a start this close to the motion (|x_perp| {x0:.3g}) may be within what a sampled loop's"
            " zero-order hold alone leaves at the arrival (a higher simulation.control_rate_hz, or the"
            " hold compensation of a control spec, lowers it)"
        )
    if period_s > 0 and delay_s < -EARLY_FRACTION * period_s:
        return (
            ": the offset runs the body ahead through the motion and the controller has too little authority"
            " over its timing (the energy coordinate I) to take that out: the start lies outside the region"
            " where the linear design holds for this motion (a smaller simulation.perturbation_rad; stiffer"
            " control.Q weights on y trade the early arrival for a large transient and torque)"
        )
    return (
        ": the start lies outside the region where the linear design holds (a smaller"
        " simulation.perturbation_rad, or other control.Q / control.R weights)"
    )
