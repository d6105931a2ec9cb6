"""What the motion-generator tests share: a hand-made phase and the generator chosen on a preset's measured angles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from synth_cases import measured, true_case

from imupipe.motion.generator import choose_generator
from imupipe.motion.phases import detect_phases

#: White angle noise of :func:`synth_cases.measured` per segment [rad] (its default 0.3 deg).
SIGMA = np.radians(0.3)


@dataclass(frozen=True)
class HandPhase:
    """A hand-made phase (``kind``, inclusive sample indices) with its optional events [s]: a sit-down's landing
    (seat-on) or a rise's seat-off; None reads as unknown, as an absent event does."""

    kind: str
    start_index: int
    end_index: int
    landing_s: float | None = None
    seat_off_s: float | None = None


def chosen(name: str, seed: int):  # type: ignore[no-untyped-def]
    """Preset ``name`` with ``seed``: (case, q, qd, q_std, detected phases, the generator chosen on them), each
    joint's std that of the difference of two segments' white noise."""
    case = true_case(name, seed)
    q, qd = measured(case, seed)
    found = detect_phases(case.time_s, q, qd)
    std = {k: np.full(case.time_s.size, SIGMA * np.sqrt(2.0)) for k in q}
    return case, q, qd, std, found, choose_generator(case.time_s, q, std, found.transitions)
