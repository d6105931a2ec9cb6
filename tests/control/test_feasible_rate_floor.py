"""The feasible motion's rate floor (control.feasible_min_rate_floor_rad_s) and the controller's authority over the
timing: the authority over ``I`` is ``b1 = 2 thetad g_v / alpha`` (eq. 4.64), proportional to the motion's rate
at each point of the path, so a slow crawl is weakly held; on the slow rise of `imupipe synth --preset
quasi_static --seed 201` (every default but [input]) a floor of only a quarter of the recorded mean rate leaves
the orbit from +0.02 rad on every joint; the default floor (control.feasible_min_rate_floor_rad_s, capped at half
the mean) converges at physical torques."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np
import pytest
from dynamics_cases import human_thigh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from imupipe.config import Config
from imupipe.control.constraint_choice import (
    DEFAULT_MIN_RATE_FLOOR_RAD_S,
    FLOOR_MAX_MEAN_FRACTION,
    FeasibleSettings,
    feasible_min_rate,
    feasible_q_weights,
)
from imupipe.control.feasible import FeasibleVhcProblem
from imupipe.dynamics.orbit import integrate_orbit
from imupipe.dynamics.transverse import transverse_linearisation
from imupipe.dynamics.urdf import build_human4
from imupipe.errors import ImupipeError
from imupipe.pipeline.control_chain import synthesise
from imupipe.pipeline.params import select_params
from imupipe.simulation.closed_loop import SimulationOptions, simulate_closed_loop


def _first_rise(orbit):
    """The orbit's samples from its start until theta first turns (theta increasing, thetad > 0)."""
    turn = int(np.argmax(orbit.thetadot <= 0.0)) or len(orbit.thetadot)
    return orbit.t_s[:turn], orbit.theta[:turn]


def test_the_authority_over_the_timing_is_proportional_to_the_rate_along_the_same_path():
    """The same path (human4, thigh generator) traversed from the same theta at two rates: at every matched
    theta, the I-row of B (from Pinocchio's RNEA derivatives, eq. 4.64) is in the ratio of the two orbits' own
    integrated rates, so the slower traversal has proportionally less authority over its timing."""
    case = human_thigh()
    theta0 = case.orbit.theta0
    slow = integrate_orbit(case.reduced, theta0, 0.03, t_max_s=20.0)
    fast = integrate_orbit(case.reduced, theta0, 0.06, t_max_s=20.0)
    sys_slow = transverse_linearisation(case.model, case.vhc, slow)
    sys_fast = transverse_linearisation(case.model, case.vhc, fast)
    t_slow, th_slow = _first_rise(slow)
    t_fast, th_fast = _first_rise(fast)
    top = min(th_slow[-1], th_fast[-1])
    ratios = []
    for t in t_slow[1 : len(t_slow) // 2 : 5]:
        th, thd_s, _ = slow.state(float(t))
        if th >= top:
            continue
        j = int(np.searchsorted(th_fast, th))
        t_f = brentq(lambda u, th=th: fast.state(u)[0] - th, t_fast[j - 1], t_fast[j], xtol=1e-14)
        _, thd_f, _ = fast.state(t_f)
        b_s, b_f = sys_slow.B(float(t))[0], sys_fast.B(t_f)[0]
        np.testing.assert_allclose(b_f, b_s * thd_f / thd_s, rtol=1e-6, atol=1e-12)
        ratios.append(thd_f / thd_s)
    assert len(ratios) >= 5
    assert min(ratios) > 1.2  # the two traversals do differ in rate at every checked theta


#: The feasible problem of `imupipe run` on `imupipe synth --preset quasi_static --seed 201` (control.json
#: feasible_constraint: the fitted path, its range, the recorded rates; every default but [input]).
QUASI_STATIC_POLYS = {
    "ankle": [-0.0013500840877956888, -0.3640228779467598, 0.19455263986478188, 0.20884891144937948],
    "hip": [-0.0028800486470232367, -2.267161797971033, 0.3612605830195954, 0.7301975012466299],
    "shoulder": [0.006804301332782217, 0.7490854880798924, -0.04953123945192095, -0.29052135833141085],
}
QUASI_STATIC = {
    "theta_start": -1.4823994951095165,
    "theta_end": 0.00040763123689305664,
    "generator_weights": {"ankle": 1.0, "knee": 1.0},
    "max_rate_rad_s": 0.9266408548190752,
}
QUASI_STATIC_MEAN_RATE_RAD_S = 0.4850687725932744
QUASI_STATIC_DURATION_S = 2.9633333333333334


@cache
def _defaults() -> FeasibleSettings:
    return select_params(Config().control, FeasibleSettings, "feasible_")


def _settings(**changes):
    return replace(_defaults(), **changes)


def _slow_rise(feasible):
    model = build_human4(1.75, 75.0)
    min_rate, _ = feasible_min_rate(feasible, QUASI_STATIC_MEAN_RATE_RAD_S)
    problem = FeasibleVhcProblem(model, "thigh", QUASI_STATIC_POLYS, min_rate_rad_s=min_rate, **QUASI_STATIC)
    result = problem.solve()
    art = synthesise(
        model,
        problem.generator,
        result.polynomials,
        theta0=problem.theta_start,
        thetadot0=float(result.thetadot[0]),
        theta_end=problem.theta_end,
        q_weights=list(feasible_q_weights(feasible, model.n)),
        r_weights=[],
        torque_limit_nm=None,
        table_points=Config().control.n_grid,
        generator_weights=problem.generator_weights,
    )
    opts = SimulationOptions(mode="sampled", periods=10, initial_offset=(0.02,) * model.n + (0.0,) * model.n)
    try:
        doc = simulate_closed_loop(art.controller, opts).to_json()
    except ImupipeError as err:  # the loop left the orbit or the controller's domain
        doc = {"diverged": str(err)}
    return min_rate, result, doc


def test_the_floor_lifts_a_slow_persons_fraction_and_leaves_a_fast_one():
    s = _settings()
    assert s.min_rate_floor_rad_s == DEFAULT_MIN_RATE_FLOOR_RAD_S == 0.25 and s.min_rate_fraction == 0.25
    fast, why = feasible_min_rate(s, 1.57)  # 5xSTS: a quarter of the mean is above the floor
    assert fast == pytest.approx(0.25 * 1.57) and why.startswith("control.feasible_min_rate_fraction")
    normal, why = feasible_min_rate(s, 0.673)  # standard: 0.168 -> the floor
    assert normal == 0.25 and "floor" in why
    slow, why = feasible_min_rate(s, 0.444)  # tall_slow: the floor capped at half the mean
    assert slow == pytest.approx(FLOOR_MAX_MEAN_FRACTION * 0.444) and "capped" in why
    assert feasible_min_rate(_settings(min_rate_floor_rad_s=0.0), 0.444)[0] == pytest.approx(0.111)
    assert feasible_min_rate(_settings(min_rate_rad_s=0.05), 0.444) == (
        0.05,
        "control.feasible_min_rate_rad_s",
    )
    for bad in (float("nan"), 0.0, -1.0):  # no recorded motion: 0, which feasible_constraint refuses
        assert feasible_min_rate(s, bad)[0] == 0.0


@settings(max_examples=200, deadline=None)
@given(
    mean=st.floats(1e-3, 10.0),
    fraction=st.floats(1e-3, 0.99),
    floor=st.floats(0.0, 2.0),
)
def test_the_rate_is_between_the_fraction_and_the_capped_floor(mean, fraction, floor):
    rate, _ = feasible_min_rate(_settings(min_rate_fraction=fraction, min_rate_floor_rad_s=floor), mean)
    assert rate >= fraction * mean * (1 - 1e-12)
    assert rate >= min(floor, FLOOR_MAX_MEAN_FRACTION * mean) * (1 - 1e-12)
    assert rate <= max(fraction, FLOOR_MAX_MEAN_FRACTION) * mean * (1 + 1e-12)


def test_on_a_slow_rise_the_floor_turns_a_divergent_loop_into_a_converging_one():
    """quasi_static, seed 201: without the floor (a quarter of the recorded mean rate, 0.121 rad/s) the feasible
    motion lasts ~1.3 x the person's rise and the loop from +0.02 rad does not converge (it runs ahead and leaves
    the controller's domain); with the default floor (0.243 rad/s: half the mean) it converges, |x_perp| under a
    tenth of its start at the arrival, the knee below 400 N m."""
    rate, quarter, doc_quarter = _slow_rise(_settings(min_rate_floor_rad_s=0.0))
    assert rate == pytest.approx(0.25 * QUASI_STATIC_MEAN_RATE_RAD_S)
    assert quarter.duration_s > 1.2 * QUASI_STATIC_DURATION_S
    assert "diverged" in doc_quarter or (
        doc_quarter["transverse_norm_at_arrival"] >= doc_quarter["transverse_norm_initial"]
    )
    rate, default, doc = _slow_rise(_settings())
    assert rate == pytest.approx(0.5 * QUASI_STATIC_MEAN_RATE_RAD_S)
    assert default.duration_s < 1.1 * QUASI_STATIC_DURATION_S
    assert "diverged" not in doc, doc.get("diverged")
    assert doc["arrived"]
    assert doc["transverse_norm_at_arrival"] < 0.1 * doc["transverse_norm_initial"]
    assert doc["peak_torque_nm"]["knee"] < 400.0
