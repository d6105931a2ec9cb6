"""The controller, its C export and the closed loop with the thigh's absolute angle (ankle + knee) as theta."""

from __future__ import annotations

import json

import numpy as np
import pytest
from dynamics_cases import THIGH_WEIGHTS, human_thigh

from imupipe.control.export import controller_function
from imupipe.control.synthesis import build_controller_problem, synthesise_controller
from imupipe.errors import ConfigError, ModelError
from imupipe.pipeline.control_spec import run_control_spec
from imupipe.pipeline.controller_export import compile_controller, export_controller
from imupipe.simulation import SimulationOptions, simulate_closed_loop


@pytest.fixture(scope="module")
def controller():
    system = human_thigh().system
    q = [1.0, 10.0, 10.0, 10.0, 1.0, 1.0, 1.0]
    return synthesise_controller(build_controller_problem(system, q, [0.1] * 3, table_points=201))


def _states(controller, count, seed, scale=0.005):
    rng = np.random.default_rng(seed)
    orbit = controller.system.orbit
    for t in rng.uniform(0.0, orbit.period_s, count):
        q, qd = orbit.reduced.full_state(*orbit.state(t)[:2])
        yield t, q + rng.normal(0.0, scale, q.size), qd + rng.normal(0.0, scale, q.size)


def test_the_controller_reads_theta_as_ankle_plus_knee_and_makes_ydd_equal_v(controller):
    model, vhc = controller.system.model, controller.system.vhc
    assert vhc.generator == "thigh" and vhc.weights_by_joint() == THIGH_WEIGHTS
    for t, q, qd in _states(controller, 8, 0):
        out = controller.evaluate(q, qd)
        th, thd = q[0] + q[1], qd[0] + qd[1]
        others = [0, 2, 3]
        np.testing.assert_allclose(out.x_perp[1:4], q[others] - vhc.phi(th)[others], atol=1e-14)
        np.testing.assert_allclose(out.x_perp[4:], qd[others] - vhc.phi(th, 1)[others] * thd, atol=1e-14)
        assert out.x_perp[0] == pytest.approx(controller.integral(th, thd), abs=1e-14)
        period = controller.period_s
        gap = abs(out.tau_s - t) % period
        assert min(gap, period - gap) < 0.2 * period  # the projection finds the nearby orbit time
        qdd = model.forward_dynamics(q, qd, model.B @ out.u)
        ydd = qdd[others] - vhc.phi(th, 1)[others] * (qdd[0] + qdd[1]) - vhc.phi(th, 2)[others] * thd**2
        np.testing.assert_allclose(ydd, out.v, atol=1e-8)


def test_closed_loop_multipliers_and_the_nonlinear_loop_converge(controller):
    mags = np.abs(controller.closed_loop_multipliers())
    assert mags.max() < 0.5
    open_mags = np.abs(controller.open_loop_multipliers())
    assert np.min(np.abs(open_mags - 1.0)) < 1e-6  # the I-multiplier of a closed orbit (eq. 4.64)
    n = controller.system.model.n
    offset = tuple([0.002] * n + [0.0] * n)
    result = simulate_closed_loop(
        controller, SimulationOptions(mode="continuous", periods=4, initial_offset=offset)
    )
    per_period = result.distance_per_period()
    assert per_period[-1] < 0.2 * per_period[0]


def test_the_exported_c_and_casadi_controller_equal_the_python_one(controller, tmp_path):
    fn = controller_function(controller)
    export = export_controller(controller, tmp_path)
    manifest = json.loads(export.manifest.read_text())
    assert manifest["generator"] == "thigh" and manifest["generator_weights"] == THIGH_WEIGHTS
    compiled = compile_controller(export)
    for _, q, qd in _states(controller, 12, 1):
        out = controller.evaluate(q, qd)
        want = np.concatenate([out.u, [out.tau_s], out.x_perp, out.v])
        got = np.concatenate([np.array(y).ravel() for y in fn(q, qd)])
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(compiled(np.concatenate([q, qd])), want, rtol=1e-9, atol=1e-9)


def _spec(weights):
    return {
        "model": {"builtin": "human4", "passive_joint": "ankle"},
        "vhc": {
            "generator": "thigh",
            "generator_weights": weights,
            "polynomials": {"ankle": [0.0, 2.0], "hip": [0.0, -6.0], "shoulder": [0.0]},
        },
        "orbit": {"theta0": 0.015, "thetadot0": 0.0},
        "lqr": {"Q": [1.0, 10.0, 10.0, 10.0, 1.0, 1.0, 1.0], "R": [0.1, 0.1, 0.1]},
        "simulation": {"periods": 2, "perturbation_rad": 0.0005},
    }


def test_imupipe_control_takes_a_combination_generator(tmp_path):
    control, sim = run_control_spec(_spec({"ankle": 1.0, "knee": 1.0}), tmp_path)
    assert control["generator"] == "thigh" and control["generator_weights"] == {"ankle": 1.0, "knee": 1.0}
    assert set(control["vhc_polynomials"]) == {"ankle", "knee", "hip", "shoulder"}
    assert control["vhc_polynomials"]["knee"] == pytest.approx([0.0, -1.0])
    assert control["period_s"] == pytest.approx(2.182116901906523, rel=1e-8)  # the ankle-generator orbit's
    assert max(abs(complex(*m)) for m in control["closed_loop_multipliers"]) < 1.0
    per_period = sim["orbit_distance_per_period"]
    assert len(per_period) == 2 and per_period[1] < 0.5 * per_period[0]
    on_disk = json.loads((tmp_path / "control.json").read_text())
    assert on_disk["generator_weights"] == control["generator_weights"]


@pytest.mark.parametrize(
    ("weights", "error", "match"),
    [
        # the schema: a value of the wrong type is a ConfigError naming the key (as in imupipe run)
        ("ankle+knee", ConfigError, "'vhc.generator_weights': Input should be a valid dictionary"),
        ({"ankle": 1.0, "knee": "x"}, ConfigError, "'vhc.generator_weights.knee'"),
        # the library: the names are checked against the model's joints
        ({"ankle": 1.0, "elbow": 1.0}, ModelError, "elbow not joints"),
    ],
)
def test_imupipe_control_refuses_bad_weights_in_one_line(tmp_path, weights, error, match):
    with pytest.raises(error, match=match) as err:
        run_control_spec(_spec(weights), tmp_path)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "control.json").exists()
