"""Can the accelerometers see the in-plane skin-motion artefact (issue 4's remaining 1.0 deg VHC target)?

The sensors' orientations measure the SENSOR, and a skin/strap rotation about the mediolateral axis is, in the
sensor's orientation, the same as the segment's own sagittal rotation: the angle stage cannot reject it (the
error budget in ``ACCURACY.md`` puts the whole VHC miss on it). The only other information a single MTw per
segment carries is translational: its accelerometer measures the specific force at a point that moves with the
SEGMENT (the chain ankle -> knee -> hip -> shoulder), not with the sensor's extra rotation. A segment-angle error
δ_k(t) changes the predicted sagittal acceleration of every sensor on segment k and distal to it by J_k δ_k.

This benchmark asks the most favourable question: an ORACLE knows the true kinematics, the true segment lengths,
the true mounting positions, and the artefact's time course up to a few coefficients per segment and transition.
Its only unknowns are those coefficients c; it estimates them by least squares from the measured accelerations
(library chain: MT exports -> ``read_trial`` -> ``fuse_trial``; world acceleration = fused orientation applied
to the measured specific force, plus g, projected on the sagittal plane). Since y = A c_true + e exactly, its
estimation error is (A^T A)^-1 A^T e for the actual measurement error e of the run (sensor noise, biases, fusion
attitude error leaking gravity, the artefact's own 5 mm translation, drops), whatever c_true is. The error is
reported as the RMS over the transition of the recovered artefact's error [deg], against the RMS of the true
in-plane artefact itself (the baseline: no correction at all). Bases:

* ``exact``: the synthetic generator's own bump 64 τ³(1-τ)³ (one coefficient; knowledge no real method has);
* ``sine M``: sin(mπτ), m = 1..M, the generic smooth artefact that vanishes at both rests (M = 2, 3).

A ratio error / artefact below 1 means the accelerometers could correct the artefact; above 1, the correction
would add error. Run: ``python benchmarks/bench_artefact.py [--seeds 101-108] [--markdown benchmarks/ARTEFACT.md]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from imupipe.conventions import GRAVITY_IN_WORLD_MPS2, SEGMENTS
from imupipe.fusion import FusionParams, fuse_trial
from imupipe.io.trial import read_trial
from imupipe.rotations import rotation_from_wxyz
from imupipe.synth import SynthConfig, generate_trial, write_trial
from imupipe.synth import kinematics as chain
from imupipe.synth.motion import transition_bump

DEFAULT_SEEDS = tuple(range(101, 109))
#: (name, number of sine functions; 0 = the generator's exact bump)
BASES: tuple[tuple[str, int], ...] = (("exact", 0), ("sine 2", 2), ("sine 3", 3))
#: Finite-difference step of the sensitivity J [rad]; the chain's acceleration is smooth, so central differences
#: carry a relative error of about (step x shape)^2, ~1e-7 here, far below every figure reported.
_EPS_RAD = 1e-4

Shape = tuple[np.ndarray, np.ndarray, np.ndarray]  # b(t), b'(t), b''(t) on the transition's samples


def basis_shapes(n_sines: int, time_s: np.ndarray, start_s: float, end_s: float, bump: Shape) -> list[Shape]:
    """The artefact time courses with their first two time derivatives [1, 1/s, 1/s²]."""
    if n_sines == 0:
        return [bump]
    dur = end_s - start_s
    tau = (time_s - start_s) / dur
    out = []
    for m in range(1, n_sines + 1):
        w = m * np.pi / dur
        s = np.sin(m * np.pi * tau)
        out.append((s, w * np.cos(m * np.pi * tau), -(w**2) * s))
    return out


def sagittal_accelerations(
    body: chain.Body, mounts: Sequence[tuple[str, np.ndarray]], q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> np.ndarray:
    """(N, S, 2) acceleration [m/s²] of each mounted point (segment, r_in_segment_m), model x (anterior) and z."""
    motion = chain.chain_motion(body, q, qd, qdd)
    model_from_world = body.world_from_model.inv()
    zero = np.zeros(3)
    acc = [chain.point_motion(body, motion[seg], r, zero, zero)[2] for seg, r in mounts]
    return np.stack([model_from_world.apply(a)[:, [0, 2]] for a in acc], axis=1)


def sensitivity(
    body: chain.Body,
    mounts: Sequence[tuple[str, np.ndarray]],
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    shapes: Sequence[Shape],
) -> np.ndarray:
    """Columns d(accelerations)/d(c_{k,m}) for segment k's angle perturbed by c shape_m, as (N*S*2, 4*M).

    Segment angle k = sum of joints 0..k, so its perturbation is +shape on joint k and -shape on joint k+1.
    """
    cols = []
    for k in range(len(SEGMENTS)):
        for shape in shapes:
            plus, minus = [], []
            for x, b in zip((q, qd, qdd), shape, strict=True):
                d = np.zeros_like(x)
                d[:, k] += b
                if k + 1 < d.shape[1]:
                    d[:, k + 1] -= b
                plus.append(x + _EPS_RAD * d)
                minus.append(x - _EPS_RAD * d)
            diff = sagittal_accelerations(body, mounts, *plus) - sagittal_accelerations(body, mounts, *minus)
            cols.append((diff / (2.0 * _EPS_RAD)).ravel())
    return np.column_stack(cols)


def in_plane_artefact_rad(trial: Any, dev: str, rows: np.ndarray) -> np.ndarray:
    """The true artefact's rotation about the segment's mediolateral (y) axis [rad] at master-grid ``rows``.

    world_from_sensor = world_from_segment Exp(a) segment_from_sensor (``imupipe.synth.sensors``), so
    Exp(a) = world_from_segment^-1 world_from_sensor sensor_from_segment.
    """
    s = trial.sensors[dev]
    seg = rotation_from_wxyz(trial.world_from_segment_quat_wxyz[s.segment][rows])
    sensor = rotation_from_wxyz(s.world_from_sensor_quat_wxyz[rows])
    mount = rotation_from_wxyz(np.asarray(s.sensor_from_segment_quat_wxyz))
    return (seg.inv() * sensor * Rotation.concatenate([mount] * rows.size)).as_rotvec()[:, 1]


def run_seed(cfg: SynthConfig, work_dir: Path) -> list[dict[str, Any]]:
    """One row per (transition, basis, segment): oracle error and artefact RMS [deg]."""
    truth_trial = generate_trial(cfg)
    folder = write_trial(truth_trial, work_dir)
    truth = json.loads((folder / "truth" / "truth.json").read_text())
    trial = read_trial(folder, sensors={dev: s["segment"] for dev, s in truth["sensors"].items()})
    fusion = fuse_trial(trial, FusionParams())
    common = truth_trial.common
    t = trial.time_s
    if t.size != int(common.sum()) or np.max(np.abs(t - truth_trial.time_s[common])) > 1e-9:
        raise AssertionError("the trial's time base differs from the synthetic truth")
    body = truth_trial.body
    devs = list(truth_trial.sensors)
    mounts = [(truth_trial.sensors[d].segment, truth_trial.sensors[d].position_in_segment_m) for d in devs]
    q, qd, qdd = (x[common] for x in (truth_trial.q, truth_trial.qd, truth_trial.qdd))
    model_from_world = body.world_from_model.inv()
    measured = []
    for d in devs:
        world_from_sensor = rotation_from_wxyz(fusion.sensors[d].world_from_sensor_quat_wxyz)
        acc_world = world_from_sensor.apply(trial.sensors[d].acc_in_sensor_mps2) + GRAVITY_IN_WORLD_MPS2
        acc = model_from_world.apply(acc_world)[:, [0, 2]]
        acc[~trial.sensors[d].valid] = np.nan  # a dropped packet carries no information
        measured.append(acc)
    err = np.stack(measured, axis=1) - sagittal_accelerations(body, mounts, q, qd, qdd)
    _, g, dg, ddg = transition_bump(truth_trial.motion, t)
    rows: list[dict[str, Any]] = []
    for i, ph in enumerate(truth["phases"]):
        sel = (t > ph["start_s"]) & (t < ph["end_s"])
        e = err[sel].ravel()
        ok = np.isfinite(e)
        master_rows = np.flatnonzero(common)[sel]
        artefact = {
            truth_trial.sensors[d].segment: in_plane_artefact_rad(truth_trial, d, master_rows) for d in devs
        }
        for name, n_sines in BASES:
            shapes = basis_shapes(n_sines, t[sel], ph["start_s"], ph["end_s"], (g[sel], dg[sel], ddg[sel]))
            a = sensitivity(body, mounts, q[sel], qd[sel], qdd[sel], shapes)
            coef_err = np.linalg.lstsq(a[ok], e[ok], rcond=None)[0].reshape(len(SEGMENTS), len(shapes))
            b = np.column_stack([s[0] for s in shapes])
            for k, seg in enumerate(SEGMENTS):
                if seg not in artefact:
                    continue
                rows.append({
                    "seed": cfg.seed, "phase": i, "basis": name, "segment": seg,
                    "error_deg": float(np.degrees(np.sqrt(np.mean((b @ coef_err[k]) ** 2)))),
                    "artefact_deg": float(np.degrees(np.sqrt(np.mean(artefact[seg] ** 2)))),
                })  # fmt: skip
    return rows


def table(rows: list[dict[str, Any]]) -> list[str]:
    """Per basis and segment: median and max over transitions of the oracle error vs the artefact [deg]."""
    lines = ["| basis | segment | artefact RMS median (max) deg | oracle error median (max) deg | "
             "transitions where error < artefact |", "|---|---|---|---|---|"]  # fmt: skip
    for name, _ in BASES:
        for seg in SEGMENTS:
            sub = [r for r in rows if r["basis"] == name and r["segment"] == seg]
            if not sub:
                continue
            art = np.array([r["artefact_deg"] for r in sub])
            err = np.array([r["error_deg"] for r in sub])
            lines.append(f"| {name} | {seg} | {np.median(art):.2f} ({art.max():.2f}) | "
                         f"{np.median(err):.2f} ({err.max():.2f}) | {int((err < art).sum())}/{len(sub)} |")  # fmt: skip
    return lines


def _seeds(text: str) -> tuple[int, ...]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out.extend(range(int(a), int(b or a) + 1))
    return tuple(out)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the oracle on every seed, with and without the artefact's translation; print (and write) the tables."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seeds", type=_seeds, default=DEFAULT_SEEDS, help="e.g. 101-108 or 101,105")
    ap.add_argument("--markdown", type=Path, default=None, help="write the tables to this Markdown file")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    log: Callable[[str], None] = print
    cases = {"default": SynthConfig(), "no_artefact_translation": SynthConfig(artefact_translation_m=0.0)}
    rows: dict[str, list[dict[str, Any]]] = {}
    for name, base in cases.items():
        rows[name] = []
        for seed in args.seeds:
            with tempfile.TemporaryDirectory() as d:
                rows[name] += run_seed(base.with_(seed=seed), Path(d))
            log(f"{name:24s} seed {seed} done ({time.perf_counter() - t0:.0f} s)")
    generic = [r for r in rows["default"] if r["basis"] != "exact"]
    ratio = float(np.median([r["error_deg"] / max(r["artefact_deg"], 1e-12) for r in generic]))
    lines = [
        "# Observability of the in-plane skin-motion artefact from the accelerometers (issue 4)",
        "",
        "Generated by `benchmarks/bench_artefact.py`; regenerate with",
        "`.venv/bin/python benchmarks/bench_artefact.py --markdown benchmarks/ARTEFACT.md`. Method and the oracle's "
        f"knowledge: the module docstring. Seeds {args.seeds[0]}-{args.seeds[-1]}, every true transition.",
        "",
        "## Default synthetic errors (artefact rotation 0.03 rad peak, translation 5 mm peak, all sensor errors)",
        "",
        *table(rows["default"]),
        "",
        "## The same without the artefact's translation (the most favourable case)",
        "",
        *table(rows["no_artefact_translation"]),
        "",
        f"Ratio oracle error / artefact, generic bases, default errors, median over transitions and segments: "
        f"{ratio:.2f} (below 1: the accelerometers could correct the artefact). Run time "
        f"{time.perf_counter() - t0:.0f} s.",
    ]
    print("\n".join(lines))
    if args.markdown is not None:
        args.markdown.write_text("\n".join(lines) + "\n")
    return {"rows": rows, "ratio": ratio}


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
