"""The body's events per repetition and the clinical figures, from the true motion (continuous time).

Per repetition (one rise and one sit-down; a standing start sits first):

* ``trunk_flexion_start_s``: the rise's first movement (the trunk starts leaning forward from the seated rest).
* ``seat_off_s``: the hip joint centre rises :data:`SEAT_CLEARANCE_M` above its height in the seated rest before
  the rise: the criterion of :mod:`imupipe.balance.seat` (clearance = its default
  ``SupportGeometry.seat_clearance_m``), here as the exact crossing time rather than the last sample below it.
* ``full_extension_s``: the body reaches the standing rest; without one (a standing turn-round), the instant the
  hip joint centre is highest between the rise and the sit-down.
* ``descent_start_s``: the sit-down's first movement (the end of the standing rest; the same instant as
  ``full_extension_s`` at a turn-round).
* ``seat_on_s``: the hip joint centre comes back within the clearance of its height in the seated rest after.
* ``sit_end_s``: the sit-down's motion ends (after the landing's settling when it overshoots).

Durations: rise = full extension - trunk flexion start; sit = seat-on - descent start. Clinical figures:
``five_times_sts_s`` (5xSTS: first movement to the last seat-on), ``count_30s`` (30-s chair stand: the rises
whose full extension falls within 30 s of the first movement, plus one in progress at 30 s whose hip is past
half-way from the seat to its full-extension height).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from imupipe.balance.zmp import SupportGeometry
from imupipe.synth import kinematics
from imupipe.synth.motion import SIT_TO_STAND, STAND_TO_SIT, Motion, Transition
from imupipe.synth.protocols import TEST_WINDOW_S

#: Rise of the hip joint centre above its seated height at which the seat stops bearing load [m].
SEAT_CLEARANCE_M = SupportGeometry().seat_clearance_m
_GRID_S = 0.002


@dataclass(frozen=True)
class RepetitionEvents:
    """The events of one repetition [s, trial time] (module docstring) and its seat heights [m]."""

    index: int
    trunk_flexion_start_s: float
    seat_off_s: float
    full_extension_s: float
    descent_start_s: float
    seat_on_s: float
    sit_end_s: float
    seat_height_before_m: float
    seat_height_after_m: float

    @property
    def rise_duration_s(self) -> float:
        """Rise duration, trunk flexion start to full extension [s]."""
        return self.full_extension_s - self.trunk_flexion_start_s

    @property
    def sit_duration_s(self) -> float:
        """Sit duration, descent start to seat-on [s]."""
        return self.seat_on_s - self.descent_start_s


def hip_height_m(motion: Motion, body: kinematics.Body, time_s: np.ndarray) -> np.ndarray:
    """Height (N,) [m] of the hip joint centre above the floor at ``time_s`` (foot fixed)."""
    q, _, _, _ = motion.evaluate(np.atleast_1d(np.asarray(time_s, dtype=float)))
    return kinematics.model_point(body, q, "trunk", np.zeros(3))[:, 2]


def _crossing(
    motion: Motion, body: kinematics.Body, t0: float, t1: float, level: float, rising: bool
) -> float:
    """First time in [t0, t1] [s] at which the hip height crosses ``level`` [m] upwards (or downwards)."""
    grid = np.arange(t0, t1 + _GRID_S, _GRID_S)
    z = hip_height_m(motion, body, grid) - level
    past = z > 0 if rising else z <= 0
    k = int(np.argmax(past))
    if not past[k]:
        return math.nan
    if k == 0:
        return float(grid[0])

    def f(t: float) -> float:
        return float(hip_height_m(motion, body, np.array([t]))[0] - level)

    return float(brentq(f, grid[k - 1], grid[k], xtol=1e-9))


def _highest(motion: Motion, body: kinematics.Body, t0: float, t1: float) -> float:
    """Time [s] in [t0, t1] at which the hip joint centre is highest."""
    res = minimize_scalar(
        lambda t: -float(hip_height_m(motion, body, np.array([t]))[0]),
        bounds=(t0, t1),
        method="bounded",
        options={"xatol": 1e-7},
    )
    return float(res.x)


def repetition_events(motion: Motion, body: kinematics.Body) -> list[RepetitionEvents]:
    """The events of every complete repetition (a rise and a sit-down) in time order."""
    trs = motion.transitions
    seated_start = motion.initial_posture == "seated"
    seat_z = kinematics.model_point(body, motion.seated_poses, "trunk", np.zeros(3))[:, 2]
    out = []
    for rep in range(len(trs) // 2):
        nxt_sit: Transition | None
        if seated_start:
            rise, sit = trs[2 * rep], trs[2 * rep + 1]
            before, after = seat_z[rep], seat_z[rep + 1]
            nxt_sit = sit
        else:
            sit, rise = trs[2 * rep], trs[2 * rep + 1]
            before = after = seat_z[rep]
            nxt_sit = trs[2 * rep + 2] if 2 * rep + 2 < len(trs) else None
        seat_off = _crossing(motion, body, rise.start_s, rise.end_s, before + SEAT_CLEARANCE_M, rising=True)
        if nxt_sit is not None and nxt_sit.start_s < rise.end_s:
            full = descent_rise = _highest(motion, body, nxt_sit.start_s, rise.end_s)
        else:
            full, descent_rise = rise.end_s, (nxt_sit.start_s if nxt_sit is not None else math.nan)
        if seated_start:
            descent = descent_rise
        else:  # the sit-down of this repetition came first, from the standing rest before it
            prev = trs[2 * rep - 1] if rep > 0 else None
            descent = sit.start_s
            if prev is not None and sit.start_s < prev.end_s:
                descent = _highest(motion, body, sit.start_s, prev.end_s)
        seat_on = _crossing(motion, body, descent, sit.end_s, after + SEAT_CLEARANCE_M, rising=False)
        out.append(
            RepetitionEvents(
                rep, rise.start_s, seat_off, full, descent, seat_on, sit.end_s, float(before), float(after)
            )
        )
    return out


def clinical_figures(
    protocol: str, events: list[RepetitionEvents], motion: Motion, body: kinematics.Body
) -> dict[str, Any]:
    """The protocol's clinical figures (module docstring) and per-repetition rise and sit durations [s]."""
    out: dict[str, Any] = {
        "protocol": protocol,
        "rise_durations_s": [e.rise_duration_s for e in events],
        "sit_durations_s": [e.sit_duration_s for e in events],
    }
    if not events:
        return out
    first = min(e.trunk_flexion_start_s for e in events)
    out["first_movement_s"] = first
    out["last_seat_on_s"] = max(e.seat_on_s for e in events)
    if protocol == "5xSTS":
        out["five_times_sts_s"] = events[4].seat_on_s - first if len(events) >= 5 else math.nan
    window = TEST_WINDOW_S.get(protocol)
    if window is not None:
        stop = first + window
        count = sum(e.full_extension_s <= stop for e in events)
        for e in events:
            if e.trunk_flexion_start_s < stop < e.full_extension_s:
                z_stop, z_top = hip_height_m(motion, body, np.array([stop, e.full_extension_s]))
                count += bool(z_stop > e.seat_height_before_m + 0.5 * (z_top - e.seat_height_before_m))
        out["window_s"] = [first, stop]
        out["count_30s"] = int(count)
    return out


def events_dict(motion: Motion, body: kinematics.Body, protocol: str) -> dict[str, Any]:
    """``truth.json``'s ``repetitions``, ``clinical`` and ``seat`` entries, JSON-ready."""
    events = repetition_events(motion, body)
    reps = []
    for e in events:
        d = asdict(e)
        d["rise_duration_s"], d["sit_duration_s"] = e.rise_duration_s, e.sit_duration_s
        reps.append(d)
    order = (
        [SIT_TO_STAND, STAND_TO_SIT] if motion.initial_posture == "seated" else [STAND_TO_SIT, SIT_TO_STAND]
    )
    return {
        "repetitions": reps,
        "repetition_order": order,
        "clinical": clinical_figures(protocol, events, motion, body),
        "seat": {
            "clearance_m": SEAT_CLEARANCE_M,
            "criterion": "hip joint centre within clearance_m of its seated-rest height (imupipe.balance.seat)",
            "heights_m": kinematics.model_point(body, motion.seated_poses, "trunk", np.zeros(3))[
                :, 2
            ].tolist(),
        },
    }


#: The detection targets of issue 12: a detected rise starts at most this long before the true seat-off [s] ...
RISE_LEAD_MAX_S = 0.5
#: ... and ends within this of the true full extension [s].
RISE_END_TOL_S = 0.15


def _span(phase: Any) -> tuple[str, float, float]:
    if isinstance(phase, Mapping):
        return str(phase["kind"]), float(phase["start_s"]), float(phase["end_s"])
    return str(phase.kind), float(phase.start_s), float(phase.end_s)


def score_phases(
    detected: Sequence[Any],
    repetitions: Sequence[Mapping[str, float]],
    *,
    lead_max_s: float = RISE_LEAD_MAX_S,
    end_tol_s: float = RISE_END_TOL_S,
) -> dict[str, Any]:
    """Detected transitions against the true events of each repetition (``truth.json`` ``repetitions``).

    Each true rise (first movement to full extension) and sit (descent start to seat-on) is matched with the
    detected transition of its kind that overlaps it most.

    Args:
        detected: Transitions with ``kind``, ``start_s``, ``end_s`` (``phases.json`` entries or objects) [s].
        repetitions: The true events per repetition.
        lead_max_s: A rise may start at most this long before the seat-off [s].
        end_tol_s: A rise must end within this of the full extension [s].

    Returns:
        ``n``, ``rises_found``, ``sits_found``, ``seat_off_inside`` (matched rise contains the seat-off),
        ``lead_ok`` (0 <= seat-off - rise start <= lead_max_s), ``end_ok`` (|rise end - full extension| <=
        end_tol_s), and per repetition ``lead_s`` and ``end_err_s`` [s] (NaN where no rise matched).
    """
    spans = [_span(p) for p in detected]

    def best(kind: str, a: float, b: float) -> tuple[str, float, float] | None:
        scored = [(min(e, b) - max(s, a), (k, s, e)) for k, s, e in spans if k == kind]
        scored = [x for x in scored if x[0] > 0]
        return max(scored, key=lambda x: x[0])[1] if scored else None

    rises = [best(SIT_TO_STAND, r["trunk_flexion_start_s"], r["full_extension_s"]) for r in repetitions]
    sits = [best(STAND_TO_SIT, r["descent_start_s"], r["seat_on_s"]) for r in repetitions]
    lead = [r["seat_off_s"] - p[1] if p else math.nan for p, r in zip(rises, repetitions, strict=True)]
    end = [
        abs(p[2] - r["full_extension_s"]) if p else math.nan for p, r in zip(rises, repetitions, strict=True)
    ]
    inside = [
        p is not None and p[1] <= r["seat_off_s"] <= p[2] for p, r in zip(rises, repetitions, strict=True)
    ]
    return {
        "n": len(repetitions),
        "rises_found": sum(p is not None for p in rises),
        "sits_found": sum(p is not None for p in sits),
        "seat_off_inside": sum(inside),
        "lead_ok": sum(0.0 <= x <= lead_max_s for x in lead if not math.isnan(x)),
        "end_ok": sum(x <= end_tol_s for x in end if not math.isnan(x)),
        "lead_s": lead,
        "end_err_s": end,
    }
