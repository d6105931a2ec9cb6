"""Segmentation of a chair-rise recording into standing, stand_to_sit, seated and sit_to_stand, with the body's
events of every repetition and the clinical figures. No standing (or seated) pause is needed.

1. *Rest or motion* per sample from the velocities of every coordinate, relative to each one's noise
   (:mod:`imupipe.motion.activity`).
2. *Seatedness* per sample from the legs' angles (:mod:`imupipe.motion.posture`: the thigh, else the knee, else
   the shank), on levels read from the recording and checked against the physics.
3. *Posture episodes* by a two-threshold trigger on the seatedness (:mod:`imupipe.motion.episodes`); a seated
   excursion without the brief stop the seat imposes is not a sit.
4. *Body events* around each change of posture (:mod:`imupipe.motion.events`): a rise runs from the trunk's
   flexion start to full extension, with its seat-off; a sit-down from the descent start to the sit end, with its
   seat-on.
5. *Repetitions and clinical figures* (:mod:`imupipe.motion.clinical`).

NaN samples are unknown: gaps up to ``max_gap_s`` are bridged; no transition is reported across a longer gap.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from imupipe.errors import MotionGeneratorError
from imupipe.motion.activity import (
    activity_labels,
    bridge_gaps,
    refine_edges,
    velocity_noise,
)
from imupipe.motion.clinical import Repetition, clinical_figures, pair_repetitions
from imupipe.motion.episodes import SEATED, STANDING, Episode, find_episodes
from imupipe.motion.events import METHODS, RiseEvents, SitEvents, make_signals, transition_events
from imupipe.motion.params import PhaseParams
from imupipe.motion.posture import PostureSignal, posture_signal, velocity_from_angles

__all__ = ["Phase", "PhaseParams", "PhasesResult", "detect_phases"]

TRANSITION_KINDS = ("stand_to_sit", "sit_to_stand")


@dataclass(frozen=True)
class Phase:
    """One phase: ``kind`` in standing, stand_to_sit, seated, sit_to_stand; ``[start_s, end_s]`` in [s].

    ``start_index`` / ``end_index`` are sample indices (inclusive) into the input time base; ``confidence`` in
    [0, 1]; ``extra`` holds JSON-ready diagnostics and, for a transition, its body events [s].
    """

    kind: str
    start_s: float
    end_s: float
    start_index: int
    end_index: int
    confidence: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def is_transition(self) -> bool:
        """True for a stand-to-sit or sit-to-stand phase."""
        return self.kind in TRANSITION_KINDS

    @property
    def landing_s(self) -> float | None:
        """A sit-down's seat-on [s] (after it, a generator's trailing turn may be trimmed:
        :mod:`imupipe.motion.trim`); None for any other phase or when seat-on was not found."""
        value = self.extra.get("seat_on_s") if self.kind == "stand_to_sit" else None
        return float(value) if value is not None and np.isfinite(value) else None

    @property
    def seat_off_s(self) -> float | None:
        """A rise's seat-off [s] (before it, a generator that has not started to move while the body leans may
        be trimmed: :mod:`imupipe.motion.lead`); None for any other phase or when seat-off was not found."""
        value = self.extra.get("seat_off_s") if self.kind == "sit_to_stand" else None
        return float(value) if value is not None and np.isfinite(value) else None

    def to_json(self) -> dict[str, Any]:
        """The phase as in ``phases.json`` (indices, times [s], events)."""
        return {
            "kind": self.kind,
            "start_s": self.start_s,
            "end_s": self.end_s,
            "confidence": round(self.confidence, 4),
            **self.extra,
        }


@dataclass(frozen=True)
class PhasesResult:
    """The segmentation.

    Attributes:
        phases: Rests and transitions in time order.
        labels: (N,) per sample: 0 rest, 1 motion, -1 unknown.
        velocity_noise_rad_s: The velocity noise of each coordinate [rad/s].
        coordinates: The coordinates used.
        posture: The seatedness signal and its levels.
        repetitions: Rise + sit-down pairs with their events.
        clinical: The clinical figures (:func:`imupipe.motion.clinical.clinical_figures`).
        reason: Why no transition was found (empty otherwise).
    """

    phases: tuple[Phase, ...]
    labels: np.ndarray
    velocity_noise_rad_s: dict[str, float]
    coordinates: tuple[str, ...]
    posture: PostureSignal | None = None
    repetitions: tuple[Repetition, ...] = ()
    clinical: dict[str, Any] = field(default_factory=dict)
    reason: str = ""

    @property
    def transitions(self) -> tuple[Phase, ...]:
        """The transition phases, in time order."""
        return tuple(p for p in self.phases if p.is_transition)

    def of_kind(self, kind: str) -> tuple[Phase, ...]:
        """The phases of one kind, in time order."""
        return tuple(p for p in self.phases if p.kind == kind)

    def to_json(self, generator_trims: Sequence[Mapping[str, Any] | None] = ()) -> dict[str, Any]:
        """The contract's ``phases.json``: transitions under ``phases`` (with their events); every phase under
        ``segments``; ``repetitions``, ``clinical``, how each event was found and the posture levels.

        Args:
            generator_trims: Per transition in order, the part the motion generator cut off after its turn
                (``GeneratorChoice.phase_trims()``), added as ``generator_trimmed`` where not None.
        """
        used = sorted({m for r in self.repetitions for m in r.to_json()["methods"].values()})
        trims = list(generator_trims) + [None] * (len(self.transitions) - len(generator_trims))
        return {
            "phases": [
                {**p.to_json(), **({"generator_trimmed": dict(tr)} if tr is not None else {})}
                for p, tr in zip(self.transitions, trims, strict=False)
            ],
            "segments": [p.to_json() for p in self.phases],
            "repetitions": [r.to_json() for r in self.repetitions],
            "clinical": self.clinical,
            "events_method": {m: METHODS[m] for m in used if m in METHODS},
            "posture": self.posture.to_json() if self.posture is not None else None,
            "coordinates": list(self.coordinates),
            "velocity_noise_rad_s": {k: float(v) for k, v in self.velocity_noise_rad_s.items()},
            **({"reason": self.reason} if self.reason else {}),
        }


def detect_phases(
    time_s: np.ndarray,
    q: Mapping[str, np.ndarray],
    qd: Mapping[str, np.ndarray] | None = None,
    *,
    params: PhaseParams | None = None,
) -> PhasesResult:
    """Segment a trial into standing, stand_to_sit, seated and sit_to_stand phases with the body's events.

    Args:
        time_s: Sample times (N,) in [s], increasing, (near) uniform.
        q: Angles (N,) in [rad] by coordinate name (contract names: joints ``ankle knee hip shoulder``,
            segments ``shank thigh trunk arm``), NaN where unavailable. Any subset with a leg angle works (what
            each event needs: :mod:`imupipe.motion.events`).
        qd: Their time derivatives (N,) in [rad/s]; a coordinate missing here is differentiated from ``q``.
        params: Thresholds and durations (:class:`PhaseParams`).

    Returns:
        The phases in time order, the repetitions and the clinical figures; no transition (and ``reason``) when
        the legs show no two postures.

    Raises:
        MotionGeneratorError: No usable coordinate, or no leg angle to tell sitting from standing.
    """
    p = params or PhaseParams()
    t = np.asarray(time_s, dtype=float)
    names = tuple(k for k, v in q.items() if np.isfinite(np.asarray(v, dtype=float)).sum() > 3)
    if not names or t.size < 4:
        raise MotionGeneratorError(
            "phase detection needs at least one coordinate with finite samples; "
            f"got {sorted(q)} over {t.size} samples"
        )
    qa = {k: np.asarray(q[k], dtype=float) for k in names}
    qda = {
        k: (
            np.asarray(qd[k], dtype=float)
            if qd is not None and k in qd
            else velocity_from_angles(t, qa[k], p.velocity_window_s)
        )
        for k in names
    }
    dt_s = float(np.median(np.diff(t)))
    sigma = {k: velocity_noise(qda[k], p.max_velocity_noise_rad_s) for k in names}
    labels = activity_labels(
        qda, sigma, int(round(p.sustained_motion_s / dt_s)), p, int(round(p.max_gap_s / dt_s))
    )
    labels = refine_edges(bridge_gaps(labels, dt_s, p), qda, sigma, dt_s, p)
    posture = posture_signal(qa, qda, slow_rad_s=p.slow_rad_s)
    if not posture.coordinates and not posture.levels:
        raise MotionGeneratorError(f"phase detection: {posture.reason}")
    if not posture.ok:
        return PhasesResult((), labels, sigma, names, posture, (), {}, posture.reason)
    found = find_episodes(posture.seatedness, posture.speed_rad_s, dt_s, p)
    sig = make_signals(t, qa, qda, labels, posture, p)
    events = transition_events(sig, found.episodes, found.cores, found.slow, p)
    phases = _assemble(t, labels, qda, sigma, posture, found.episodes, events)
    reps = pair_repetitions(events)
    clinical = clinical_figures(reps, t, sig.hip_z_m, posture.seatedness, p)
    reason = "" if events else _no_transition_reason(posture, found.rejected_seated, p)
    return PhasesResult(tuple(phases), labels, sigma, names, posture, tuple(reps), clinical, reason)


def _no_transition_reason(posture: PostureSignal, rejected: int, p: PhaseParams) -> str:
    """Why a record whose legs show two postures has no transition, in words."""
    levels = ", ".join(
        f"{lv.name} {np.degrees(lv.sign * lv.standing_rad):.0f} / {np.degrees(lv.sign * lv.seated_rad):.0f} deg"
        for lv in posture.levels
        if lv.ok
    )
    if rejected:
        return (
            f"the legs turn between two postures ({levels}) but the one that reads seated never stops for "
            f"{p.seat_dwell_s:g} s as a seat stops the thigh ({rejected} such excursions): if the subject started "
            "seated, the angles were probably calibrated with the seated pose as upright"
        )
    return f"the legs never change posture ({levels}): no rise or sit-down in the record"


def _assemble(
    t: np.ndarray,
    labels: np.ndarray,
    qd: dict[str, np.ndarray],
    sigma: dict[str, float],
    posture: PostureSignal,
    episodes: list[Episode],
    events: list[RiseEvents | SitEvents],
) -> list[Phase]:
    """Transitions from the events; the samples between them are the rests (their posture from the episode)."""
    out: list[Phase] = []
    cursor = 0
    for ev in events:
        rise = isinstance(ev, RiseEvents)
        a, b = ev.start_index, ev.end_index
        if a > cursor:
            out.append(_rest(t, cursor, a - 1, posture, episodes))
        out.append(_transition(t, labels, qd, sigma, ev, rise))
        cursor = b + 1
    if cursor <= t.size - 1:
        out.append(_rest(t, cursor, t.size - 1, posture, episodes))
    return out


def _rest(t: np.ndarray, a: int, b: int, posture: PostureSignal, episodes: list[Episode]) -> Phase:
    """A standing or seated phase over samples a..b: the posture of the episode covering most of it."""
    overlap = {SEATED: 0, STANDING: 0}
    for e in episodes:
        overlap[e.posture] += max(0, min(b, e.last) - max(a, e.first) + 1)
    kind = max(overlap, key=lambda k: overlap[k])
    s = posture.seatedness[a : b + 1]
    score = float(np.nanmedian(s)) if np.isfinite(s).any() else float("nan")
    conf = float(np.clip(abs(score - 0.5) * 2.0, 0.0, 1.0)) if np.isfinite(score) else 0.0
    extra = {"seatedness": round(score, 4) if np.isfinite(score) else None}
    return Phase(kind, float(t[a]), float(t[b]), a, b, conf, extra)


def _peak(x: np.ndarray) -> float:
    """max |x| over the finite samples, 0 when there are none."""
    a = np.abs(x[np.isfinite(x)])
    return float(a.max()) if a.size else 0.0


def _transition(
    t: np.ndarray,
    labels: np.ndarray,
    qd: dict[str, np.ndarray],
    sigma: dict[str, float],
    ev: RiseEvents | SitEvents,
    rise: bool,
) -> Phase:
    """A transition phase with its events and confidence = velocity SNR term (1 - exp(-peak/(10 sigma))) x the
    fraction of samples with data."""
    a, b = ev.start_index, ev.end_index
    peaks = {k: _peak(qd[k][a : b + 1]) for k in qd}
    snr = max(v / max(sigma[k], 1e-9) for k, v in peaks.items())
    finite = float(np.mean(np.any([np.isfinite(qd[k][a : b + 1]) for k in qd], axis=0)))
    conf = (1.0 - np.exp(-snr / 10.0)) * finite
    if isinstance(ev, RiseEvents):
        events = {
            "trunk_flexion_start_s": ev.trunk_flexion_start_s,
            "seat_off_s": ev.seat_off_s,
            "full_extension_s": ev.full_extension_s,
        }
        start, end = ev.trunk_flexion_start_s, ev.full_extension_s
    else:
        events = {"descent_start_s": ev.descent_start_s, "seat_on_s": ev.seat_on_s, "sit_end_s": ev.sit_end_s}
        start, end = ev.descent_start_s, ev.sit_end_s
    extra = {
        **{k: (round(v, 4) if np.isfinite(v) else None) for k, v in events.items()},
        "peak_speed_rad_s": round(max(peaks.values()), 4),
        "data_fraction": round(finite, 4),
    }
    return Phase("sit_to_stand" if rise else "stand_to_sit", start, end, a, b, float(conf), extra)
