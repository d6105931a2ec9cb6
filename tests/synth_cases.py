"""``imupipe.synth`` motions as the angles stage would deliver them, with the body's true events (truth.json); used by
tests/motion and tests/report (``tests/`` is on ``sys.path``: tests/conftest.py).

The true segment angles (evaluated on any sample grid) plus realistic errors stand in for the angles stage (the
chain's own angles on seated starts wait for the calibration work of issue 12 items 2-3):

* per segment a constant offset (a residual calibration error, N(0, 2 deg)), a slow drift (a random walk low-passed
  over ~2 s, 0.5 deg) and white noise (0.3 deg); the joints are differences of the noisy segments, as the angles
  stage computes them;
* rates: the true rates plus white noise (0.01 rad/s) and a correlated part (0.01 rad/s over 0.1 s, a smoother's
  residual).

About 1.5x the errors of the chain's own angles on the standard-start presets (segment offsets 0.1 deg, drift
0.25-0.35 deg, white 0.1-0.2 deg, rate errors 0.007-0.012 rad/s), except the offsets (the chain's calibration from a
standing rest is better than a seated start's can be).

Only the shank sensor is simulated (the motion and its events do not depend on the sensors: the synth draws them
from their own random streams), which makes a trial 3-4x cheaper.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.synth import generate_trial, preset, truth_dict

NAMES = (*JOINTS, *SEGMENTS)
#: Sensor subsets -> the coordinates the angles stage gives for them.
SUBSETS: dict[str, tuple[str, ...]] = {
    "all": NAMES,
    "shank_thigh_trunk": ("ankle", "knee", "hip", "shank", "thigh", "trunk"),
    "shank_thigh": ("ankle", "knee", "shank", "thigh"),
    "thigh": ("thigh",),
    "shank": ("ankle", "shank"),
}


@dataclass(frozen=True)
class Case:
    """True angles on a grid, the body's events per repetition and the clinical figures (truth.json)."""

    time_s: np.ndarray
    q: dict[str, np.ndarray]
    qd: dict[str, np.ndarray]
    repetitions: list[dict[str, Any]]
    clinical: dict[str, Any]
    scenario: dict[str, Any]
    hip_z_m: np.ndarray

    def hip_speed_m_s(self, at_s: float) -> float:
        """|vertical speed| [m/s] of the true hip joint centre at ``at_s``."""
        return float(abs(np.interp(at_s, self.time_s, np.gradient(self.hip_z_m, self.time_s))))


@functools.lru_cache(maxsize=64)
def _motion(name: str, seed: int) -> tuple[Any, dict[str, Any]]:
    cfg = preset(name, seed=seed)
    trial = generate_trial(cfg.with_(sensors=cfg.sensors[:1]))
    return trial.motion, truth_dict(trial)


def true_case(name: str, seed: int, rate_hz: float = 100.0) -> Case:
    """Preset ``name`` with ``seed``: true joint and segment angles [rad] and rates [rad/s] at ``rate_hz``."""
    motion, truth = _motion(name, seed)
    t = np.arange(0.0, motion.end_s, 1.0 / rate_hz)
    q, qd, _, _ = motion.evaluate(t)
    seg, segd = np.cumsum(q, axis=1), np.cumsum(qd, axis=1)
    angles = {**{k: q[:, i] for i, k in enumerate(JOINTS)}, **{k: seg[:, i] for i, k in enumerate(SEGMENTS)}}
    rates = {**{k: qd[:, i] for i, k in enumerate(JOINTS)}, **{k: segd[:, i] for i, k in enumerate(SEGMENTS)}}
    lengths = truth["segment_lengths_m"]
    hip = lengths["shank"] * np.cos(angles["shank"]) + lengths["thigh"] * np.cos(angles["thigh"])
    return Case(t, angles, rates, truth["repetitions"], truth["clinical"], truth["scenario"], hip)


def _lowpass(rng: np.random.Generator, n: int, width: int) -> np.ndarray:
    """Unit-variance noise correlated over ``width`` samples (moving average of white noise)."""
    x = np.convolve(rng.standard_normal(n + width), np.ones(width) / np.sqrt(width), mode="valid")[:n]
    return x


def measured(
    case: Case,
    seed: int,
    subset: str = "all",
    *,
    white_deg: float = 0.3,
    offset_deg: float = 2.0,
    drift_deg: float = 0.5,
    rate_white: float = 0.01,
    rate_corr: float = 0.01,
    gap_fraction: float = 0.0,
    max_gap_samples: int = 4,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The angles and rates of ``subset`` with the errors of the module docstring, NaN over packet-loss gaps
    (runs of 1..max_gap_samples samples covering ~``gap_fraction`` of the record)."""
    rng = np.random.default_rng(10_000 + seed)
    t = case.time_s
    n = t.size
    dt = float(t[1] - t[0])
    drift_w = max(2, int(round(2.0 / dt)))
    corr_w = max(2, int(round(0.1 / dt)))
    seg_err = {
        k: np.radians(offset_deg) * rng.standard_normal()
        + np.radians(drift_deg) * _lowpass(rng, n, drift_w)
        + np.radians(white_deg) * rng.standard_normal(n)
        for k in SEGMENTS
    }
    rate_err = {
        k: rate_white * rng.standard_normal(n) + rate_corr * _lowpass(rng, n, corr_w) for k in SEGMENTS
    }
    parent = {"ankle": (None, "shank"), "knee": ("shank", "thigh"), "hip": ("thigh", "trunk"),
              "shoulder": ("trunk", "arm")}  # fmt: skip
    err, derr = dict(seg_err), dict(rate_err)
    for j, (a, b) in parent.items():
        err[j] = seg_err[b] - (seg_err[a] if a else 0.0)
        derr[j] = rate_err[b] - (rate_err[a] if a else 0.0)
    gaps = np.zeros(n, dtype=bool)
    if gap_fraction > 0:
        k = 0
        while k < n:
            k += int(rng.geometric(gap_fraction * 2.0 / (1 + max_gap_samples)))
            gaps[k : k + int(rng.integers(1, max_gap_samples + 1))] = True
    names = SUBSETS[subset]
    q = {k: np.where(gaps, np.nan, case.q[k] + err[k]) for k in names}
    qd = {k: np.where(gaps, np.nan, case.qd[k] + derr[k]) for k in names}
    return q, qd


def match(detected: Any, repetitions: list[dict[str, Any]]) -> list[tuple[Any, Any]]:
    """Per true repetition, the detected rise and sit-down (phases) that overlap its true rise (first movement to
    full extension) and sit (descent start to seat-on) most; None where none overlaps."""
    spans = list(detected)

    def best(kind: str, a: float, b: float) -> Any:
        scored = [(min(p.end_s, b) - max(p.start_s, a), p) for p in spans if p.kind == kind]
        scored = [x for x in scored if x[0] > 0]
        return max(scored, key=lambda x: x[0])[1] if scored else None

    return [
        (
            best("sit_to_stand", r["trunk_flexion_start_s"], r["full_extension_s"]),
            best("stand_to_sit", r["descent_start_s"], r["seat_on_s"]),
        )
        for r in repetitions
    ]


def run_motion_stage(name: str, seed: int, out: Any, white_deg: float = 0.3) -> tuple[Any, dict, list[dict]]:
    """The pipeline's motion stage on preset ``name``'s :func:`measured` angles (each joint's std that of the
    difference of two segments' white noise), writing into ``out``: (the stage result, generator.json,
    phases.json's phases)."""
    import json

    from imupipe.config import Config
    from imupipe.pipeline._04_motion import MotionInputs, run

    case = true_case(name, seed)
    q, qd = measured(case, seed, white_deg=white_deg)
    std = {k: np.full(case.time_s.size, np.radians(white_deg) * np.sqrt(2.0)) for k in q}

    class Angles:
        def available_series(self):  # type: ignore[no-untyped-def]
            return case.time_s, q, qd, std

    result = run(MotionInputs(Angles()), Config(), out)  # type: ignore[arg-type]
    gen = json.loads((out / "generator.json").read_text())
    phases = json.loads((out / "phases.json").read_text())["phases"]
    return result, gen, phases
