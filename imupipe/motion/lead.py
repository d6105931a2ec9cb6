"""The seated lead of a rise: the part before the motion generator starts to move, while the body already moves.

A rise starts with the trunk leaning forward while the thighs still rest on the seat; the hips leave the seat
(seat-off, :mod:`imupipe.motion.events`) only once the thighs turn. While seated, the seat carries the body and
the constraint's model (feet on the ground, a passive ankle, no seat) does not describe the motion; with the
thigh (or any coordinate that the seat holds still) as the generator theta, that seated lean is a motion of the
other coordinates at a constant theta, which no constraint q = Phi(theta) can follow (seed 004 §5.3.1: every
coordinate a function of theta). A quasi-static rise leans for about a second before the thighs move; a brisk
one hardly at all.

So a rise has a *lead* when its generator rests (turns slower than ``rest_rad_s``, the phases' rest threshold)
from the rise's start while the joints move (some joint faster than that) for at least ``min_rest_s`` (the
shortest rest the phases count) and one of them by ``k`` sigma of the difference or more (the noise rule of
:mod:`imupipe.motion.monotone`). The lead runs from the rise's start to the generator's onset: the start of its
movement under way when it first leaves its start value by ``k`` sigma. A rise whose joints follow the generator
(any q = Phi(theta), however steep) moves them only as fast as Phi' times the generator's rate, which stays
below the threshold for a few samples only of a smooth start (measured on the synthetic strategies: <= 0.04 s
of joints moving while the thigh rests, against ~0.5 s in a quasi-static rise). The generator's theta, the VHC
fit and the controller use the phase from the onset on (the phase's core); the lead is reported
(:class:`imupipe.motion.trim.Trim`, ``part="lead"``). The phase itself, its events and its boundaries stay the
body's (the rise still starts at the trunk's flexion start). A lead is cut only before the rise's seat-off: a
generator that starts to move only after the hips have left the seat is not held by the seat, and a rise without
a known seat-off (a bare window, seat-off not found) is never cut. A generator that moves from the rise's first
sample never has a lead.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from imupipe.conventions import JOINTS
from imupipe.motion.monotone import PhaseLike
from imupipe.motion.posture import velocity_from_angles
from imupipe.motion.trim import Trim, phase_event_s


@dataclass(frozen=True)
class LeadParams:
    """Thresholds of :func:`leading_stall` (the generator's choice passes its own, :mod:`imupipe.motion.generator`).

    Attributes:
        rest_rad_s: A coordinate turning slower than this rests [rad/s] (typ. 0.05, ``PhaseParams.low_floor_rad_s``).
        min_rest_s: The body must move (some joint faster than ``rest_rad_s``) this long while theta rests [s]
            (typ. 0.15, ``PhaseParams.min_rest_s``: the shortest rest the phases count).
        k: The body's largest change in the lead must reach ``k`` sigma of the difference (typ. 4, the reversal
            rule of :mod:`imupipe.motion.monotone`).
        default_std_rad: Angle uncertainty [rad] where ``q_std`` lacks a name or a sample (typ. 0.005).
        window_s: Window of the rates' local quadratic fit [s] (typ. 0.2, ``PhaseParams.velocity_window_s``).
    """

    rest_rad_s: float
    min_rest_s: float
    k: float
    default_std_rad: float
    window_s: float


def seat_off_s(phase: PhaseLike) -> float | None:
    """The rise's seat-off [s] when the phase carries it (``Phase.seat_off_s``, e.g.
    :class:`imupipe.motion.phases.Phase`); None otherwise (a sit-down, a bare window, seat-off not found)."""
    return phase_event_s(phase, "seat_off_s")


def leading_stall(
    name: str,
    time_s: np.ndarray,
    q: Mapping[str, np.ndarray],
    q_std: Mapping[str, np.ndarray],
    phase: PhaseLike,
    *,
    increasing: bool,
    params: LeadParams,
) -> Trim | None:
    """The lead of a rise (module doc) for the generator ``name``; None when it has none or may not be cut.

    Args:
        name: The generator; ``q[name]`` is theta (N,) [rad] (NaN: unknown).
        time_s: Sample times (N,) [s] of the whole record (``phase`` indexes it), uniform.
        q: Every coordinate (N,) [rad] by name, the generator included; the joints among the others
            (:data:`imupipe.conventions.JOINTS`) are the body whose motion in the lead is checked.
        q_std: Their 1-sigma uncertainty (N,) [rad]; a missing name or NaN sample uses
            ``params.default_std_rad``.
        phase: The rise (``kind``, ``start_index``, ``end_index``, ``seat_off_s``).
        increasing: The generator's direction over the phase.
        params: The thresholds (:class:`LeadParams`).

    Returns:
        ``Trim(part="lead")``: samples ``start_index`` (the phase's first) to ``end_index`` (the onset: the start
        of theta's movement, faster than ``params.rest_rad_s``, under way when theta first leaves its start value
        by ``params.k`` sigma; the core's first sample), ``size_rad``
        theta's change over the lead towards its direction [rad], ``noise_rad`` its 1-sigma [rad],
        ``moved_coordinate`` and ``moved_rad`` the joint that moved most in the lead (relative to its noise)
        and by how much [rad].
    """
    off = seat_off_s(phase) if phase.kind == "sit_to_stand" else None
    a, b = phase.start_index, phase.end_index
    if off is None or b - a < 2:
        return None
    t = np.asarray(time_s, dtype=float)
    dt = float(np.median(np.diff(t[a : b + 1])))
    sign = 1.0 if increasing else -1.0
    theta = np.asarray(q[name], dtype=float)
    sd_theta = _std(q_std, name, a, b, params.default_std_rad)
    finite = np.flatnonzero(np.isfinite(theta[a : b + 1]))
    if finite.size < 2:
        return None
    first = int(finite[0])  # the start value: the phase's first known sample (a packet may be lost there)
    x = sign * (theta[a : b + 1] - theta[a + first])
    left = np.flatnonzero(x >= params.k * np.hypot(sd_theta[first], sd_theta))
    if not left.size:
        return None  # theta never leaves its start (refused elsewhere)
    rate = sign * _rate(theta, t, a, b, params.window_s)
    moves = ~(rate <= params.rest_rad_s)  # NaN (a packet-loss gap): the movement under way goes on through it
    onset = int(left[0])
    while onset > 0 and moves[onset - 1]:
        onset -= 1  # back to the start of the movement under way when theta leaves its noise
    if onset <= first or t[a + onset] > off:
        return None  # moves from the start, or rests until after seat-off (not held by the seat)
    body = [j for j in JOINTS if j in q and j != name]
    moving = np.zeros(onset, dtype=bool)
    moved, moved_name, moved_rad = 0.0, "", 0.0
    for j in body:
        y = np.asarray(q[j], dtype=float)
        moving |= np.abs(_rate(y, t, a, b, params.window_s)[:onset]) > params.rest_rad_s
        seg = y[a : a + onset + 1]
        ok = np.flatnonzero(np.isfinite(seg))
        if ok.size < 2:
            continue
        sd = _std(q_std, j, a, a + onset, params.default_std_rad)
        change = np.abs(seg[ok] - seg[ok[0]])
        ratio = change / np.hypot(sd[ok[0]], sd[ok])
        i = int(np.argmax(ratio))
        if ratio[i] > moved:
            moved, moved_name, moved_rad = float(ratio[i]), j, float(change[i])
    if moving.sum() * dt < params.min_rest_s or moved < params.k:
        return None  # the body hardly moves while theta rests: nothing the constraint misses
    return Trim(
        name,
        a,
        a + onset,
        float(t[a]),
        float(t[a + onset]),
        float(x[onset]),
        float(np.hypot(sd_theta[first], sd_theta[onset])),
        math.nan,
        part="lead",
        seat_off_s=off,
        moved_coordinate=moved_name,
        moved_rad=moved_rad,
    )


def _rate(x: np.ndarray, t: np.ndarray, a: int, b: int, window_s: float) -> np.ndarray:
    """The rate of ``x`` [rad/s] over samples ``a..b``: the slope of a local quadratic over ``window_s``
    (:func:`imupipe.motion.posture.velocity_from_angles`, on the phase and a window either side; NaN at NaN)."""
    dt = float(np.median(np.diff(t[a : b + 1])))
    pad = int(round(window_s / dt)) + 1
    lo, hi = max(a - pad, 0), min(b + pad + 1, x.size)
    return velocity_from_angles(t[lo:hi], x[lo:hi], window_s)[a - lo : a - lo + b - a + 1]


def _std(q_std: Mapping[str, np.ndarray], name: str, a: int, b: int, default_rad: float) -> np.ndarray:
    """``q_std[name][a..b]`` [rad] with ``default_rad`` where missing or NaN."""
    if name not in q_std:
        return np.full(b - a + 1, default_rad)
    sd = np.asarray(q_std[name][a : b + 1], dtype=float)
    return np.where(np.isfinite(sd), sd, default_rad)
