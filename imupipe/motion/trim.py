"""The monotone core of a sit-down that overshoots: the phase cut at the generator's turn after the landing.

An overshooting sit-down goes past the seated posture and returns: the hip sinks into the seat, the thigh turns
a few degrees beyond its seated angle, and the body settles back. No coordinate is then monotone over the whole
detected phase (which ends when the settling ends), yet the constrained part of the motion ends at the landing:
once the hip is on the seat (seat-on, :mod:`imupipe.motion.events`) the settling back is the seat's and the
tissues' doing, not the synchronised motion of the constraint q = Phi(theta) (seed 004 §6.1 needs theta
monotone only over the motion the constraint describes).

So a candidate generator whose only motion reversal (beyond the noise, :mod:`imupipe.motion.monotone`) is the
*trailing* one of a phase - theta turns at its running extreme and stays behind it up to the phase's end - and
whose turn comes at or after the phase's landing (the sit-down's seat-on; ``landing_s``) is used on the
phase's *monotone core*, from the phase's start to the turn; the trimmed part (turn to phase end, the size of
the reversal [rad], the coordinate) is reported. A reversal in the middle of the phase, one that starts before
the landing, and any phase without a known landing (a rise, or a sit-down whose seat-on the angles cannot tell)
are never trimmed: the generator is refused there as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from imupipe.motion.monotone import PhaseLike, ReversalSpan


@dataclass(frozen=True)
class Trim:
    """The part of a phase cut off: after the generator's turn (a tail, module doc) or before its onset (a lead,
    :mod:`imupipe.motion.lead`).

    Attributes:
        coordinate: The generator whose turn (or onset) it is.
        start_index, end_index: Samples of the trimmed part: the turn (the core's last sample, kept in the
            core) and the phase's last sample.
        start_s, end_s: Their times [s].
        size_rad: The reversal after the turn: the largest drawdown from theta at the turn [rad].
        noise_rad: 1-sigma of that difference [rad] (the reversal is motion when ``size_rad >= k noise_rad``).
        landing_s: The phase's landing (seat-on) [s]; the turn is at or after it (NaN for a lead).
        part: ``"tail"`` (the settling after the generator's turn, this module) or ``"lead"`` (a rise's seated
            lean before the generator starts to move, :mod:`imupipe.motion.lead`: then ``start_index`` is the
            phase's first sample, ``end_index`` the onset, kept in the core, and ``size_rad`` the generator's
            change over the lead, within the noise).
        seat_off_s: A lead's rise seat-off [s] (the onset is at or before it); NaN for a tail.
        moved_coordinate, moved_rad: A lead's coordinate that moved most while the generator did not (relative
            to its noise) and by how much [rad]; empty and 0 for a tail.
    """

    coordinate: str
    start_index: int
    end_index: int
    start_s: float
    end_s: float
    size_rad: float
    noise_rad: float
    landing_s: float
    part: str = "tail"
    seat_off_s: float = math.nan
    moved_coordinate: str = ""
    moved_rad: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """The trimmed interval as in ``generator.json`` / ``phases.json`` (times [s], sizes [rad]): a tail with
        its ``landing_s``, a lead with its ``seat_off_s``, ``moved_coordinate`` and ``moved_rad``."""
        out: dict[str, Any] = {
            "part": self.part,
            "coordinate": self.coordinate,
            "start_s": self.start_s,
            "end_s": self.end_s,
            "duration_s": self.end_s - self.start_s,
            "size_rad": self.size_rad,
            "noise_rad": self.noise_rad,
        }
        if self.part == "lead":
            return {
                **out,
                "seat_off_s": self.seat_off_s,
                "moved_coordinate": self.moved_coordinate,
                "moved_rad": self.moved_rad,
            }
        return {**out, "landing_s": self.landing_s}


def landing_s(phase: PhaseLike) -> float | None:
    """The phase's landing [s]: the sit-down's seat-on when the phase carries it (``Phase.landing_s``, e.g.
    :class:`imupipe.motion.phases.Phase`); None otherwise (a rise, a bare window, seat-on not found)."""
    return phase_event_s(phase, "landing_s")


def phase_event_s(phase: PhaseLike, name: str) -> float | None:
    """The phase's event ``name`` [s] (an attribute such as ``landing_s`` or ``seat_off_s``); None when the phase
    lacks it or it is None or not finite."""
    value = getattr(phase, name, None)
    if value is None or not math.isfinite(float(value)):
        return None
    return float(value)


def trailing_turn(
    name: str,
    time_s: np.ndarray,
    q_rad: np.ndarray,
    spans: tuple[ReversalSpan, ...],
    phase: PhaseLike,
) -> Trim | None:
    """The :class:`Trim` of a candidate over ``phase`` when its last motion reversal is a trailing one after the
    landing (module doc); None when there is nothing to trim or it may not be trimmed.

    Args:
        name: The candidate coordinate.
        time_s: Sample times (N,) [s] of the whole record (``phase`` indexes it).
        q_rad: The candidate (N,) [rad] over the whole record (NaN: unknown).
        spans: The candidate's reversal spans over the phase's finite samples
            (:func:`imupipe.motion.monotone.reversal_spans`).
        phase: The phase (``kind``, ``start_index``, ``end_index``, optional ``landing_s``).
    """
    land = landing_s(phase)
    motion = [s for s in spans if not s.is_noise]
    if land is None or not motion or spans[-1] is not motion[-1]:
        return None
    last = motion[-1]
    a, b = phase.start_index, phase.end_index
    t = np.asarray(time_s[a : b + 1], dtype=float)
    finite = np.isfinite(np.asarray(q_rad[a : b + 1], dtype=float))
    if not finite.any() or last.start_s < land or last.end_s < float(t[finite][-1]):
        return None  # before the landing, or theta comes back ahead of the turn before the phase ends
    turn = a + int(np.searchsorted(t, last.start_s))
    if turn <= a:
        return None
    return Trim(name, turn, b, last.start_s, float(t[-1]), last.size_rad, last.noise_rad, land)
