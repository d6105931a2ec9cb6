"""Sit-downs that overshoot: the motion generator's monotone core, cut at its turn after seat-on
(:mod:`imupipe.motion.trim`), against the true motion of ``imupipe.synth`` and on hand-made phases (properties).

The true turn of a synthetic overshoot is where the TRUE thigh angle is lowest in the sit-down (the landing bump of
``imupipe.synth.strategies`` pushes it past its seated angle, then it settles back); the trim is found on the
measured angles (``synth_cases.measured``: offsets, drift, 0.3 deg noise) without the truth.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hand_phases import SIGMA, HandPhase, chosen
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from synth_cases import measured, run_motion_stage, true_case

from imupipe.errors import MotionGeneratorError
from imupipe.motion.generator import GeneratorParams, choose_generator
from imupipe.motion.phases import Phase, detect_phases
from imupipe.motion.trim import landing_s
from imupipe.vhc.fit import fit_vhc

#: The measured turn against the true one [s]: the thigh is flat at its turn (the landing bump's curvature,
#: 0.04 rad over its ~1.1 s support: ~0.75 rad/s^2), so 1 sigma of angle error (0.3 deg white, 0.5 deg drift)
#: moves the lowest sample by sqrt(2 sigma / 0.75) ~ 0.1-0.15 s.
TURN_TOL_S = 0.2


@pytest.mark.parametrize(
    ("name", "seed"),
    [("overshoot", 101), ("overshoot_seated", 102), ("5xSTS_arms_crossed_6axis_128hz_overshoot", 103)],
)
def test_overshooting_sit_downs_are_cut_at_the_true_turn(name, seed):
    """Refused before (every coordinate reverses in some sit-down): now the thigh, each overshooting sit-down
    used up to its turn. The trim starts within TURN_TOL_S of the true turn and after seat-on, its size is the
    true overshoot within the noise, it runs to the phase's end, and the VHC fit sees the core only."""
    case, q, qd, std, found, choice = chosen(name, seed)
    t = case.time_s
    with pytest.raises(MotionGeneratorError, match="combination reverses|thigh reverses"):
        # the whole phases: nothing monotone, the combination neither (what the benchmark refused before)
        choose_generator(t, q, std, [_bare(p) for p in found.transitions], generator="thigh")
    assert choice.name == "thigh" and choice.weights == {"ankle": 1.0, "knee": 1.0}
    cut = [(ph, g) for ph, g in zip(found.transitions, choice.phases, strict=True) if g.trimmed is not None]
    sits = found.of_kind("stand_to_sit")
    assert len(cut) >= len(sits) - 1 and all(ph.kind == "stand_to_sit" for ph, _ in cut)
    for ph, g in cut:
        tr = g.trimmed
        sl = slice(ph.start_index, ph.end_index + 1)
        true_thigh = case.q["thigh"][sl]
        turn = int(np.argmin(true_thigh))
        assert abs(tr.start_s - t[sl][turn]) <= TURN_TOL_S, (tr, t[sl][turn])
        true_size = float(np.max(true_thigh[turn:]) - true_thigh[turn])  # thigh falls in a sit-down
        assert abs(tr.size_rad - true_size) <= 6 * SIGMA, (tr.size_rad, true_size)
        assert tr.size_rad >= GeneratorParams().reversal_k * tr.noise_rad
        assert tr.start_s >= tr.landing_s == ph.landing_s == ph.extra["seat_on_s"]
        assert tr.end_s == ph.end_s and tr.end_index == ph.end_index
        assert g.start_index == ph.start_index and g.end_index == tr.start_index < ph.end_index
        assert g.theta.theta_rad.size == g.end_index - g.start_index + 1
        assert np.all(np.diff(g.theta.theta_rad) <= 0) and g.scores["thigh"].monotonic
    for ph, g in zip(found.transitions, choice.phases, strict=True):
        if g.trimmed is None:
            assert (g.start_index, g.end_index) == (ph.start_index, ph.end_index)
    vhc = fit_vhc(t, q, qd, choice)  # the constraint is fitted on the cores
    for fit, g in zip(vhc.phases, choice.phases, strict=True):
        assert fit.diagnostics["end_s"] == pytest.approx(t[g.end_index])
    doc = choice.to_json()
    json.dumps(doc, allow_nan=False)
    trims = [p["trimmed"] for p in doc["phases"]]
    assert sum(x is not None for x in trims) == len(cut)
    annotated = found.to_json(generator_trims=choice.phase_trims())["phases"]
    assert [p.get("generator_trimmed") for p in annotated] == trims
    assert found.to_json()["phases"] == [
        {k: v for k, v in p.items() if k != "generator_trimmed"} for p in annotated
    ]


def _bare(ph: Phase) -> HandPhase:
    return HandPhase(ph.kind, ph.start_index, ph.end_index)


def test_a_reversal_in_the_middle_is_refused_with_its_numbers():
    """An 8-deg dip of the thigh (0.03 s wide: faster than the sit-down) mid-way through an overshooting sit-down,
    before seat-on: the core up to the turn still holds it, so the thigh is refused, the message naming the phase
    and the reversal's size (the dip less the sit-down's own progress meanwhile)."""
    case, q, qd, std, found, _ = chosen("overshoot", 104)
    t = case.time_s
    k, ph = next((i, p) for i, p in enumerate(found.transitions) if p.kind == "stand_to_sit")
    mid = 0.5 * (ph.start_s + ph.landing_s)
    dip = np.radians(8.0) * np.exp(-0.5 * ((t - mid) / 0.03) ** 2)
    bad = {**q, "thigh": q["thigh"] + dip}  # the thigh falls in a sit-down: the dip goes back up
    with pytest.raises(MotionGeneratorError) as err:
        choose_generator(t, bad, std, found.transitions, generator="thigh")
    msg = str(err.value)
    assert "\n" not in msg and f"in stand_to_sit #{k}" in msg, msg
    size = float(msg.split("thigh reverses ")[1].split(" rad")[0])
    assert np.radians(2.0) < size < np.radians(8.0)


def test_a_tail_that_turns_before_seat_on_is_not_trimmed():
    """The shank turns back well before seat-on in every sit-down (its path goes 0 -> 0.38 -> 0.30 rad, the
    landing adds 0.03): not an overshoot of the landing, so it is refused as before, not cut."""
    case, q, qd, std, found, _ = chosen("overshoot", 105)
    with pytest.raises(MotionGeneratorError, match="shank reverses"):
        choose_generator(case.time_s, q, std, found.transitions, generator="shank")


def test_landing_is_the_sit_down_seat_on_only():
    def phase(kind: str, seat_on: Any) -> Phase:
        return Phase(kind, 0.0, 1.0, 0, 10, 1.0, {"seat_on_s": seat_on, "seat_off_s": 0.5})

    assert phase("stand_to_sit", 0.7).landing_s == 0.7 == landing_s(phase("stand_to_sit", 0.7))
    assert phase("stand_to_sit", None).landing_s is None and phase("sit_to_stand", 0.7).landing_s is None
    assert landing_s(HandPhase("stand_to_sit", 0, 10)) is None
    assert landing_s(HandPhase("stand_to_sit", 0, 10, float("nan"))) is None


def _ramp(n: int, total: float) -> np.ndarray:
    """A minimum-jerk ramp 0 -> total over n samples."""
    s = np.linspace(0.0, 1.0, n)
    return total * s**3 * (10 - 15 * s + 6 * s**2)


def _trial(x_phase: np.ndarray, rest: int, rate_hz: float = 100.0) -> tuple[np.ndarray, np.ndarray, int, int]:
    """The phase's samples between two rests of ``rest`` samples: (time, x, phase start, phase end)."""
    x = np.concatenate([np.full(rest, x_phase[0]), x_phase, np.full(rest, x_phase[-1])])
    return np.arange(x.size) / rate_hz, x, rest, rest + x_phase.size - 1


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(80, 300),
    total=st.floats(-1.6, -0.4),
    landing_frac=st.floats(0.05, 0.95),
    seed=st.integers(0, 10_000),
)
def test_a_monotone_phase_is_never_trimmed(n, total, landing_frac, seed):
    """A monotone sit-down plus noise within its stated 1-sigma: used whole, whatever its landing."""
    rng = np.random.default_rng(seed)
    sd = 0.005
    t, x, a, b = _trial(_ramp(n, total), 30)
    x = x + rng.standard_normal(x.size) * sd * 0.5
    ph = HandPhase("stand_to_sit", a, b, float(t[a + int(landing_frac * (b - a))]))
    g = choose_generator(t, {"x": x}, {"x": np.full(x.size, sd)}, [ph], generator="x").phases[0]
    assert g.trimmed is None and (g.start_index, g.end_index) == (a, b)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(100, 300),
    total=st.floats(-1.6, -0.4),
    over=st.floats(0.0, 0.15),
    settle=st.integers(10, 60),
    landing_frac=st.floats(0.3, 1.0),
    seed=st.integers(0, 10_000),
)
def test_the_trimmed_core_is_monotone_within_the_noise(n, total, over, settle, landing_frac, seed):
    """A sit-down that goes ``over`` rad past its end and settles back over ``settle`` samples, noisy: either it
    is used whole (the overshoot within the noise, or its turn before the landing: then refused) or it is cut at
    its turn, after the landing, the core free of any reversal beyond k sigma (computed here from the running
    extreme) and the cut reversal beyond it."""
    rng = np.random.default_rng(seed)
    sd, k = 0.005, GeneratorParams().reversal_k
    path = _ramp(n, total - over)
    back = np.linspace(0.0, 1.0, settle)
    x_phase = np.concatenate([path, path[-1] + over * (3 * back**2 - 2 * back**3)])
    t, x, a, b = _trial(x_phase, 30)
    x = x + rng.standard_normal(x.size) * sd * 0.5
    land = float(t[a + int(landing_frac * (n - 1))])
    ph = HandPhase("stand_to_sit", a, b, land)
    std = {"x": np.full(x.size, sd)}
    try:
        g = choose_generator(t, {"x": x}, std, [ph], generator="x").phases[0]
    except (
        MotionGeneratorError
    ) as err:  # only a reversal beyond the noise is refused, one that may not be cut
        assert "x reverses" in str(err)
        assert over > k * sd * np.sqrt(2.0) * 0.5
        return
    tr = g.trimmed
    if tr is None:
        assert (g.start_index, g.end_index) == (a, b)
        return
    assert tr.start_s >= land and tr.end_index == b and g.end_index == tr.start_index
    assert tr.size_rad >= k * tr.noise_rad
    core = -x[a : g.end_index + 1]  # falling phase: the core as a rising signal
    drawdown = np.maximum.accumulate(core) - core
    assert drawdown.max() < k * np.sqrt(2.0) * sd
    assert np.all(np.diff(g.theta.theta_rad) <= 0)


def test_the_motion_stage_writes_the_trims(tmp_path: Path):
    """The stage: generator.json per phase ``trimmed``, phases.json ``generator_trimmed`` on the same
    transitions, the summary's ``generator_trimmed`` (phase index, kind, interval, size, coordinate)."""
    result, gen, phases = run_motion_stage("overshoot", 106, tmp_path)
    assert gen["generator"] == "thigh"
    trims = [p["trimmed"] for p in gen["phases"]]
    assert any(trims) and [p.get("generator_trimmed") for p in phases] == trims
    summary = result.summary.to_json()["generator_trimmed"]
    assert [s["phase"] for s in summary] == [i for i, x in enumerate(trims) if x is not None]
    for s in summary:
        assert s["kind"] == "stand_to_sit" and s["coordinate"] == "thigh" and s["size_rad"] > 0
        assert s["start_s"] < s["end_s"] == phases[s["phase"]]["end_s"]


def test_packet_loss_gaps_keep_the_cut_at_the_turn():
    """NaN runs of 1-4 samples over ~3 % of the record (dropped packets): the same cuts within the tolerance, the
    core's theta NaN exactly where the thigh is and monotone elsewhere."""
    seed = 107
    case = true_case("overshoot", seed)
    q, qd = measured(case, seed, gap_fraction=0.03)
    t = case.time_s
    found = detect_phases(t, q, qd)
    std = {k: np.full(t.size, SIGMA * np.sqrt(2.0)) for k in q}
    choice = choose_generator(t, q, std, found.transitions)
    assert choice.name == "thigh" and any(g.trimmed for g in choice.phases)
    for ph, g in zip(found.transitions, choice.phases, strict=True):
        th = g.theta.theta_rad
        assert np.array_equal(np.isnan(th), np.isnan(q["thigh"][g.start_index : g.end_index + 1]))
        assert np.all(np.diff(th[np.isfinite(th)]) * (1 if g.theta.increasing else -1) >= 0)
        if g.trimmed is not None:
            sl = slice(ph.start_index, ph.end_index + 1)
            turn = t[sl][int(np.argmin(case.q["thigh"][sl]))]
            assert abs(g.trimmed.start_s - turn) <= TURN_TOL_S and np.isfinite(q["thigh"][g.end_index])
