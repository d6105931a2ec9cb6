"""A rise's seated lead: the joints move while the motion generator rests on the seat (:mod:`imupipe.motion.lead`),
against the true motion of ``imupipe.synth`` (``quasi_static``: the trunk leans ``trunk_lead_s`` before the thigh
moves) and on hand-made phases (properties).

The true onset is where the TRUE thigh rate first exceeds the rest threshold (``low_floor_rad_s``) in the rise; the
lead is found on the measured angles (``synth_cases.measured``: offsets, drift, 0.3 deg noise) without the truth.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hand_phases import SIGMA, HandPhase, chosen
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from real_tibia import tibia_inclination
from synth_cases import measured, run_motion_stage, true_case

from imupipe.motion.generator import GeneratorParams, choose_generator
from imupipe.motion.lead import LeadParams, leading_stall, seat_off_s
from imupipe.motion.phases import Phase, detect_phases
from imupipe.synth.strategies import RISE_STYLES
from imupipe.vhc.fit import fit_vhc

P = GeneratorParams()
LIMITS = LeadParams(P.low_floor_rad_s, P.min_rest_s, P.reversal_k, P.default_std_rad, P.velocity_window_s)
#: Rate noise of the 0.2-s local quadratic fit on the thigh's 0.3-deg white noise at 100 Hz [rad/s]:
#: sigma sqrt(12 / (N (N^2 - 1))) / dt with N = 21 samples, plus the drift's slope (0.5 deg over ~2 s).
RATE_NOISE = SIGMA * np.sqrt(12.0 / (21 * (21**2 - 1))) / 0.01 + np.radians(0.5) / 2.0


@pytest.mark.parametrize("seed", [101, 102, 103])
def test_a_quasi_static_rise_is_used_from_the_thighs_true_onset(seed):
    """Every quasi-static rise has a lead from the rise's start to the thigh's onset: within the rate noise's time
    shift of the true onset (the noise over the thigh's true acceleration there), before the detected and the true
    seat-off; the true thigh moves less than its noise over the lead while the true hip leans by the synthetic
    trunk lead (the measured figure within 4 sigma of it); the generator, its monotone theta and the VHC fit use the
    core from the onset; the phase, its boundaries and its events stay the body's; the sit-downs are untouched."""
    case, q, qd, std, found, choice = chosen("quasi_static", seed)
    t = case.time_s
    assert choice.name == "thigh"
    rises = 0
    for ph, g in zip(found.transitions, choice.phases, strict=True):
        if ph.kind == "stand_to_sit":
            assert g.trimmed is None or g.trimmed.part == "tail"
            continue
        rises += 1
        lead = g.trimmed
        assert lead is not None and lead.part == "lead" and lead.coordinate == "thigh"
        sl = slice(ph.start_index, ph.end_index + 1)
        true_rate = case.qd["thigh"][sl]
        i_true = int(np.argmax(true_rate > P.low_floor_rad_s))
        accel = float(np.gradient(true_rate, t[sl])[i_true])
        tol = 3.0 * RATE_NOISE / accel + 0.5 * P.velocity_window_s
        assert abs(lead.end_s - t[sl][i_true]) <= tol, (lead, t[sl][i_true], tol)
        true_so = min((r["seat_off_s"] for r in case.repetitions), key=lambda s: abs(s - lead.end_s))
        assert lead.end_s <= lead.seat_off_s == ph.extra["seat_off_s"] and lead.end_s < true_so
        assert (lead.start_index, lead.start_s) == (ph.start_index, ph.start_s)
        assert g.start_index == lead.end_index > ph.start_index and g.end_index == ph.end_index
        assert g.theta.theta_rad.size == g.end_index - g.start_index + 1
        core = slice(ph.start_index, lead.end_index + 1)
        assert np.ptp(case.q["thigh"][core]) < P.reversal_k * SIGMA * np.sqrt(2.0)
        assert abs(lead.size_rad) < P.reversal_k * lead.noise_rad
        true_moved = float(
            np.max(
                np.abs(case.q[lead.moved_coordinate][core] - case.q[lead.moved_coordinate][ph.start_index])
            )
        )
        assert abs(lead.moved_rad - true_moved) <= 4 * 2 * SIGMA, (lead.moved_rad, true_moved)
        assert (
            lead.moved_coordinate == "hip" and true_moved > 0.3 * RISE_STYLES["quasi_static"].trunk_lead_rad
        )
        # the phase still starts at the trunk's flexion start (the body's event, within the 0.2-s edge target of
        # the true one), well ahead of the lead's end
        true_start = min(
            (r["trunk_flexion_start_s"] for r in case.repetitions), key=lambda s: abs(s - ph.start_s)
        )
        assert ph.extra["trunk_flexion_start_s"] == pytest.approx(ph.start_s, abs=1e-3)
        assert abs(ph.start_s - true_start) <= 0.2 and ph.start_s < lead.end_s - P.min_rest_s
    assert rises >= 3
    vhc = fit_vhc(t, q, qd, choice)
    for fit, g in zip(vhc.phases, choice.phases, strict=True):
        assert fit.diagnostics["start_s"] == pytest.approx(t[g.start_index])
        assert fit.diagnostics["end_s"] == pytest.approx(t[g.end_index])
    doc = choice.to_json()
    json.dumps(doc, allow_nan=False)
    annotated = found.to_json(generator_trims=choice.phase_trims())["phases"]
    leads = [
        p["generator_trimmed"] for p in annotated if p.get("generator_trimmed", {}).get("part") == "lead"
    ]
    assert len(leads) == rises and all(
        x["moved_coordinate"] == "hip" and x["seat_off_s"] > x["end_s"] for x in leads
    )
    assert [p["trimmed"] for p in doc["phases"]] == [p.get("generator_trimmed") for p in annotated]
    assert found.to_json()["phases"] == [
        {k: v for k, v in p.items() if k != "generator_trimmed"} for p in annotated
    ]


@pytest.mark.parametrize(
    ("name", "seed"),
    [("standard", 101), ("momentum", 102), ("5xSTS_arms_forward", 103), ("30s_chair_stand", 104),
     ("hands_on_thighs", 105)],
)  # fmt: skip
def test_rises_whose_thigh_moves_with_the_body_are_used_whole(name, seed):
    """The other rise strategies move the thigh with the trunk (the truth's q = Phi(theta) from the first movement,
    the arms swinging forward included): no lead, every phase used as detected."""
    case, q, qd, std, found, choice = chosen(name, seed)
    for ph, g in zip(found.transitions, choice.phases, strict=True):
        assert g.trimmed is None or g.trimmed.part == "tail"
        assert g.start_index == ph.start_index


def _record(theta_phase: np.ndarray, hip_phase: np.ndarray, rest: int = 50, rate_hz: float = 100.0):
    """The phase between two rests of ``rest`` samples: time, {thigh, hip, ankle}, std, phase start and end."""
    th = np.concatenate([np.full(rest, theta_phase[0]), theta_phase, np.full(rest, theta_phase[-1])])
    hip = np.concatenate([np.full(rest, hip_phase[0]), hip_phase, np.full(rest, hip_phase[-1])])
    t = np.arange(th.size) / rate_hz
    q = {"thigh": th, "hip": hip, "ankle": 0.1 * (th - th[0])}
    std = {k: np.full(t.size, SIGMA) for k in q}
    return t, q, std, rest, rest + theta_phase.size - 1


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(60, 300),
    speed=st.floats(2 * P.low_floor_rad_s, 2.0),
    hip_total=st.floats(-2.0, 2.0),
    hip_freq=st.floats(0.0, 3.0),
    seed=st.integers(0, 10_000),
)
def test_a_generator_moving_from_the_start_is_never_trimmed(n, speed, hip_total, hip_freq, seed):
    """Whatever the other joints do (a lean of any size and shape, noise), a generator that turns faster than the
    rest threshold from the rise's first sample has no lead."""
    rng = np.random.default_rng(seed)
    s = np.arange(n) / 100.0
    theta = -1.45 + speed * s + 0.002 * rng.standard_normal(n)
    hip = 1.6 + hip_total * np.sin(np.pi * hip_freq * s / s[-1]) + 0.003 * rng.standard_normal(n)
    t, q, std, a, b = _record(theta, hip)
    rise = HandPhase("sit_to_stand", a, b, seat_off_s=float(t[b]))
    assert leading_stall("thigh", t, q, std, rise, increasing=True, params=LIMITS) is None


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    still=st.integers(30, 150),
    n_move=st.integers(60, 200),
    speed=st.floats(0.3, 2.0),
    lean=st.floats(0.1, 0.4),
    seed=st.integers(0, 10_000),
)
def test_a_seated_lean_is_cut_at_the_generators_onset(still, n_move, speed, lean, seed):
    """The thigh rests ``still`` samples (>= min_rest_s plus the rates' window) while the hip leans by ``lean``,
    then turns at ``speed``: the lead runs from the rise's start to the kink within half the rates' window (plus a
    sample), the hip is named with its lean up to the lead's end; with the seat-off before the kink, or unknown,
    or a sit-down, or no thigh sample, nothing is cut; the rise's first packets lost: the same lead."""
    rng = np.random.default_rng(seed)
    theta = -1.45 + np.concatenate([np.zeros(still), speed * np.arange(1, n_move + 1) / 100.0])
    theta = theta + 0.0005 * rng.standard_normal(theta.size)
    u = np.clip(np.arange(theta.size) / still, 0.0, 1.0)
    hip = 1.6 + lean * (3 * u**2 - 2 * u**3)
    t, q, std, a, b = _record(theta, hip)
    kink = float(t[a + still - 1])
    lead = leading_stall(
        "thigh",
        t,
        q,
        std,
        HandPhase("sit_to_stand", a, b, seat_off_s=float(t[b])),
        increasing=True,
        params=LIMITS,
    )
    assert lead is not None and lead.part == "lead" and lead.start_index == a
    assert abs(lead.end_s - kink) <= 0.5 * P.velocity_window_s + 0.01, (lead.end_s, kink)
    assert lead.moved_coordinate == "hip"  # the ankle follows theta (0.1 of it): within its noise in the lead
    assert lead.moved_rad == pytest.approx(np.max(np.abs(hip[: lead.end_index - a + 1] - hip[0])), abs=1e-12)
    gap = {**q, "thigh": q["thigh"].copy()}
    gap["thigh"][a + still + 10 : a + still + 13] = np.nan  # packet loss in the movement: the onset is kept
    again = leading_stall("thigh", t, gap, std, HandPhase("sit_to_stand", a, b, seat_off_s=float(t[b])), increasing=True,
                          params=LIMITS)  # fmt: skip
    assert again is not None and again.end_index == lead.end_index
    early = HandPhase("sit_to_stand", a, b, seat_off_s=kink - 0.3)
    assert leading_stall("thigh", t, q, std, early, increasing=True, params=LIMITS) is None
    for other in (
        HandPhase("sit_to_stand", a, b, seat_off_s=None),
        HandPhase("stand_to_sit", a, b, seat_off_s=float(t[b])),
    ):
        assert leading_stall("thigh", t, q, std, other, increasing=True, params=LIMITS) is None
    unknown = {**q, "thigh": np.full(t.size, np.nan)}  # no thigh sample at all: nothing to measure
    assert leading_stall("thigh", t, unknown, std, HandPhase("sit_to_stand", a, b, seat_off_s=float(t[b])), increasing=True,
                         params=LIMITS) is None  # fmt: skip
    lost = {**q, "thigh": q["thigh"].copy()}
    lost["thigh"][a : a + 2] = np.nan  # the rise's first packets lost: the start value is the first known one
    again = leading_stall("thigh", t, lost, std, HandPhase("sit_to_stand", a, b, seat_off_s=float(t[b])), increasing=True,
                          params=LIMITS)  # fmt: skip
    assert again is not None and again.end_index == lead.end_index


def test_a_still_body_on_a_resting_generator_is_not_a_lead():
    """The thigh rests, then rises; the hip only drifts within its noise meanwhile: nothing is cut."""
    theta = -1.45 + np.concatenate([np.zeros(100), 0.8 * np.arange(1, 151) / 100.0])
    hip = 1.6 + np.radians(0.1) * np.sin(np.arange(theta.size) / 7.0)
    t, q, std, a, b = _record(theta, hip)
    assert leading_stall("thigh", t, q, std, HandPhase("sit_to_stand", a, b, seat_off_s=float(t[b])), increasing=True,
                         params=LIMITS) is None  # fmt: skip


def test_seat_off_is_the_rises_only():
    def phase(kind: str, seat_off: float | None) -> Phase:
        return Phase(kind, 0.0, 1.0, 0, 10, 1.0, {"seat_off_s": seat_off, "seat_on_s": 0.5})

    assert phase("sit_to_stand", 0.4).seat_off_s == 0.4 == seat_off_s(phase("sit_to_stand", 0.4))
    assert phase("sit_to_stand", None).seat_off_s is None and phase("stand_to_sit", 0.4).seat_off_s is None
    assert seat_off_s(HandPhase("sit_to_stand", 0, 10)) is None
    assert seat_off_s(HandPhase("sit_to_stand", 0, 10, seat_off_s=float("nan"))) is None


def test_real_tibia_rises_have_no_lead():
    """The real tibia recording still gives its 8 rises; without a thigh there is no seat-off, so no lead."""
    t, incl, _ = tibia_inclination()
    result = detect_phases(t, {"shank": incl}, None)
    rises = result.of_kind("sit_to_stand")
    assert len(rises) == 8
    std = {"shank": np.full(t.size, SIGMA)}
    for p in rises:
        assert p.seat_off_s is None
        assert leading_stall("shank", t, {"shank": incl}, std, p, increasing=False, params=LIMITS) is None


def test_the_motion_stage_writes_the_leads(tmp_path: Path):
    """The stage: generator.json per rise ``trimmed`` with part ``lead``, phases.json ``generator_trimmed`` on
    the same transitions (their start and events unchanged), the summary's ``generator_trimmed``."""
    result, gen, phases = run_motion_stage("quasi_static", 104, tmp_path)
    trims = [p["trimmed"] for p in gen["phases"]]
    assert [p.get("generator_trimmed") for p in phases] == trims
    assert [x["part"] if x else None for x in trims] == [
        "lead" if p["kind"] == "sit_to_stand" else None for p in phases
    ]
    summary = result.summary.to_json()["generator_trimmed"]
    assert [s["phase"] for s in summary] == [i for i, x in enumerate(trims) if x is not None]
    for s in summary:
        p = phases[s["phase"]]
        assert s["kind"] == "sit_to_stand" and s["part"] == "lead" and s["coordinate"] == "thigh"
        assert s["start_s"] == p["start_s"] == p["trunk_flexion_start_s"] < s["end_s"] <= p["seat_off_s"]


def test_packet_loss_gaps_keep_the_lead():
    """NaN runs of 1-4 samples over ~3 % of the record (dropped packets): every quasi-static rise still has its
    lead, ending within the rates' half-window of the gap-free one."""
    seed = 105
    case = true_case("quasi_static", seed)
    t = case.time_s
    ends = []
    for gaps in (0.0, 0.03):
        q, qd = measured(case, seed, gap_fraction=gaps)
        found = detect_phases(t, q, qd)
        std = {k: np.full(t.size, SIGMA * np.sqrt(2.0)) for k in q}
        choice = choose_generator(t, q, std, found.transitions)
        ends.append(
            [g.trimmed.end_s for g in choice.phases if g.trimmed is not None and g.trimmed.part == "lead"]
        )
    assert len(ends[0]) == len(ends[1]) >= 3
    assert np.max(np.abs(np.subtract(ends[0], ends[1]))) <= 0.5 * P.velocity_window_s
