"""Accuracy targets of issues 3 and 4 on the whole library chain, on seeds no other test or tuning used.

Chain (``benchmarks/bench_accuracy.py``, which prints the full figures over seeds 101-108): synthetic trial ->
MT Manager exports on disk -> read_trial -> fuse_trial -> compute_angles -> detect_phases ->
choose_generator("auto") -> fit_vhc, scored against the trial's own ``truth/angles.csv`` and ``truth.json``.

Targets met and asserted as written: segment <= 1.0 deg and joint <= 1.5 deg RMS; every transition found with
start and end within 0.2 s; the true generator chosen; real pair vs XKF3hm <= 0.5 / 2.0 deg; 8 real rises.

Target NOT met with the default realistic config: the fitted constraints along the true motion within 1.0 deg
RMS in every phase (worst 1.9 deg over seeds 101-108, about half of the phases above 1 deg). The cause is the
synthetic skin-motion artefact (``artefact_rotation_rad`` = 0.03 rad peak per sensor, only during the
transitions): a sensor-versus-segment rotation that no orientation filter can observe (nor, for a generic time
course, the accelerometers: ``benchmarks/ARTEFACT.md``), so the angles are 1-2 deg
off exactly in the phases the constraints are fitted to, and the constraint error equals that input error. The
tests below pin this down instead of relaxing the target: (a) with the artefact switched off, everything else
realistic, the 1.0 deg target holds in every phase; (b) with it on, the constraint error per phase tracks the
angle error of the same phase (the fit neither adds to it nor hides it).
"""

from __future__ import annotations

import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from _benchmarks import load_benchmark

from imupipe.motion.activity import PhaseParams, refine_edges, runs_of, velocity_noise
from imupipe.synth import SynthConfig, default_sensors

bench = load_benchmark("bench_accuracy")

SEEDS = (201, 202)  # used nowhere else (benchmark: 101-108; other tests: 0-11)
CONFIGS = {
    "default": SynthConfig(),
    "no_artefact_rotation": SynthConfig(artefact_rotation_rad=0.0),
    "generator_knee": SynthConfig(generator="knee"),
    "shank_only": SynthConfig(sensors=default_sensors(("shank",))),
    "6axis": SynthConfig(),
}
FUSION = {"6axis": bench.FusionParams(mode="6axis")}


@cache
def chain(config: str, seed: int) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as d:
        return bench.run_chain(
            CONFIGS[config].with_(seed=seed), FUSION.get(config, bench.FusionParams()), Path(d)
        )


@pytest.mark.parametrize("seed", SEEDS)
def test_angle_targets_on_untuned_seeds(seed: int) -> None:
    r = chain("default", seed)
    assert len(r["segment_rms_deg"]) == 4 and len(r["joint_rms_deg"]) == 4
    for name, rms in r["segment_rms_deg"].items():
        assert rms <= 1.0, (name, rms)
    for name, rms in r["joint_rms_deg"].items():
        assert rms <= 1.5, (name, rms)


@pytest.mark.parametrize(("config", "seed"), [("default", s) for s in SEEDS] + [("generator_knee", 203)])
def test_transitions_within_0_2_s_and_true_generator_chosen(config: str, seed: int) -> None:
    r = chain(config, seed)
    assert r["n_true"] == 6 and r["n_missed"] == 0 and r["n_found"] == r["n_true"]
    assert max(r["start_err_s"]) <= 0.2 and max(r["end_err_s"]) <= 0.2, (r["start_err_s"], r["end_err_s"])
    assert r["generator"] == r["true_generator"]


def test_six_axis_angle_targets() -> None:
    """6-axis fusion (no magnetometer): the sagittal angles do not need the heading, the arm included (its
    calibration sign comes from its rate correlating with the trunk's, not from the mutually arbitrary 6-axis
    headings; 0.59 deg worst over benchmark seeds 101-108)."""
    r = chain("6axis", 201)
    assert len(r["segment_rms_deg"]) == 4 and max(r["segment_rms_deg"].values()) <= 1.0, r["segment_rms_deg"]
    assert max(r["joint_rms_deg"].values()) <= 1.5, r["joint_rms_deg"]
    assert r["n_missed"] == 0 and r["max_edge_err_s"] <= 0.2


def test_single_shank_phases_and_honest_refusal() -> None:
    """A lone shank sensor: every transition within 0.2 s; ``auto`` refuses a generator because the true shank
    reverses by 3-5 deg in every transition (motion, not noise) and the true generator is not measured."""
    r = chain("shank_only", 202)
    assert r["n_missed"] == 0 and r["n_found"] == r["n_true"] == 6 and r["max_edge_err_s"] <= 0.2
    assert r["generator"] == "refused" and "shank reverses" in r["refusal"], r.get("refusal")


@pytest.mark.parametrize("seed", SEEDS)
def test_constraint_target_met_without_the_skin_artefact(seed: int) -> None:
    """Everything realistic but the artefact: the fitted VHC along the true motion is within 1.0 deg RMS in every
    phase (target of issue 4)."""
    r = chain("no_artefact_rotation", seed)
    assert len(r["vhc_rms_deg_per_phase"]) == 6
    assert max(r["vhc_rms_deg_per_phase"]) <= 1.0, r["vhc_rms_deg_per_phase"]


@pytest.mark.parametrize("seed", SEEDS)
def test_constraint_error_with_the_artefact_is_the_angle_error(seed: int) -> None:
    """With the artefact the 1.0 deg target is not met in every phase; the error is the angles' own error in
    that phase (ratio 0.4-1.4 over seeds 101-108), not the fit's: where the angles are within 1 deg, so is the
    constraint."""
    r = chain("default", seed)
    vhc, ang = np.array(r["vhc_rms_deg_per_phase"]), np.array(r["angle_rms_deg_per_phase"])
    assert vhc.size == ang.size == 6
    assert np.all(vhc <= np.maximum(1.0, 1.5 * ang)), (vhc, ang)
    assert np.median(vhc / ang) > 0.5  # and it does not hide the angle error either
    assert np.all(ang >= 0.3)  # the artefact puts every transition's worst coordinate above the clean floor


@pytest.mark.parametrize("seed", SEEDS)
def test_vhc_adds_at_most_0_3_deg_to_its_input_relation(seed: int) -> None:
    """Issue 12 target on the fit's footing: per phase and coordinate, the fit along the true motion misses the
    truth by at most 0.3 deg more than the measured pairs miss the true relation (imupipe.vhc.relation). The
    old input figure (q_meas - q_true) also holds the generator's own error carried by the slope: nonzero here,
    the reason the old column over-states the excess."""
    r = chain("default", seed)
    phases = r["vhc_coordinates_deg_per_phase"]
    assert len(phases) == len(r["vhc_excess_relation_deg_per_phase"]) == 6
    assert max(r["vhc_excess_relation_deg_per_phase"]) <= 0.3, r["vhc_excess_relation_deg_per_phase"]
    assert max(c["propagated"] for ph in phases for c in ph.values()) > 0.1
    for ph in phases:  # every fitted coordinate but the generator, each on most of its true phase
        assert set(ph) == {"ankle", "knee", "hip", "shoulder", "shank", "trunk", "arm"}
        assert all(c["fit_share"] > 0.8 and c["n_relation"] > 50 for c in ph.values()), ph


def test_edge_refinement_stops_at_correlated_rest_noise() -> None:
    """Regression (imupipe/motion/activity.py, refine_edges): smoothed velocities are correlated, so the rest
    threshold is the noise of the averaged speed itself; crediting sigma / sqrt(window) let the edges creep up to
    0.18 s into the rest on slow drift here (0.24 s on the synthetic chain), now < 0.1 s."""
    dt_s, n = 0.01, 600
    t = np.arange(n) * dt_s
    x = np.clip((t - 2.0) / 2.0, 0.0, 1.0)
    true_qd = 15.0 * x**2 * (1 - x) ** 2  # minimum-jerk rate over 2..4 s, 1 rad in total
    p = PhaseParams()
    errors = []
    for seed in range(5):
        rng = np.random.default_rng(seed)
        wander = np.convolve(rng.standard_normal(n + 60), np.ones(60) / 60, mode="valid")[:n]
        qd = true_qd + 0.002 * wander / np.std(wander)  # slow drift, like a smoothed fused angle's rate
        sigma = velocity_noise(qd, p.max_velocity_noise_rad_s)
        labels = np.where(np.abs(qd) > max(p.low_k * sigma, p.low_floor_rad_s), 1, 0)  # late threshold edges
        refined = refine_edges(labels, {"thigh": qd}, {"thigh": sigma}, dt_s, p)
        (_, s, e) = next(run for run in runs_of(refined) if run[0] == 1)
        errors += [abs(t[s] - 2.0), abs(t[e] - 4.0)]
    assert max(errors) < 0.1, errors


def test_real_pair_agreement_and_tibia_rises() -> None:
    pair = bench.real_pair_agreement()
    assert pair["shank"] <= 0.5 and pair["thigh"] <= 2.0, pair
    tibia = bench.real_tibia_phases()
    assert tibia["dropped"] == 68 and tibia["rises"] == 8 and tibia["sits"] == 8, tibia
