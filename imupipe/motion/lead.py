"""The seated lead of a rise: the part before the motion generator starts to move, while the body already moves.

A rise starts with the trunk leaning forward while the thighs still rest on the seat; the hips leave the seat
(seat-off, :mod:`imupipe.motion.events`) only once the thighs turn. While seated, the seat carries the body and
the constraint's model (feet on the ground, a passive ankle, no seat) does not describe the motion; with the
thigh (or any coordinate that the seat holds still) as the generator theta, that seated lean is a motion of the
other coordinates at a constant theta, which no constraint q = Phi(theta) can follow (seed 004 §5.3.1: every
coordinate a function of theta). A quasi-static rise leans for about a second before the thighs move; a brisk
one hardly at all.

So a rise whose generator stays within its noise of its value at the rise's start while some other coordinate
moves by more than its noise (``k`` sigma of the difference, the rule of :mod:`imupipe.motion.monotone`) has a
*lead*: from the rise's start to the generator's onset, the lowest theta (highest for a falling theta) before it
first leaves its start by ``k`` sigma. The generator's theta, the VHC fit and the controller use the phase from
the onset on (the phase's core); the lead is reported (:class:`imupipe.motion.trim.Trim`, ``part="lead"``). The
phase itself, its events and its boundaries stay the body's (the rise still starts at the trunk's flexion start).
A lead is cut only before the rise's seat-off: a generator that starts to move only after the hips have left the
seat is not held by the seat, and a rise without a known seat-off (a bare window, seat-off not found) is never
cut. A generator that moves from the rise's first sample never has a lead.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from imupipe.conventions import JOINTS
from imupipe.motion.monotone import PhaseLike
from imupipe.motion.trim import Trim


def seat_off_s(phase: PhaseLike) -> float | None:
    """The rise's seat-off [s] when the phase carries it (``Phase.seat_off_s``, e.g.
    :class:`imupipe.motion.phases.Phase`); None otherwise (a sit-down, a bare window, seat-off not found)."""
    value = getattr(phase, "seat_off_s", None)
    if value is None or not math.isfinite(float(value)):
        return None
    return float(value)


def leading_stall(
    name: str,
    time_s: np.ndarray,
    q: Mapping[str, np.ndarray],
    q_std: Mapping[str, np.ndarray],
    phase: PhaseLike,
    *,
    increasing: bool,
    k: float,
    default_std_rad: float,
) -> Trim | None:
    """The lead of a rise (module doc) for the generator ``name``; None when it has none or may not be cut.

    Args:
        name: The generator; ``q[name]`` is theta (N,) [rad] (NaN: unknown).
        time_s: Sample times (N,) [s] of the whole record (``phase`` indexes it).
        q: Every coordinate (N,) [rad] by name, the generator included; the others are the body whose motion
            in the lead is checked.
        q_std: Their 1-sigma uncertainty (N,) [rad]; a missing name or NaN sample uses ``default_std_rad``.
        phase: The rise (``kind``, ``start_index``, ``end_index``, ``seat_off_s``).
        increasing: The generator's direction over the phase.
        k: A change below ``k`` sigma of the difference of two samples is noise (``GeneratorParams.reversal_k``).
        default_std_rad: Uncertainty [rad] where ``q_std`` lacks a name or a sample.

    Returns:
        ``Trim(part="lead")``: samples ``start_index`` (the phase's first) to ``end_index`` (the onset, the
        core's first sample, kept in the core), ``size_rad`` the generator's change over the lead (towards its
        direction; <= 0 when it went back a little), ``noise_rad`` its 1-sigma, ``moved_coordinate`` and
        ``moved_rad`` the coordinate that moved most in the lead (in units of its noise) and by how much [rad].
    """
    off = seat_off_s(phase) if phase.kind == "sit_to_stand" else None
    if off is None:
        return None
    a, b = phase.start_index, phase.end_index
    t = np.asarray(time_s[a : b + 1], dtype=float)
    sign = 1.0 if increasing else -1.0
    theta = np.asarray(q[name][a : b + 1], dtype=float)
    sd = _std(q_std, name, a, b, default_std_rad)
    finite = np.flatnonzero(np.isfinite(theta))
    if finite.size < 2:
        return None
    first = int(finite[0])
    x = sign * (theta - theta[first])
    noise = np.hypot(sd[first], sd)
    left = np.flatnonzero(np.isfinite(x) & (x >= k * noise))
    if not left.size:
        return None  # theta never leaves its start: not a rise this generator describes (refused elsewhere)
    onset = int(left[0])
    still = int(np.argmax(np.isfinite(x) & (x >= noise)))  # theta within one sigma of its start before it
    if t[onset] > off or still <= first:
        return None  # starts to move only after seat-off, or moves from the start
    moved, moved_name, moved_rad = 0.0, "", 0.0
    for other, values in q.items():
        if other == name or other not in JOINTS:
            continue
        y = np.asarray(values[a : a + still + 1], dtype=float)
        ok = np.flatnonzero(np.isfinite(y))
        if ok.size < 2:
            continue
        osd = _std(q_std, other, a, a + still, default_std_rad)
        change = np.abs(y[ok] - y[ok[0]])
        ratio = change / np.hypot(osd[ok[0]], osd[ok])
        i = int(np.argmax(ratio))
        if ratio[i] > moved:
            moved, moved_name, moved_rad = float(ratio[i]), other, float(change[i])
    if moved < k:
        return None  # the body does not move beyond its noise either: nothing the constraint misses
    return Trim(
        name,
        a,
        a + onset,
        float(t[0]),
        float(t[onset]),
        float(x[onset]),
        float(noise[onset]),
        float("nan"),
        part="lead",
        seat_off_s=off,
        moved_coordinate=moved_name,
        moved_rad=moved_rad,
    )


def _std(q_std: Mapping[str, np.ndarray], name: str, a: int, b: int, default_rad: float) -> np.ndarray:
    """``q_std[name][a..b]`` [rad] with ``default_rad`` where missing or NaN."""
    if name not in q_std:
        return np.full(b - a + 1, default_rad)
    sd = np.asarray(q_std[name][a : b + 1], dtype=float)
    return np.where(np.isfinite(sd), sd, default_rad)
