"""The loop's estimate of the body's mass scale (imupipe.simulation.mass_estimate) and the law scaled by it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from dynamics_cases import cart

from imupipe.control.synthesis import build_controller_problem, synthesise_controller
from imupipe.errors import ConfigError
from imupipe.pipeline.control_spec import synthesise_from_spec
from imupipe.simulation import ClosedLoopDiverged, SimulationOptions, scaled_plant, simulate_closed_loop
from imupipe.simulation.mass_estimate import (
    SCALE_RANGE,
    MassScaleEstimate,
    check_time_constant,
    regression_terms,
    update,
)
from imupipe.simulation.perturbed import simulate_perturbed
from imupipe.simulation.verdict import closed_loop_verdict

SPEC = Path(__file__).resolve().parents[2] / "configs" / "human4_rest_to_rest.toml"
OFFSET = (0.01, 0.01, 0.0, 0.0)  # cart +1 cm, pendulum +0.01 rad at the orbit's start


@pytest.fixture(scope="module")
def controller():
    """The cart-pendulum of seed 004 appendix C on its periodic orbit (Q = I, R = 1)."""
    return synthesise_controller(
        build_controller_problem(cart().system, [1.0, 1.0, 1.0], [1.0], table_points=201)
    )


@pytest.fixture(scope="module")
def human4():
    """configs/human4_rest_to_rest.toml: a finite motion of the four-joint human under the finite-horizon LQR."""
    return synthesise_from_spec(SPEC)[0]


def _states(controller, rng, count):
    n = controller.system.model.n
    orbit = controller.system.orbit
    for t in rng.uniform(0.0, orbit.period_s, count):
        th, thd, _ = orbit.state(float(t))
        q = controller.system.vhc.phi(th) + rng.normal(0.0, 0.05, n)
        qd = controller.system.vhc.phi(th, 1) * thd + rng.normal(0.0, 0.2, n)
        yield q, qd


@pytest.mark.parametrize("scale", [0.7, 1.25])
def test_a_scaled_body_answers_the_torque_with_ydd_equal_to_k_u_over_s_plus_r(controller, human4, scale):
    """Eq. (1) of mass_estimate in closed form: every mass x s gives ydd = K u / s + R with the model's K, R; the
    sample of eq. (2) on the exact accelerations is then 1/s to rounding, on the cart-pendulum and on human4."""
    rng = np.random.default_rng(7)
    for ctl in (controller, human4):
        model = ctl.system.model
        plant = scaled_plant(model, scale)
        for q, qd in _states(ctl, rng, 5):
            u = rng.normal(0.0, 30.0, model.n - 1)
            qdd = plant.forward_dynamics(q, qd, model.B @ u)
            k, r = ctl.pfl_terms(q, qd)
            np.testing.assert_allclose(
                ctl.offset_acceleration(q, qd, qdd), k @ u / scale + r, rtol=1e-9, atol=1e-9
            )
            # eq. (2) over a held sample of 1 ms of the scaled body (RK4, 10 steps): 1/s to O(dt^2)
            start, end = (q, qd), _held(plant, q, qd, u, 1e-3)
            cross, excitation = regression_terms(ctl, start, end, u, 1e-3)
            assert cross / excitation == pytest.approx(1.0 / scale, rel=1e-4)
            k1, _ = ctl.pfl_terms(*end)
            assert excitation == pytest.approx(float(np.sum((0.5 * (k + k1) @ u) ** 2)), rel=1e-12)
            # the nominal body: 1, the law's own model
            cross0, excitation0 = regression_terms(ctl, start, _held(model, q, qd, u, 1e-3), u, 1e-3)
            assert cross0 / excitation0 == pytest.approx(1.0, rel=1e-4)


def _held(plant, q, qd, u, dt_s, steps=10):
    """The state after ``dt_s`` of ``plant`` under the held torque ``u`` (RK4)."""
    n, force = plant.n, plant.B @ u
    x = np.concatenate([q, qd])

    def f(s):
        return np.concatenate([s[n:], plant.forward_dynamics(s[:n], s[n:], force)])

    h = dt_s / steps
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[:n], x[n:]


def test_the_law_scaled_by_the_true_scale_is_the_exact_feedback_linearisation(controller):
    """u = s K^-1 (v - R) on a plant s times the model: ydd = v, as on the model with s = 1."""
    model = controller.system.model
    plant = scaled_plant(model, 1.3)
    for q, qd in _states(controller, np.random.default_rng(3), 4):
        out = controller.evaluate(q, qd, mass_scale=1.3)
        plain = controller.evaluate(q, qd)
        np.testing.assert_allclose(out.u, 1.3 * plain.u, rtol=1e-12)
        qdd = plant.forward_dynamics(q, qd, model.B @ out.u)
        np.testing.assert_allclose(controller.offset_acceleration(q, qd, qdd), out.v, rtol=1e-9, atol=1e-9)


def test_weighted_least_squares_against_its_closed_form():
    """Eq. (2) fed exact samples (<e, phi> = |phi|^2 / s) of varying excitation is 1/s from the first sample on;
    when the truth changes (1.25 -> 0.8 at sample 200) it is the excitation- and age-weighted mean of the two,
    sum_j w_j / s_j / sum_j w_j with w_j = (1 - a)^(k - j) |phi_j|^2, summed independently here. The law's
    scale stays 1 (the model) until the data's weight 1 - (1 - a)^k reaches 1 - 1/e (T_c / dt = 50 samples)."""
    rng = np.random.default_rng(5)
    dt, tc = 1e-3, 0.05
    a = dt / tc
    phi2 = rng.uniform(0.0, 4.0, 400) ** 2
    truth = np.where(np.arange(400) < 200, 1.25, 0.8)
    est = MassScaleEstimate()
    assert est.scale == 1.0 and est.inverse_scale == 1.0  # the model until the first sample
    for k, (p2, s) in enumerate(zip(phi2, truth, strict=True)):
        est = update(est, (p2 / s, p2), dt, tc)
        w = (1 - a) ** (k - np.arange(k + 1)) * phi2[: k + 1]
        assert est.inverse_scale == pytest.approx(float(np.sum(w / truth[: k + 1]) / np.sum(w)), rel=1e-12)
        assert est.memory == pytest.approx(1 - (1 - a) ** (k + 1), rel=1e-12)
        if k < 200:
            assert 1 / est.inverse_scale == pytest.approx(1.25, rel=1e-12)
            assert est.scale == pytest.approx(1.25 if est.memory >= 1 - np.exp(-1) else 1.0, rel=1e-12)
    assert not MassScaleEstimate(1.0, 1.0, 49, 1 - (1 - a) ** 49).memory >= 1 - np.exp(-1)  # k = 49: still 1
    assert est.samples == phi2.size
    assert est.scale == pytest.approx(0.8, rel=2e-2)  # 200 samples = 4 T_c after the change: e^-4 of the old


def test_no_excitation_or_a_non_finite_sample_leaves_the_estimate(controller):
    est = MassScaleEstimate(0.9, 1.0, 4)
    assert update(est, None, 1e-3, 0.05) is est
    q, qd = next(_states(controller, np.random.default_rng(1), 1))
    model = controller.system.model
    end = _held(model, q, qd, np.zeros(model.n - 1), 1e-3)
    assert regression_terms(controller, (q, qd), end, np.zeros(model.n - 1), 1e-3) is None  # no torque
    bad = (end[0], np.full(model.n, np.nan))
    assert regression_terms(controller, (q, qd), bad, np.ones(model.n - 1), 1e-3) is None
    lo, hi = 1.0 / SCALE_RANGE[1], 1.0 / SCALE_RANGE[0]
    assert MassScaleEstimate(1e6, 1.0, 1, 1.0).inverse_scale == hi  # a wild estimate is kept to the range
    assert MassScaleEstimate(-1e6, 1.0, 1, 1.0).inverse_scale == lo
    assert MassScaleEstimate(1e6, 1.0, 1, 0.1).scale == 1.0  # not warmed up: the model


def test_the_loop_estimate_settles_on_the_truth_through_the_torque_zero_crossings(controller):
    """The sampled cart-pendulum loop on a plant +30 % (its cart force crosses zero twice a period): the law uses
    the model until one T_c of samples is in, then the estimate, within 1 % of 1.3 at once (the trapezoid of eq. 2
    is second order in dt) and within 0.3 % from 5 T_c on."""
    dt, tc, s = 1e-3, 0.05, 1.3
    opts = SimulationOptions(
        mode="sampled",
        periods=2,
        initial_offset=OFFSET,
        control_rate_hz=1 / dt,
        mass_estimate_time_constant_s=tc,
    )
    res = simulate_closed_loop(controller, opts, plant=scaled_plant(controller.system.model, s))
    assert res.mass_scale is not None and res.mass_scale[0] == 1.0
    assert np.any(np.diff(np.sign(res.u[:, 0])) != 0)  # the torque does cross zero
    warm = int(np.ceil(np.log(np.exp(-1.0)) / np.log(1 - dt / tc)))  # samples until 1 - (1 - a)^k >= 1 - 1/e
    assert np.all(res.mass_scale[:warm] == 1.0)
    np.testing.assert_allclose(res.mass_scale[warm + 1 :], s, rtol=1e-2)
    settled = res.mass_scale[res.t_s >= 5 * tc]
    np.testing.assert_allclose(settled, s, rtol=3e-3)
    est = res.to_json()["mass_scale_estimate"]
    assert est["final"] == pytest.approx(s, rel=3e-3) and est["min"] == 1.0 and est["max"] <= 1.01 * s


def test_with_the_estimate_a_mismatched_plant_moves_as_the_exact_one(controller):
    """Second method: on a plant +-30 % the estimated loop's distance to the orbit in the sixth period is that of the
    plain loop on the exact plant (the sampled hold's floor, ~4e-3 at 1 kHz); without the estimate the mismatch
    leaves the loop further off the orbit."""
    base = dict(mode="sampled", periods=6, initial_offset=OFFSET)
    exact = simulate_closed_loop(controller, SimulationOptions(**base)).distance_per_period()
    for s in (0.7, 1.3):
        plant = scaled_plant(controller.system.model, s)
        try:
            plain = simulate_closed_loop(
                controller, SimulationOptions(**base), plant=plant
            ).distance_per_period()
        except ClosedLoopDiverged as err:  # measured for s = 0.7: it leaves the controller's domain at 2.3 s
            assert err.t_s < 6 * controller.period_s
            plain = np.array([np.inf])
        est = simulate_closed_loop(
            controller, SimulationOptions(**base, mass_estimate_time_constant_s=0.05), plant=plant
        ).distance_per_period()
        assert plain[-1] > 5 * exact[-1]  # the mismatch keeps the plain loop off the orbit
        assert est[-1] == pytest.approx(exact[-1], rel=0.1)  # both at the sampled hold's floor


@pytest.mark.parametrize("mismatch", [-0.2, 0.2])
def test_human4_finite_motion_with_twenty_percent_mass_error(human4, mismatch):
    """The four-joint rest-to-rest motion from 0.001 rad off every joint on a plant +-20 %: with the estimate
    (at the arrival within 1e-4 of the truth) it arrives nearly as on the exact plant (|x_perp| 0.0012; measured
    0.00114 / 0.00129: the model's masses are used over the first T_c); without it, with 4x that (0.0054 /
    0.0052)."""
    kw = dict(perturbation_rad=0.001, periods=1, mode="sampled")
    exact = simulate_perturbed(human4, **kw).to_json()
    plain = simulate_perturbed(human4, mass_mismatch=mismatch, **kw).to_json()
    est = simulate_perturbed(
        human4, mass_mismatch=mismatch, mass_estimate_time_constant_s=0.05, **kw
    ).to_json()
    assert exact["arrived"] and est["arrived"] and plain["arrived"]
    assert est["mass_scale_estimate"]["at_arrival"] == pytest.approx(1 + mismatch, abs=1e-4)
    assert est["transverse_norm_at_arrival"] == pytest.approx(exact["transverse_norm_at_arrival"], rel=0.15)
    assert plain["transverse_norm_at_arrival"] > 3 * exact["transverse_norm_at_arrival"]
    assert "mass_scale_estimate" not in plain


def test_the_estimate_needs_the_sampled_loop_and_a_valid_time_constant():
    with pytest.raises(ConfigError, match="mass_estimate_time_constant_s.*sampled"):
        SimulationOptions(mode="continuous", mass_estimate_time_constant_s=0.05)
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ConfigError, match="mass_estimate_time_constant_s"):
            SimulationOptions(mode="sampled", mass_estimate_time_constant_s=bad)
    assert check_time_constant(0) == 0.0


def test_the_verdict_says_how_much_model_error_the_run_was_tested_with():
    doc = {
        "status": "completed",
        "transverse_norm_initial": 0.17,
        "transverse_norm_at_arrival": 0.38,
        "arrived": True,
        "arrival_delay_s": -1.47,
        "period_s": 2.59,
        "mass_mismatch": -0.2,
    }
    plain = closed_loop_verdict(doc, 0.02)["verdict"]
    assert "-20 % off the controller's model" in plain and "does not estimate" in plain
    assert (
        "leaves 20 % of the torque it commands unmatched" in plain
        and "mass_estimate_time_constant_s" in plain
    )
    assert "runs the body ahead" not in plain  # the model error is the cause named, not the start's push
    est = closed_loop_verdict({**doc, "mass_scale_estimate": {"final": 0.8, "at_arrival": 0.7995}}, 0.02)
    assert "mass estimate: 0.799 x the model's, the truth 0.8" in est["verdict"]
    diverged = closed_loop_verdict({"status": "diverged", "reason": "x", "mass_mismatch": 0.1}, 0.02)
    assert "+10 % off" in diverged["verdict"]
    assert (
        "off the controller's model"
        not in closed_loop_verdict({**doc, "mass_mismatch": 0.0}, 0.02)["verdict"]
    )


def test_the_simulation_stage_documents_the_estimate_and_names_the_model_error(human4):
    """control_chain.simulate (the simulation stage's call) with simulation.mass_estimate_time_constant_s: the
    document carries the setting, the estimate and a verdict naming both; the config key's default is the
    library's (0: off) in the run and in the imupipe control spec."""
    from imupipe.config.schema import SimulationConfig
    from imupipe.config.spec import SpecSimulationConfig
    from imupipe.pipeline.control_chain import ControlArtifact, simulate

    art = ControlArtifact(controller=human4, doc={}, solve_time_s=0.0)
    common = dict(periods=1, perturbation_rad=0.001, mass_mismatch=0.2, seed=0, control_rate_hz=1000.0)
    _, doc = simulate(art, **common, mass_estimate_time_constant_s=0.05)
    assert doc["mass_estimate_time_constant_s"] == 0.05 and doc["mass_mismatch"] == 0.2
    assert doc["mass_scale_estimate"]["at_arrival"] == pytest.approx(1.2, abs=1e-4)
    assert doc["converging"] is True
    assert "+20 % off the controller's model (the loop's mass estimate: 1.2 x the model's" in doc["verdict"]
    _, plain = simulate(art, **common)
    assert "mass_scale_estimate" not in plain and "mass_estimate_time_constant_s" not in plain
    assert "does not estimate it" in plain["verdict"]
    assert (
        SimulationConfig().mass_estimate_time_constant_s
        == SimulationOptions().mass_estimate_time_constant_s
        == 0
    )
    assert SpecSimulationConfig().mass_estimate_time_constant_s == 0
    with pytest.raises(ConfigError, match="needs simulation.mode = 'sampled'"):
        simulate(art, **common, mode="continuous", mass_estimate_time_constant_s=0.05)
