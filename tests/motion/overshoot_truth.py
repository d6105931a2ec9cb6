"""A kinematic truth case in which every joint and segment angle reverses in every transition, while linear
combinations of the joints do not (built here with numpy, independent of ``imupipe.synth``).

Along a transition with progress ``u`` in [0, 1] (a minimum-jerk profile, 0 standing, 1 seated), with the hump
``s = sin(pi u)``:

    ankle = 0.3 u + 0.25 s,   hip = 1.6 u + 1.2 s,   shoulder = 0,
    knee  = THETA_STAR u - ankle - 0.5 hip      (so ankle + knee + 0.5 hip = THETA_STAR u exactly),

an overshooting sit-down (the shank tilts past its seated angle and comes back, the trunk leans forward and
back) and its reverse. Every joint and segment reverses by far more than the noise (the hump's slope beats each
one's linear trend near u = 1). A combination ``a u + b s`` of them is monotone when ``|b| pi < |a|``: e.g.
``ankle + knee + 0.5 hip`` (``TRUE_WEIGHTS``, b = 0). Segments are the cumulative sums of the joints (contract),
each measured with its own noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hand_phases import HandPhase

THETA_STAR = -0.6
TRUE_WEIGHTS = {"ankle": 1.0, "knee": 1.0, "hip": 0.5}
JOINT_NAMES = ("ankle", "knee", "hip", "shoulder")
SEGMENT_NAMES = ("shank", "thigh", "trunk", "arm")


def joints_of_progress(u: np.ndarray) -> dict[str, np.ndarray]:
    """The four joints [rad] at progress ``u`` (module doc)."""
    u = np.asarray(u, dtype=float)
    hump = np.sin(np.pi * u)
    ankle = 0.3 * u + 0.25 * hump
    hip = 1.6 * u + 1.2 * hump
    knee = THETA_STAR * u - ankle - 0.5 * hip
    return {"ankle": ankle, "knee": knee, "hip": hip, "shoulder": np.zeros_like(u)}


@dataclass(frozen=True)
class OvershootCase:
    time_s: np.ndarray
    q: dict[str, np.ndarray]
    qd: dict[str, np.ndarray]
    q_std: dict[str, np.ndarray]
    progress: np.ndarray
    transitions: list[tuple[str, int, int]]


def make_overshoot_case(seed: int = 0, *, n_reps: int = 3, rate_hz: float = 100.0, noise_deg: float = 0.3):
    """Standing, then per repetition stand_to_sit, seated, sit_to_stand, standing; noisy joints and segments."""
    rng = np.random.default_rng(seed)
    plan = [("standing", 2.0)]
    for _ in range(n_reps):
        plan += [
            ("stand_to_sit", rng.uniform(2.0, 2.6)),
            ("seated", rng.uniform(1.5, 2.5)),
            ("sit_to_stand", rng.uniform(1.8, 2.4)),
            ("standing", rng.uniform(1.5, 2.5)),
        ]
    t = np.arange(0.0, sum(d for _, d in plan), 1.0 / rate_hz)
    u, du = np.zeros_like(t), np.zeros_like(t)
    windows, t0 = [], 0.0
    for kind, dur in plan:
        sel = (t >= t0) & (t < t0 + dur)
        if kind in ("stand_to_sit", "sit_to_stand"):
            s = np.clip((t[sel] - t0) / dur, 0.0, 1.0)
            prof, dprof = s**3 * (10 - 15 * s + 6 * s**2), 30 * s**2 * (1 - s) ** 2 / dur
            u[sel], du[sel] = (prof, dprof) if kind == "stand_to_sit" else (1.0 - prof, -dprof)
            idx = np.flatnonzero(sel)
            windows.append(HandPhase(kind, int(idx[0]), int(idx[-1])))
        else:
            u[sel] = 0.0 if kind == "standing" else 1.0
        t0 += dur
    h = 1e-6
    joints = joints_of_progress(u)
    rates = {k: (v - joints[k]) / h * du for k, v in joints_of_progress(u + h).items()}
    seg = np.cumsum(np.column_stack([joints[j] for j in JOINT_NAMES]), axis=1)
    segd = np.cumsum(np.column_stack([rates[j] for j in JOINT_NAMES]), axis=1)
    true = {**joints, **{n: seg[:, i] for i, n in enumerate(SEGMENT_NAMES)}}
    true_d = {**rates, **{n: segd[:, i] for i, n in enumerate(SEGMENT_NAMES)}}
    sig = np.radians(noise_deg)
    q = {n: v + rng.standard_normal(t.size) * sig for n, v in true.items()}
    qd = {n: v + rng.standard_normal(t.size) * 0.02 for n, v in true_d.items()}
    q_std = {n: np.full(t.size, sig) for n in q}
    return OvershootCase(t, q, qd, q_std, u, windows)
