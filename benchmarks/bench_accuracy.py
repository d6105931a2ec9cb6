"""Accuracy of the whole library chain against ground truth (issues 3 and 4), on seeds nobody tuned to.

Per synthetic case (``imupipe.synth`` -> MT Manager exports on disk -> ``read_trial`` -> ``fuse_trial`` ->
``compute_angles`` -> ``detect_phases`` -> ``choose_generator("auto")`` -> ``fit_vhc``), compared with the
trial's own ``truth/angles.csv`` and ``truth/truth.json``:

* sagittal segment / joint angle RMS over the common span [deg] (targets 1.0 / 1.5);
* every true transition matched with a detected one of the same kind: start and end errors [s] (target 0.2);
* the generator chosen by ``auto`` against the true one;
* the fitted constraints of each detected transition, evaluated along the TRUE motion (the true value of the
  chosen generator over the true transition interval), against the true angles: worst RMS over the fitted
  coordinates per phase [deg] (target 1.0).

Real data (``tests/fixtures/xsens/opensim_fixtures``): orientation agreement with the files' own XKF3hm
after one constant heading offset, t >= 3 s (targets 0.5 shank / 2.0 thigh deg), and the phases of the tibia
sit-to-stand recording (orientation only, 40 Hz, 68 dropped packets; 8 rises, see tests/motion).

``--budget`` adds the error budget on the same seeds: the default case with one error source switched off at a
time (its share is the difference to the default row), the clean floor (no error source at all), and each
source alone on top of the clean floor.

Issue 12 scenarios (``imupipe.synth.presets``: 5xSTS and 30-s chair stands, overshooting sit-downs, arm and rise
strategies, sensor faces, sides, 6-axis units at 128 Hz; fusion ``6axis`` where the units have no magnetometer,
every other setting the default) against the issue's targets: segments <= 1.0 deg and joints <= 1.5 deg RMS,
every rise and sit found, each true seat-off inside a detected rise that starts at most 0.5 s before it and ends
within 0.15 s of the true full extension, and the fitted VHC adding at most 0.3 deg to its input per phase. A
stage that refuses (calibration, phases, generator) is an outcome: its row counts the refusals.

Run: ``python benchmarks/bench_accuracy.py [--seeds 101-108] [--budget] [--markdown benchmarks/ACCURACY.md]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.errors import ImupipeError, MotionGeneratorError
from imupipe.fusion import FusionParams, fuse_trial
from imupipe.fusion.metrics import agreement
from imupipe.io.trial import read_trial
from imupipe.kinematics import AnglesParams, compute_angles, compute_angles_from_orientations
from imupipe.motion.generator import choose_generator
from imupipe.motion.phases import detect_phases
from imupipe.synth import CLEAN, SynthConfig, default_sensors, generate_trial, preset, write_trial
from imupipe.synth.events import RISE_END_TOL_S, RISE_LEAD_MAX_S, score_phases
from imupipe.vhc.fit import fit_vhc
from imupipe.vhc.relation import relation_miss_rms, true_relation

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures" / "xsens" / "opensim_fixtures"
PAIR = FIXTURES / "MT_012005D6_031-000"
PAIR_NAMES = {"00B421AF": "shank", "00B4227B": "thigh"}
TIBIA = FIXTURES / "MT_012005D6-000_sit_to_stand-000_00B421ED.txt"
DEFAULT_SEEDS = tuple(range(101, 109))
TARGETS = {"segment_deg": 1.0, "joint_deg": 1.5, "edge_s": 0.2, "vhc_deg": 1.0, "shank_deg": 0.5,
           "thigh_deg": 2.0}  # fmt: skip


@dataclass(frozen=True)
class Case:
    """One synthetic configuration: the synth config (seed replaced per run) and the fusion settings."""

    name: str
    synth: SynthConfig
    fusion: FusionParams = field(default_factory=FusionParams)


def cases() -> list[Case]:
    """The benchmark's configurations (issue 3/4 targets apply to every one)."""
    base = SynthConfig()
    return [
        Case("default", base),
        Case("strong_mag", base.with_(mag_disturbance_au=1.0)),
        Case("6axis", base, FusionParams(mode="6axis")),
        Case("shank_only", base.with_(sensors=default_sensors(("shank",)))),
        Case("shank_thigh", base.with_(sensors=default_sensors(("shank", "thigh")))),
        Case("generator_knee", base.with_(generator="knee")),
    ]


#: Issue 12 targets (item 6, "Done when").
ISSUE12_TARGETS = {"lead_s": RISE_LEAD_MAX_S, "end_s": RISE_END_TOL_S, "vhc_excess_deg": 0.3}
#: Issue 12 scenarios: presets of imupipe.synth (fusion 6axis for units without a magnetometer).
ISSUE12_PRESETS: tuple[str, ...] = (
    "standard",  # the default trial (= the `default` case above): the reference row
    "5xSTS",
    "5xSTS_arms_crossed_6axis_128hz",
    "5xSTS_arms_crossed_6axis_128hz_overshoot",
    "5xSTS_arms_forward",
    "5xSTS_hands_on_thighs",
    "5xSTS_armrests",
    "5xSTS_left_upside_down_6axis",
    "30s_chair_stand",
    "30s_chair_stand_arms_crossed_6axis_128hz",
    "continuous",
    "standard_seated",
    "overshoot",
    "overshoot_seated",
    "arms_crossed",
    "arms_forward",
    "hands_on_thighs",
    "armrests",
    "momentum",
    "quasi_static",
    "6axis_128hz",
    "left_side",
    "upside_down",
    "faces_mixed",
    "sternum_no_arm",
)


def issue12_cases() -> list[Case]:
    """The issue 12 scenarios (:data:`ISSUE12_PRESETS`), each with the fusion mode its units allow."""
    out = []
    for name in ISSUE12_PRESETS:
        cfg = preset(name)
        out.append(Case(name, cfg, FusionParams(mode="9axis" if cfg.magnetometer else "6axis")))
    return out


#: Error sources of the default config, each switched off alone for the budget (field -> value when off).
ERROR_SOURCES: dict[str, dict[str, Any]] = {
    "sensor_noise": {"acc_noise_density_mps2_rthz": 0.0, "gyr_noise_density_rad_s_rthz": 0.0,
                     "mag_noise_density_au_rthz": 0.0},
    "gyro_bias": {"gyr_bias_std_rad_s": 0.0, "gyr_bias_random_walk_rad_s_rts": 0.0},
    "acc_bias": {"acc_bias_std_mps2": 0.0},
    "artefact_rotation": {"artefact_rotation_rad": 0.0},
    "artefact_translation": {"artefact_translation_m": 0.0},
    "mag_disturbance": {"mag_disturbance_au": 0.0},
    "mount_tilt": {"mount_tilt_rad": 0.0},
    "drops": {"drop_bursts_per_s": 0.0},
    "jitter": {"duration_jitter": 0.0, "amplitude_jitter_rad": 0.0, "edge_jitter_samples": 0},
}  # fmt: skip


def budget_cases() -> list[Case]:
    """Default config with one error source off at a time, plus the clean floor (heading drawn per seed)."""
    base = SynthConfig()
    clean = CLEAN.with_(heading_rad=None)
    out = [Case(f"no_{k}", base.with_(**v)) for k, v in ERROR_SOURCES.items()]
    out.append(Case("clean", clean))
    for k, v in ERROR_SOURCES.items():  # the reverse: only this source on, from the clean floor
        if all(getattr(clean, f) == getattr(base, f) for f in v):
            continue  # already on in the clean preset (the mounting tilt)
        out.append(Case(f"only_{k}", clean.with_(**{f: getattr(base, f) for f in v})))
    return out


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if len(values) else math.nan


def _rms_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.sqrt(np.nanmean((np.asarray(a) - np.asarray(b)) ** 2))))


def _time_offset_ms(t: np.ndarray, q: np.ndarray, truth: np.ndarray, select: np.ndarray) -> float:
    """The shift tau [ms] (|tau| <= 20, 1 ms steps) minimising the RMS of q(t + tau) - truth(t) on ``select``;
    negative: the estimate leads the truth."""
    ok = np.isfinite(q)
    taus = np.arange(-0.020, 0.0205, 0.001)
    err = [np.mean((np.interp(t + tau, t[ok], q[ok]) - truth)[select] ** 2) for tau in taus]
    return float(1000.0 * taus[int(np.argmin(err))])


def _match(detected: Sequence[Any], truth: Sequence[dict[str, Any]]) -> list[Any | None]:
    """For each true transition, the detected transition of the same kind with the largest time overlap."""
    out: list[Any | None] = []
    for tr in truth:
        best, best_overlap = None, 0.0
        for p in detected:
            overlap = min(p.end_s, tr["end_s"]) - max(p.start_s, tr["start_s"])
            if p.kind == tr["kind"] and overlap > best_overlap:
                best, best_overlap = p, overlap
        out.append(best)
    return out


def _refused_row(
    cfg: SynthConfig, truth: dict[str, Any], stage: str, err: Exception, t0: float
) -> dict[str, Any]:
    """The row of a chain that stopped at ``stage`` with a one-line reason (no figures past it)."""
    return {"seed": cfg.seed, "refused_stage": stage, "refusal": str(err), "segment_rms_deg": {},
            "joint_rms_deg": {}, "n_true": len(truth["phases"]), "n_found": 0, "n_missed": len(truth["phases"]),
            "true_generator": truth["generator"], "generator": "refused", "events": score_phases([], truth["repetitions"]),
            "vhc_rms_deg_per_phase": [], "angle_rms_deg_per_phase": [], "vhc_worst_deg": math.nan,
            "chain_s": time.perf_counter() - t0}  # fmt: skip


def run_chain(cfg: SynthConfig, fusion_params: FusionParams, work_dir: Path) -> dict[str, Any]:
    """Write ``cfg``'s trial to ``work_dir``, run the library chain on the files and score it against truth."""
    folder = write_trial(generate_trial(cfg), work_dir)
    truth = json.loads((folder / "truth" / "truth.json").read_text())
    true_angles = pd.read_csv(folder / "truth" / "angles.csv")
    t0 = time.perf_counter()
    trial = read_trial(folder, sensors={dev: s["segment"] for dev, s in truth["sensors"].items()})
    try:
        fusion = fuse_trial(trial, fusion_params)
        angles = compute_angles(trial, fusion, AnglesParams())
    except ImupipeError as err:  # a refusal (e.g. no static pose) is an outcome to report
        return _refused_row(cfg, truth, "fusion/angles", err, t0)
    t = angles.time_s
    if t.size != len(true_angles) or np.max(np.abs(t - true_angles["time_s"].to_numpy())) > 1e-6:
        raise AssertionError("the trial's time base differs from truth/angles.csv")
    truth_q = {k: true_angles[k].to_numpy() for k in (*JOINTS, *SEGMENTS)}
    avail = [k for k in angles.available]
    out: dict[str, Any] = {
        "seed": cfg.seed,
        "segment_rms_deg": {k: _rms_deg(angles.q[k], truth_q[k]) for k in SEGMENTS if k in avail},
        "joint_rms_deg": {k: _rms_deg(angles.q[k], truth_q[k]) for k in JOINTS if k in avail},
    }
    # The same errors restricted to the true transitions: what a constraint fitted there can at best achieve.
    moving = np.zeros(t.size, dtype=bool)
    for tr in truth["phases"]:
        moving |= (t >= tr["start_s"]) & (t <= tr["end_s"])
    out["transition_rms_deg"] = {k: _rms_deg(angles.q[k][moving], truth_q[k][moving]) for k in avail}
    out["time_offset_ms"] = {
        k: _time_offset_ms(t, angles.q[k], truth_q[k], moving) for k in SEGMENTS if k in avail
    }
    q = {k: angles.q[k] for k in avail}
    try:
        phases = detect_phases(t, q, {k: angles.qd[k] for k in avail})
    except MotionGeneratorError as err:
        row = _refused_row(cfg, truth, "phases", err, t0)
        return {**row, **{k: v for k, v in out.items() if k.endswith("_rms_deg")}}
    out["events"] = score_phases(phases.transitions, truth["repetitions"])
    true_tr = truth["phases"]
    matched = _match(phases.transitions, true_tr)
    start_err = [
        abs(p.start_s - tr["start_s"]) if p else math.inf for p, tr in zip(matched, true_tr, strict=True)
    ]
    end_err = [abs(p.end_s - tr["end_s"]) if p else math.inf for p, tr in zip(matched, true_tr, strict=True)]
    out.update(
        n_true=len(true_tr), n_found=len(phases.transitions), n_missed=sum(p is None for p in matched),
        start_err_s=start_err, end_err_s=end_err,
        max_edge_err_s=max(start_err + end_err) if true_tr else 0.0,
        # signed: detected - true, to tell a systematic lag from scatter
        start_bias_s=_mean([p.start_s - tr["start_s"] for p, tr in zip(matched, true_tr, strict=True) if p]),
        end_bias_s=_mean([p.end_s - tr["end_s"] for p, tr in zip(matched, true_tr, strict=True) if p]),
        true_generator=truth["generator"],
    )  # fmt: skip
    try:
        choice = choose_generator(t, q, angles.q_std, phases.transitions)
    except MotionGeneratorError as err:  # a refusal is an outcome to report, e.g. a lone non-monotonic shank
        out.update(generator="refused", refusal=str(err), vhc_rms_deg_per_phase=[], angle_rms_deg_per_phase=[],
                   pooled_vhc_rms_deg_per_phase=[],
                   vhc_worst_deg=math.nan,
                   vhc_worst_coordinate="", chain_s=time.perf_counter() - t0)  # fmt: skip
        return out
    vhc = fit_vhc(t, q, {k: angles.qd[k] for k in avail}, choice, q_std={k: angles.q_std[k] for k in avail})
    out["generator"] = choice.name
    # sit-downs that overshoot, used up to the generator's turn (imupipe.motion.trim), and rises used from the
    # generator's onset after a seated lean (imupipe.motion.lead): (phases cut, phases) each
    parts = [g.trimmed.part if g.trimmed is not None else "" for g in choice.phases]
    out["generator_trimmed"] = [parts.count("tail"), len(choice.phases)]
    out["generator_lead_trimmed"] = [parts.count("lead"), len(choice.phases)]
    per_phase: list[dict[str, float]] = []
    pooled_err: list[dict[str, float]] = []
    angle_err: list[dict[str, float]] = []
    coord_err: list[dict[str, dict[str, float]]] = []
    pooled = {f.kind: f for f in vhc.pooled}
    for fit, ph, gen in zip(vhc.phases, phases.transitions, choice.phases, strict=True):
        tr = next((tr for p, tr in zip(matched, true_tr, strict=True) if p is ph), None)
        if tr is None:
            continue  # a spurious transition has no true motion to compare with (counted as not matched)
        # the generator's true value: a coordinate's own truth, or the combination theta = sum_j w_j q_j
        theta_all = (truth_q[choice.name] if choice.name in truth_q
                     else sum(w * truth_q[j] for j, w in choice.weights.items()))  # fmt: skip
        # the true phase while its true generator advances: a turn-round without a pause (5xSTS) overlaps the
        # rise's end with the sit-down's start, the true theta still finishing the one in the other's interval
        sel = _advancing((t >= tr["start_s"]) & (t <= tr["end_s"]), theta_all, gen.theta.increasing)
        # the constraint describes the sit-down up to the generator's turn, not the settling back after it (a
        # reversal no q = Phi(theta) can follow), and the rise from the generator's onset, not the seated lean
        # before it (the body moving at a constant theta): scored on the same footing as it is fitted
        if gen.trimmed is not None and gen.trimmed.part == "lead":
            sel &= t > gen.trimmed.end_s
        elif gen.trimmed is not None:
            sel &= t < gen.trimmed.start_s
        theta_true = theta_all[sel]
        per_phase.append({k: _rms_deg(f(theta_true), truth_q[k][sel]) for k, f in fit.functions.items()
                          if k != choice.name})  # fmt: skip
        pooled_err.append({k: _rms_deg(f(theta_true), truth_q[k][sel]) for k, f in pooled[ph.kind].functions.items()
                           if k != choice.name})  # fmt: skip
        angle_err.append({k: _rms_deg(q[k][sel], truth_q[k][sel]) for k in per_phase[-1]})
        coord_err.append(
            _vhc_decomposition(t, sel, theta_true, truth_q, q, gen, per_phase[-1], angle_err[-1])
        )
    worst = [max(d.values()) for d in per_phase if d]
    # Per phase and coordinate: the fit's error, its input's (the measured relation's miss, same footing) and
    # the parts of the old excess (module doc of imupipe.vhc.relation; vhc_excess_decomposition.py prints them).
    out["vhc_coordinates_deg_per_phase"] = [d for d in coord_err if d]
    # (a coordinate whose measured theta never falls inside the true range has no relation figure: left out)
    out["vhc_excess_relation_deg_per_phase"] = [
        max((c["vhc"] - c["relation_input"] for c in d.values() if c["n_relation"] > 0), default=math.nan)
        for d in coord_err
        if d
    ]
    # The one constraint per kind that a controller uses, evaluated along each repetition's own true motion.
    out["pooled_vhc_rms_deg_per_phase"] = [max(d.values()) for d in pooled_err if d]
    # Per phase, the worst measured-angle error over the same coordinates and interval: the VHC's input error.
    out["angle_rms_deg_per_phase"] = [max(d.values()) for d in angle_err if d]
    out["vhc_rms_deg_per_phase"] = worst
    out["vhc_worst_deg"] = max(worst) if worst else math.nan
    out["vhc_worst_coordinate"] = (
        max(((k, v) for d in per_phase for k, v in d.items()), key=lambda kv: kv[1])[0] if worst else ""
    )
    out["chain_s"] = time.perf_counter() - t0
    return out


def _advancing(sel: np.ndarray, theta_true: np.ndarray, increasing: bool) -> np.ndarray:
    """``sel`` (a true phase's samples) from the true generator's lowest point against its direction in the
    phase's first half (the first such sample) to its highest in the second half (the last): where the true
    theta advances over the phase. A phase whose true theta is monotone keeps every sample; one that overlaps its neighbour's motion (a
    turn-round without a pause: the true theta still finishing the rise when the sit-down's interval begins)
    loses the overlap, where no q = Phi(theta) of this phase describes the truth."""
    idx = np.flatnonzero(sel)
    if idx.size < 4:
        return sel
    x = (1.0 if increasing else -1.0) * np.asarray(theta_true, dtype=float)[idx]
    half = idx.size // 2
    head, tail = x[:half], x[half:]
    lo = int(np.flatnonzero(head == np.nanmin(head))[0]) if np.isfinite(head).any() else 0
    hi = half + (
        int(np.flatnonzero(tail == np.nanmax(tail))[-1]) if np.isfinite(tail).any() else tail.size - 1
    )
    out = np.zeros_like(sel)
    out[idx[lo : hi + 1]] = True
    return out


def _vhc_decomposition(
    t: np.ndarray,
    sel: np.ndarray,
    theta_true: np.ndarray,
    truth_q: dict[str, np.ndarray],
    q: dict[str, np.ndarray],
    gen: Any,
    vhc_deg: dict[str, float],
    input_deg: dict[str, float],
) -> dict[str, dict[str, float]]:
    """Per coordinate of one matched phase [deg]: ``vhc`` (the fit along the true motion against the truth),
    ``input`` (RMS of q_meas - q_true over the true phase, the old input figure), ``relation_input`` (RMS of
    q_meas - R(theta_meas) over the fit's own samples inside the true phase: the measured relation's miss),
    ``propagated`` (RMS of R(theta_meas) - R(theta_true): the generator's error carried by the slope), and
    ``approx_d3`` / ``approx_d5`` (RMS residual of the best degree-3 / 5 polynomial through the TRUE pairs: the
    basis's own floor)."""
    idx = np.arange(gen.start_index, gen.end_index + 1)
    inside = sel[idx]
    theta_fit = gen.theta.theta_rad[inside]  # the fit's own (monotone) theta on its samples in the true phase
    t_sel = np.flatnonzero(sel)
    out: dict[str, dict[str, float]] = {}
    for k in vhc_deg:
        try:
            rel = true_relation(theta_true, truth_q[k][sel])
        except ValueError:
            continue
        miss, n = relation_miss_rms(rel, theta_fit, q[k][idx][inside])
        # the true relation at the measured theta vs at the true theta, on the same samples
        on_fit = np.isin(t_sel, idx[inside])
        prop = rel(theta_fit) - truth_q[k][idx][inside]
        prop = prop[np.isfinite(prop)]
        ok = np.isfinite(theta_true) & np.isfinite(truth_q[k][sel])
        approx = {}
        for d in (3, 5):
            series = np.polynomial.Legendre.fit(theta_true[ok], truth_q[k][sel][ok], d)
            approx[d] = math.degrees(
                float(np.sqrt(np.mean((series(theta_true[ok]) - truth_q[k][sel][ok]) ** 2)))
            )
        out[k] = {
            "vhc": vhc_deg[k], "input": input_deg[k], "relation_input": math.degrees(miss),
            "propagated": math.degrees(float(np.sqrt(np.mean(prop**2)))) if prop.size else math.nan,
            "approx_d3": approx[3], "approx_d5": approx[5], "n_relation": float(n),
            "fit_share": float(on_fit.mean()),
        }  # fmt: skip
    return out


def run_case(case: Case, seeds: Sequence[int]) -> list[dict[str, Any]]:
    """``run_chain`` on every seed, each trial in its own temporary folder."""
    rows = []
    for seed in seeds:
        with tempfile.TemporaryDirectory() as d:
            rows.append(run_chain(case.synth.with_(seed=seed), case.fusion, Path(d)))
    return rows


def real_pair_agreement(params: FusionParams | None = None) -> dict[str, float]:
    """RMS [deg] to each file's XKF3hm after one heading offset, t >= 3 s, for the real shank/thigh pair."""
    trial = read_trial(PAIR)
    result = fuse_trial(trial, params or FusionParams())
    late = trial.time_s >= 3.0
    out = {}
    for dev, name in PAIR_NAMES.items():
        ref = trial.sensors[dev].global_from_sensor_quat_wxyz
        assert ref is not None
        out[name] = float(
            np.degrees(agreement(result.sensors[dev].world_from_sensor_quat_wxyz, ref, late).rms_rad)
        )
    return out


def real_tibia_phases() -> dict[str, Any]:
    """Phases of the real tibia sit-to-stand file (on-board orientation -> angles -> detect_phases)."""
    trial = read_trial(TIBIA)
    (dev,) = trial.sensors
    quat = trial.sensors[dev].global_from_sensor_quat_wxyz
    assert quat is not None
    angles = compute_angles_from_orientations(trial.time_s, {"shank": quat}, None, AnglesParams())
    phases = detect_phases(angles.time_s, {"shank": angles.q["shank"]}, {"shank": angles.qd["shank"]})
    rises = phases.of_kind("sit_to_stand")
    return {"n_samples": trial.n_samples, "dropped": int((~trial.sensors[dev].valid).sum()),
            "rises": len(rises), "sits": len(phases.of_kind("stand_to_sit")),
            "rise_s": [(round(p.start_s, 2), round(p.end_s, 2)) for p in rises]}  # fmt: skip


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Worst (max) over seeds of every headline figure, plus pass flags against the targets."""
    seg = [max(r["segment_rms_deg"].values()) for r in rows if r["segment_rms_deg"]]
    jnt = [max(r["joint_rms_deg"].values()) for r in rows if r["joint_rms_deg"]]
    vhc = [r["vhc_worst_deg"] for r in rows if not math.isnan(r["vhc_worst_deg"])]
    s = {
        "seeds": [r["seed"] for r in rows],
        "segment_max_deg": max(seg) if seg else math.nan,
        "segment_mean_deg": float(np.mean([v for r in rows for v in r["segment_rms_deg"].values()])),
        "joint_max_deg": max(jnt) if jnt else math.nan,
        "transition_max_deg": max(max(r["transition_rms_deg"].values()) for r in rows),
        "time_offset_ms": float(np.median([v for r in rows for v in r["time_offset_ms"].values()])),
        "edge_max_s": max(r["max_edge_err_s"] for r in rows),
        "edge_p90_s": float(np.percentile([e for r in rows for e in r["start_err_s"] + r["end_err_s"]], 90)),
        "start_bias_s": float(np.mean([r["start_bias_s"] for r in rows])),
        "end_bias_s": float(np.mean([r["end_bias_s"] for r in rows])),
        "missed": sum(r["n_missed"] for r in rows),
        "spurious": sum(r["n_found"] - (r["n_true"] - r["n_missed"]) for r in rows),
        "generator_ok": sum(r["generator"] == r["true_generator"] for r in rows),
        "generators": sorted({r["generator"] for r in rows}),
        "vhc_max_deg": max(vhc) if vhc else math.nan,
        "vhc_phase_over_target": sum(
            v > TARGETS["vhc_deg"] for r in rows for v in r["vhc_rms_deg_per_phase"]
        ),
        "vhc_phases": sum(len(r["vhc_rms_deg_per_phase"]) for r in rows),
        "angle_phase_max_deg": max((v for r in rows for v in r["angle_rms_deg_per_phase"]), default=math.nan),
        "angle_phase_over_target": sum(
            v > TARGETS["vhc_deg"] for r in rows for v in r["angle_rms_deg_per_phase"]
        ),
        "pooled_vhc_max_deg": max(
            (v for r in rows for v in r["pooled_vhc_rms_deg_per_phase"]), default=math.nan
        ),
        "pooled_vhc_phase_over_target": sum(
            v > TARGETS["vhc_deg"] for r in rows for v in r["pooled_vhc_rms_deg_per_phase"]
        ),  # fmt: skip
        "n": len(rows),
    }
    return s


def issue12_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Worst over seeds of the issue 12 figures, with the refusals counted per stage and the targets' verdict."""
    seg = [v for r in rows for v in r["segment_rms_deg"].values()]
    jnt = [v for r in rows for v in r["joint_rms_deg"].values()]
    ev = [r["events"] for r in rows]
    excess = [v - a for r in rows for v, a in zip(r["vhc_rms_deg_per_phase"], r["angle_rms_deg_per_phase"],
                                                  strict=True)]  # fmt: skip
    refused: dict[str, int] = {}
    for r in rows:
        stage = r.get("refused_stage") or ("generator" if r["generator"] == "refused" else "")
        if stage:
            refused[stage] = refused.get(stage, 0) + 1
    n_reps = sum(e["n"] for e in ev)
    s = {
        "seeds": [r["seed"] for r in rows], "n": len(rows), "refused": refused,
        "refusal": next((r["refusal"] for r in rows if r.get("refusal")), ""),
        "segment_max_deg": max(seg, default=math.nan), "joint_max_deg": max(jnt, default=math.nan),
        "reps": n_reps, "rises_found": sum(e["rises_found"] for e in ev), "sits_found": sum(e["sits_found"] for e in ev),
        "seat_off_inside": sum(e["seat_off_inside"] for e in ev), "lead_ok": sum(e["lead_ok"] for e in ev),
        "end_ok": sum(e["end_ok"] for e in ev),
        "vhc_excess_max_deg": max(excess, default=math.nan),
        # the same figure on the fit's footing, per coordinate (run_chain): the target's measure
        "vhc_excess_relation_max_deg": max(
            (v for r in rows for v in r.get("vhc_excess_relation_deg_per_phase", []) if not math.isnan(v)),
            default=math.nan,
        ),
        "generators": sorted({r["generator"] for r in rows}),
        "trimmed": [sum(r.get("generator_trimmed", [0, 0])[i] for r in rows) for i in (0, 1)],
        "lead_trimmed": [sum(r.get("generator_lead_trimmed", [0, 0])[i] for r in rows) for i in (0, 1)],
    }  # fmt: skip
    s["pass"] = bool(
        not refused and len(seg) and s["segment_max_deg"] <= TARGETS["segment_deg"]
        and s["joint_max_deg"] <= TARGETS["joint_deg"]
        and s["rises_found"] == s["sits_found"] == s["seat_off_inside"] == s["lead_ok"] == s["end_ok"] == n_reps
        and s["vhc_excess_relation_max_deg"] <= ISSUE12_TARGETS["vhc_excess_deg"]
    )  # fmt: skip
    return s


def issue12_table(summaries: dict[str, dict[str, Any]]) -> list[str]:
    """Markdown rows of the issue 12 scenarios: worst over seeds, refusals per stage, pass/fail."""
    lines = [
        "| scenario | seeds | refused (stage: runs) | segment / joint RMS max deg | rises / sits found | seat-off in "
        "rise | rise start <= 0.5 s before seat-off | rise end within 0.15 s of full extension | VHC minus its "
        "input, worst deg (old: max over coordinates apart) | VHC minus its input relation, worst deg "
        "(per coordinate) | generator | all targets |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in summaries.items():
        seeds = s["seeds"]
        span = f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
        refused = ", ".join(f"{k}: {v}" for k, v in s["refused"].items()) or "-"
        n = s["reps"]
        lines.append(
            f"| {name} | {span} | {refused} | {_fmt(s['segment_max_deg'])} / {_fmt(s['joint_max_deg'])} "
            f"| {s['rises_found']}/{n} / {s['sits_found']}/{n} | {s['seat_off_inside']}/{n} | {s['lead_ok']}/{n} "
            f"| {s['end_ok']}/{n} | {_fmt(s['vhc_excess_max_deg'])} | {_fmt(s['vhc_excess_relation_max_deg'])} "
            f"| {', '.join(s['generators'])} "
            f"| {'pass' if s['pass'] else 'FAIL'} |"
        )
    return lines


def _fmt(x: float, digits: int = 2) -> str:
    return "n/a" if isinstance(x, float) and math.isnan(x) else f"{x:.{digits}f}"


def table(summaries: dict[str, dict[str, Any]]) -> list[str]:
    """Markdown rows, one per case: worst over seeds of each figure."""
    lines = [
        "| case | seeds | segment RMS max (mean) deg | joint RMS max deg | edge err max (p90) s | start/end bias s "
        "| missed/spurious | generator ok | angles in transitions max deg | angle time offset ms "
        "| angle input worst per phase deg (phases > 1 deg) "
        "| VHC worst deg (phases > 1 deg) | pooled VHC worst deg (phases > 1 deg) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in summaries.items():
        seeds = s["seeds"]
        span = f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
        lines.append(
            f"| {name} | {span} | {_fmt(s['segment_max_deg'])} ({_fmt(s['segment_mean_deg'])}) "
            f"| {_fmt(s['joint_max_deg'])} | {_fmt(s['edge_max_s'])} ({_fmt(s['edge_p90_s'])}) "
            f"| {s['start_bias_s']:+.2f} / {s['end_bias_s']:+.2f} | {s['missed']}/{s['spurious']} "
            f"| {s['generator_ok']}/{s['n']} ({', '.join(s['generators'])}) | {_fmt(s['transition_max_deg'])} "
            f"| {s['time_offset_ms']:+.0f} "
            f"| {_fmt(s['angle_phase_max_deg'])} ({s['angle_phase_over_target']}/{s['vhc_phases']}) "
            f"| {_fmt(s['vhc_max_deg'])} ({s['vhc_phase_over_target']}/{s['vhc_phases']}) "
            f"| {_fmt(s['pooled_vhc_max_deg'])} ({s['pooled_vhc_phase_over_target']}/{s['vhc_phases']}) |"
        )
    return lines


def _seeds(text: str) -> tuple[int, ...]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out.extend(range(int(a), int(b or a) + 1))
    return tuple(out)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the benchmark, print per-case rows and the summary table; optionally write the Markdown file."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seeds", type=_seeds, default=DEFAULT_SEEDS, help="e.g. 101-108 or 101,105")
    ap.add_argument("--budget", action="store_true", help="also run the one-source-off error budget")
    ap.add_argument("--markdown", type=Path, default=None, help="write the tables to this Markdown file")
    ap.add_argument("--json", type=Path, default=None, help="write every per-seed row to this JSON file")
    ap.add_argument("--issue12", action="store_true", help="also run the issue 12 scenarios (clinical tests)")
    ap.add_argument("--only-issue12", action="store_true", help="run only the issue 12 scenarios")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    log: Callable[[str], None] = print
    rows: dict[str, list[dict[str, Any]]] = {}
    selected = [] if args.only_issue12 else cases() + (budget_cases() if args.budget else [])
    issue = issue12_cases() if args.issue12 or args.only_issue12 else []
    for case in selected + issue:
        rows[case.name] = run_case(case, args.seeds)
        for r in rows[case.name]:
            log(f"{case.name:22s} seed {r['seed']:4d}  seg {max(r['segment_rms_deg'].values(), default=math.nan):.2f}  "
                f"joint {max(r['joint_rms_deg'].values(), default=math.nan):.2f}  "
                f"edges max {r.get('max_edge_err_s', math.nan):.2f} s  found {r['n_found']}/{r['n_true']}  "
                f"gen {r['generator']}/{r['true_generator']}  vhc {_fmt(r['vhc_worst_deg'])} "
                f"({r.get('vhc_worst_coordinate', '')}) {r.get('refused_stage', '')}")  # fmt: skip
    issue_summaries = {c.name: issue12_summary(rows[c.name]) for c in issue}
    if args.only_issue12:
        return _issue12_only(args, rows, issue_summaries, t_start)
    summaries = {name: summarise(r) for name, r in rows.items() if name not in issue_summaries}
    pair = real_pair_agreement()
    tibia = real_tibia_phases()
    main_rows = table({k: v for k, v in summaries.items() if k in {c.name for c in cases()}})
    lines = [
        "# Accuracy of the library chain against truth (issues 3 and 4)",
        "",
        "Generated by `benchmarks/bench_accuracy.py`; regenerate with",
        "`.venv/bin/python benchmarks/bench_accuracy.py --budget --issue12 --markdown benchmarks/ACCURACY.md`.",
        f"Chain: synth -> MT exports -> read_trial -> fuse_trial -> compute_angles -> detect_phases -> "
        f"choose_generator(auto) -> fit_vhc. Seeds {args.seeds[0]}-{args.seeds[-1]} (never used in tests). "
        "Figures are the worst over seeds unless marked.",
        f"Targets: segment <= {TARGETS['segment_deg']} deg, joint <= {TARGETS['joint_deg']} deg RMS; transition "
        f"edges within {TARGETS['edge_s']} s; VHC along the true motion <= {TARGETS['vhc_deg']} deg RMS per phase.",
        "",
        *main_rows,
        "",
        "Real data (fixtures): orientation agreement with XKF3hm after one heading offset, t >= 3 s: "
        f"shank {pair['shank']:.3f} deg (target {TARGETS['shank_deg']}), thigh {pair['thigh']:.3f} deg "
        f"(target {TARGETS['thigh_deg']}). Tibia sit-to-stand ({tibia['n_samples']} samples, "
        f"{tibia['dropped']} dropped): {tibia['rises']} rises, {tibia['sits']} sits found (8 in the recording).",
    ]
    gross = {k: sum(max(r["segment_rms_deg"].values()) > 5.0 for r in rows[k]) for k in summaries}
    lines += ["", "Notes:",
              "- `shank_only`: `auto` refusing is the expected outcome: the true generator (thigh) is not measured "
              "and the true shank reverses by 3-5 deg in every transition (motion, not noise).",
              "- `angles in transitions`: the angle error over the true transitions only, the input of the "
              "constraint fit; the VHC error along the true motion tracks it phase by phase.",
              "- `angle time offset`: median over segments and seeds of the time shift that best aligns the "
              "angles with the truth in the transitions (negative: the estimate leads).",
              "- `angle input worst per phase`: per phase, the measured angles' RMS error over the coordinates the "
              "constraints describe (worst coordinate): what the fit is given. A fit cannot be closer to the truth "
              "than its input by more than averaging within the phase allows.",
              "- `pooled VHC`: the one constraint per kind (fitted on all repetitions of that kind), evaluated "
              "along each repetition's own true motion: it averages the artefact over repetitions but adds "
              "the true repetition-to-repetition variation.",
              "- The VHC miss is the in-plane (mediolateral-axis) skin artefact (budget below). Whether the "
              "accelerometers could see it: `benchmarks/ARTEFACT.md` (an oracle that knows everything but the "
              "artefact still cannot estimate it below its own size with a generic time course).",
              "- Issue 12 trials without a standing rest (5xSTS, 30-s chair stand, continuous): most of the joint "
              "error left is a constant offset of the reference, not the fusion: such a trial never stands still, "
              "so each segment's extremum at the standing turn-rounds is taken as upright, and a turn-round that "
              "reverses before full extension (the synthetic one does) sets the zero off by its shortfall; a "
              "calibration recording (`calibration.trial`) removes it. Arms folded on the chest (`arms_crossed`): "
              "the arm is refused (held on the trunk, its hanging pose never seen), not counted 20 deg off. "
              "Budget: `benchmarks/ANGLE_BUDGET.md` (`bench_angle_budget.py`).",
              *(f"- `{k}`: {n} of {len(rows[k])} seeds with a gross (> 5 deg) segment error." for k, n in gross.items()
                if n)]  # fmt: skip
    if args.budget:
        lines += ["", "## Error budget: one error source off (no_*), none (clean), one alone (only_*)", "",
                  *table({"default": summaries["default"],
                          **{c.name: summaries[c.name] for c in budget_cases()}})]  # fmt: skip
    if issue_summaries:
        lines += ["", *_issue12_section(issue_summaries)]
    lines += ["", f"Total run time {time.perf_counter() - t_start:.0f} s."]
    print("\n".join(lines))
    if args.markdown is not None:
        args.markdown.write_text("\n".join(lines) + "\n")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1, default=float))
    return {"summaries": summaries, "rows": rows, "real_pair_deg": pair, "tibia": tibia}


def _issue12_section(summaries: dict[str, dict[str, Any]]) -> list[str]:
    failing = [k for k, v in summaries.items() if not v["pass"]]
    refusals = [f"- `{k}`: {v['refusal']}" for k, v in summaries.items() if v["refusal"]]
    return [
        "## Issue 12 scenarios (clinical chair-rise tests, `imupipe.synth.presets`)", "",
        f"Targets: segments <= {TARGETS['segment_deg']} deg and joints <= {TARGETS['joint_deg']} deg RMS; every "
        f"rise and sit found; each true seat-off inside a detected rise starting <= {ISSUE12_TARGETS['lead_s']} s "
        f"before it and ending within {ISSUE12_TARGETS['end_s']} s of the true full extension; the VHC adding <= "
        f"{ISSUE12_TARGETS['vhc_excess_deg']} deg to its input per phase. Fusion `6axis` for units without a "
        "magnetometer, every other setting the default.", "",
        *issue12_table(summaries), "",
        "VHC columns, per matched phase: the per-phase fit along the true motion against the truth, minus its "
        "input's error. Old: the worst coordinate's fit error minus the worst coordinate's q_meas - q_true "
        "(possibly another coordinate), which also holds the generator's own error carried by the constraint's "
        "slope (the fit is given the pairs (theta_meas, q_meas), not q alone). Relation (the target's measure): "
        "per coordinate, the fit's error minus the measured pairs' distance from the true relation, q_meas - "
        "R(theta_meas) (`imupipe.vhc.relation`), then the worst; `benchmarks/vhc_excess_decomposition.py` "
        "prints the parts per coordinate. The true motion scored: each true phase while its true generator "
        "advances (from its lowest point against the phase's direction in the phase's first half to its highest "
        "in the second): a turn-round without a pause overlaps the rise's end with the sit-down's start (the true "
        "thigh still rising in the sit-down's interval), where no constraint of this phase describes the truth; "
        "and within the part the fit was given: up to a sit-down's trimmed turn, from a rise's trimmed lead.", "",
        f"Scenarios failing a target: {len(failing)} of {len(summaries)}.",
        *(["", "`quasi_static` rise start: the synthetic trunk leans 0.45 s before the thigh moves and the thigh "
           "starts slowly, so the true trunk-flexion start (the body's event a rise starts at, as the detected "
           "one does) is about 1.0 s before seat-off: the 0.5-s lead target cannot hold for this strategy while "
           "the rise is bounded by the body's events."] if "quasi_static" in summaries else []),
        *(["", "Sit-downs cut at the generator's turn after seat-on (`imupipe.motion.trim`), phases cut / "
           "phases given to the generator: " + ", ".join(f"`{k}` {v['trimmed'][0]}/{v['trimmed'][1]}"
                                                          for k, v in summaries.items() if v["trimmed"][0])]
          if any(v["trimmed"][0] for v in summaries.values()) else []),
        *(["", "Rises used from the generator's onset after a seated lean (the joints moving while the thigh "
           "rests on the seat, before seat-off: `imupipe.motion.lead`; the VHC scored from the onset, the phase "
           "and its events unchanged), phases cut / phases given to the generator: "
           + ", ".join(f"`{k}` {v['lead_trimmed'][0]}/{v['lead_trimmed'][1]}"
                       for k, v in summaries.items() if v["lead_trimmed"][0])]
          if any(v["lead_trimmed"][0] for v in summaries.values()) else []),
        *(["", "First refusal per scenario:", *refusals] if refusals else []),
    ]  # fmt: skip


def _issue12_only(
    args: argparse.Namespace, rows: dict[str, Any], summaries: dict[str, dict[str, Any]], t_start: float
) -> dict[str, Any]:
    lines = ["# Issue 12 scenarios on the library chain (`benchmarks/bench_accuracy.py --only-issue12`)", "",
             *_issue12_section(summaries), "", f"Total run time {time.perf_counter() - t_start:.0f} s."]  # fmt: skip
    print("\n".join(lines))
    if args.markdown is not None:
        args.markdown.write_text("\n".join(lines) + "\n")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1, default=float))
    return {"issue12": summaries, "rows": rows}


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
