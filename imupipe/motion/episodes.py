"""Seated and standing episodes of a recording from its seatedness (no rest needed in either posture).

A two-threshold (Schmitt) trigger on the seatedness s (:mod:`imupipe.motion.posture`): the body has sat down when
s rises above ``seated_above`` and stood up when s falls below ``standing_below``; between the thresholds it keeps
its posture. Every change of posture is one transition whose *core* runs from the last sample on the old side of
its threshold to the first sample past the new one: a rise from ``s >= seated_above`` to ``s <= standing_below``.
The core is inside the movement whatever the subject's speed; the body's events around it bound the transition
(:mod:`imupipe.motion.events`).

Physics filter: a seated episode must contain a dwell, ``seat_dwell_s`` during which
every posture coordinate turns slower than ``slow_rad_s`` (the seat stops the thigh; a leg swing or a step that
lifts the shank as far turns round without stopping). An excursion without one is not a sit: it joins the
standing around it. A standing episode between two seated ones shorter than ``min_transition_s`` is a glitch of
the angles (even a fast rise and sit-down keep the legs past the standing threshold for >= 0.45 s) and joins the
seated posture around it.

NaN: a gap of at most ``max_gap_s`` keeps the posture; after a longer one the posture is re-read from the data and
no transition is reported across the gap (``after_gap``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imupipe.kinematics.seatedness import PostureClass
from imupipe.motion.params import PhaseParams

SEATED, STANDING = PostureClass.SEATED, PostureClass.STANDING


@dataclass(frozen=True)
class Episode:
    """One posture held over samples ``first..last`` (inclusive).

    Attributes:
        posture: ``SEATED`` or ``STANDING`` (a :class:`~imupipe.kinematics.seatedness.PostureClass`).
        first, last: Sample indices (inclusive).
        after_gap: A NaN gap longer than ``max_gap_s`` precedes it (the change into it is unknown).
        dwell: ``(first, last)`` of the longest slow run inside a seated episode ((-1, -1) when none).
    """

    posture: PostureClass
    first: int
    last: int
    after_gap: bool = False
    dwell: tuple[int, int] = (-1, -1)

    @property
    def has_dwell(self) -> bool:
        """True when the episode holds the legs still long enough (a seat's dwell)."""
        return self.dwell[0] >= 0


@dataclass(frozen=True)
class Core:
    """The core of a transition between episodes ``before`` and ``after`` (indices into the episode list).

    Attributes:
        kind: ``"sit_to_stand"`` or ``"stand_to_sit"``.
        first: Last sample on the old posture's side of its threshold.
        last: First sample past the new posture's threshold.
    """

    kind: str
    first: int
    last: int
    before: int
    after: int


def slow_runs(speed_rad_s: np.ndarray, slow_rad_s: float, max_gap: int) -> list[tuple[int, int]]:
    """Runs ``(first, last)`` of samples turning slower than ``slow_rad_s``; NaN gaps of at most ``max_gap``
    samples between slow samples count as slow (a dropped packet does not end a rest)."""
    sp = np.asarray(speed_rad_s, dtype=float)
    slow = np.where(np.isfinite(sp), sp < slow_rad_s, False)
    nan = ~np.isfinite(sp)
    runs = _runs(nan)
    for a, b in runs:
        if b - a + 1 <= max_gap and a > 0 and b < sp.size - 1 and slow[a - 1] and slow[b + 1]:
            slow[a : b + 1] = True
    return _runs(slow)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(int))
    return list(zip(np.flatnonzero(d == 1).tolist(), (np.flatnonzero(d == -1) - 1).tolist(), strict=True))


def schmitt_episodes(seatedness: np.ndarray, p: PhaseParams, max_gap: int) -> list[Episode]:
    """Posture episodes from the seatedness with hysteresis (module docstring), before the physics filter."""
    s = np.asarray(seatedness, dtype=float)
    out: list[Episode] = []
    state: PostureClass | None = None
    first = 0
    gap = 0
    after_gap = False
    for i, v in enumerate(s):
        if not np.isfinite(v):
            gap += 1
            if state is not None and gap > max_gap:
                out.append(Episode(state, first, i - gap, after_gap))
                state, after_gap = None, True
            continue
        gap = 0
        new = state
        if state is None:
            new = SEATED if v >= 0.5 * (p.seated_above + p.standing_below) else STANDING
        elif state == SEATED and v <= p.standing_below:
            new = STANDING
        elif state == STANDING and v >= p.seated_above:
            new = SEATED
        if new != state:
            if state is not None:
                out.append(Episode(state, first, i - 1, after_gap))
                after_gap = False
            state, first = new, i
    if state is not None:
        last = s.size - 1 - gap if gap > max_gap else s.size - 1
        out.append(Episode(state, first, last, after_gap))
    return out


def with_dwell(episodes: list[Episode], runs: list[tuple[int, int]], dwell_samples: int) -> list[Episode]:
    """Each seated episode with its longest slow run (clipped to the episode) when it lasts ``dwell_samples``."""
    out = []
    for e in episodes:
        best, length = (-1, -1), 0
        if e.posture == SEATED:
            for a, b in runs:
                lo, hi = max(a, e.first), min(b, e.last)
                if hi - lo + 1 > length:
                    best, length = (lo, hi), hi - lo + 1
        dwell = best if length >= dwell_samples else (-1, -1)
        out.append(Episode(e.posture, e.first, e.last, e.after_gap, dwell))
    return out


def filter_excursions(episodes: list[Episode], min_standing: int) -> list[Episode]:
    """Seated episodes without a dwell (anywhere: a recording that ends or starts mid-way through a knee bend is
    not seated either), and standing episodes between two seated ones shorter than ``min_standing`` samples (a
    glitch of the angles), join the posture around them (merged)."""
    out: list[Episode] = []
    for i, e in enumerate(episodes):
        if e.posture == SEATED:
            spurious = not e.has_dwell
        else:
            spurious = 0 < i < len(episodes) - 1 and e.last - e.first + 1 < min_standing
        if spurious and out and out[-1].posture != e.posture and not e.after_gap:
            prev = out[-1]
            out[-1] = Episode(prev.posture, prev.first, e.last, prev.after_gap, prev.dwell)
            continue
        if spurious and e.posture == SEATED:  # nothing before it to join: standing, as far as the data tell
            e = Episode(STANDING, e.first, e.last, e.after_gap)
        if out and out[-1].posture == e.posture and not e.after_gap:
            prev = out.pop()
            e = Episode(
                e.posture, prev.first, e.last, prev.after_gap, prev.dwell if prev.has_dwell else e.dwell
            )
        out.append(e)
    return out


def transition_cores(seatedness: np.ndarray, episodes: list[Episode], p: PhaseParams) -> list[Core]:
    """The core of every change of posture not across a long gap (module docstring)."""
    s = np.asarray(seatedness, dtype=float)
    cores = []
    for k in range(1, len(episodes)):
        a, b = episodes[k - 1], episodes[k]
        if b.after_gap or a.posture == b.posture:
            continue
        rise = a.posture == SEATED
        seg = s[a.first : a.last + 1]
        old_side = seg >= p.seated_above if rise else seg <= p.standing_below
        idx = np.flatnonzero(old_side)
        first = a.first + int(idx[-1]) if idx.size else a.first
        cores.append(Core("sit_to_stand" if rise else "stand_to_sit", first, b.first, k - 1, k))
    return cores


@dataclass(frozen=True)
class Episodes:
    """The posture episodes after the physics filter, the cores of the transitions between them, the slow runs
    of the posture coordinates and how many inner seated excursions the filter rejected (no dwell)."""

    episodes: list[Episode]
    cores: list[Core]
    slow: list[tuple[int, int]]
    rejected_seated: int


def find_episodes(seatedness: np.ndarray, speed_rad_s: np.ndarray, dt_s: float, p: PhaseParams) -> Episodes:
    """Episodes after the physics filter and the cores of the transitions between them (module docstring).

    Args:
        seatedness: (N,) the posture signal (:func:`imupipe.motion.posture.posture_signal`).
        speed_rad_s: (N,) the largest rate of the posture coordinates [rad/s].
        dt_s: Sample interval [s].
        p: Thresholds (``standing_below``, ``seated_above``, ``slow_rad_s``, ``seat_dwell_s``, ``max_gap_s``).
    """
    max_gap = int(round(p.max_gap_s / dt_s))
    raw = schmitt_episodes(seatedness, p, max_gap)
    runs = slow_runs(speed_rad_s, p.slow_rad_s, max_gap)
    dwell = max(1, int(round(p.seat_dwell_s / dt_s)))
    marked = with_dwell(raw, runs, dwell)
    rejected = sum(e.posture == SEATED and not e.has_dwell for e in marked)
    min_standing = max(1, int(round(p.min_transition_s / dt_s)))
    episodes = with_dwell(filter_excursions(marked, min_standing), runs, dwell)
    return Episodes(episodes, transition_cores(seatedness, episodes, p), runs, int(rejected))
