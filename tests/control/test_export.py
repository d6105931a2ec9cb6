"""The controller exported as C: compiled with the system compiler, equal to the Python controller to 1e-9."""

import json

import numpy as np
import pinocchio as pin
import pytest
from dynamics_cases import cart

from imupipe.control.export import aligned_model, controller_function
from imupipe.control.symbolic import symbolic_dynamics
from imupipe.control.synthesis import build_controller_problem, synthesise_controller
from imupipe.errors import ModelError
from imupipe.io.c_export import time_per_call_c
from imupipe.pipeline.controller_export import compile_controller, export_controller


@pytest.fixture(scope="module")
def controller():
    system = cart().system
    return synthesise_controller(
        build_controller_problem(system, [1.0, 1.0, 1.0], [1.0], table_points=201, torque_limit_nm=6.0)
    )


def _states(controller, count, seed):
    rng = np.random.default_rng(seed)
    orbit = controller.system.orbit
    for t in rng.uniform(0.0, orbit.period_s, count):
        q, qd = orbit.reduced.full_state(*orbit.state(t)[:2])
        yield q + rng.normal(0.0, 0.01, q.size), qd + rng.normal(0.0, 0.02, q.size)


def _python(controller, q, qd):
    out = controller.evaluate(q, qd)
    return np.concatenate([out.u, [out.tau_s], out.x_perp, out.v])


def test_aligned_model_has_pinocchio_dynamics_to_1e10(controller):
    """The export's symbolic M, C qd, G (of the aligned copy) against Pinocchio on the chain's own model."""
    model = controller.system.model
    sym = symbolic_dynamics(aligned_model(model.pin_model))
    rng = np.random.default_rng(0)
    for _ in range(10):
        q, qd = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2)
        np.testing.assert_allclose(np.array(sym.M(q)), model.M(q), atol=1e-10)
        np.testing.assert_allclose(
            np.array(sym.C_qd(q, qd)).ravel() + np.array(sym.G(q)).ravel(),
            model.nonlinear_effects(q, qd),
            atol=1e-10,
        )


def test_non_coordinate_axis_is_refused():
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRevoluteUnaligned(np.array([0.0, 0.6, 0.8])), pin.SE3.Identity(), "a")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(ModelError, match="axis"):
        aligned_model(model)


def test_casadi_function_equals_python_controller(controller):
    fn = controller_function(controller)
    for q, qd in _states(controller, 20, 1):
        got = np.concatenate([np.array(y).ravel() for y in fn(q, qd)])
        np.testing.assert_allclose(got, _python(controller, q, qd), rtol=1e-12, atol=1e-12)


def test_compiled_c_equals_python_controller_and_runs_well_under_1_ms(controller, tmp_path):
    export = export_controller(controller, tmp_path)
    manifest = json.loads(export.manifest.read_text())
    assert manifest["layout"]["outputs"][0] == ["u", 1]
    compiled = compile_controller(export)
    saturated = 0
    for q, qd in _states(controller, 30, 2):
        want = _python(controller, q, qd)
        np.testing.assert_allclose(compiled(np.concatenate([q, qd])), want, rtol=1e-9, atol=1e-9)
        saturated += abs(want[0]) == 6.0
    assert saturated > 0  # the clipping is exercised too
    per_call_s = time_per_call_c(export.c, np.concatenate(next(_states(controller, 1, 3))), calls=5000)
    assert (
        0.0 < per_call_s < 1e-3
    )  # the timer works; 1 ms is the 1 kHz budget, ~100x the 7 us measured in bench_controller


def test_the_export_carries_the_mass_scale_as_an_input(controller, tmp_path):
    """With mass_scale_input the exported law is the Python law's with mass_scale (u = s K^-1 (v - R), clipped), in
    casadi and compiled to C; without it the layout is the contract's [q, qd]."""
    fn = controller_function(controller, mass_scale_input=True)
    assert fn.name_in() == ["q", "qd", "mass_scale"]
    for s in (0.8, 1.0, 1.25):
        for q, qd in _states(controller, 5, 4):
            out = controller.evaluate(q, qd, mass_scale=s)
            want = np.concatenate([out.u, [out.tau_s], out.x_perp, out.v])
            got = np.concatenate([np.array(y).ravel() for y in fn(q, qd, s)])
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    export = export_controller(controller, tmp_path, mass_scale_input=True)
    manifest = json.loads(export.manifest.read_text())
    assert manifest["layout"]["inputs"] == [["q", 2], ["qd", 2], ["mass_scale", 1]]
    compiled = compile_controller(export)
    for q, qd in _states(controller, 5, 5):
        out = controller.evaluate(q, qd, mass_scale=1.2)
        want = np.concatenate([out.u, [out.tau_s], out.x_perp, out.v])
        np.testing.assert_allclose(compiled(np.concatenate([q, qd, [1.2]])), want, rtol=1e-9, atol=1e-9)
    plain = json.loads(export_controller(controller, tmp_path / "plain").manifest.read_text())
    assert plain["layout"]["inputs"] == [["q", 2], ["qd", 2]]
