"""The feasible motion's default LQR weights (control.feasible_y_weight, feasible_yd_weight): on the feasible
sit-to-stand of `imupipe synth --seed 31` (every default but [input]) they make the closed loop from +0.02 rad
on every joint converge at physical torques, where the identity weights do not."""

from __future__ import annotations

import numpy as np
import pytest
from test_feasible_rom import SYNTH31, SYNTH31_POLYS

from imupipe.config import Config
from imupipe.control.constraint_choice import FeasibleSettings, feasible_q_weights
from imupipe.control.feasible import FeasibleVhcProblem
from imupipe.dynamics.urdf import build_human4
from imupipe.pipeline.control_chain import synthesise
from imupipe.pipeline.params import select_params
from imupipe.simulation.closed_loop import SimulationOptions, simulate_closed_loop


def test_the_default_weights_are_one_on_i_and_the_config_values_on_y_and_yd():
    settings = select_params(Config().control, FeasibleSettings, "feasible_")
    w = feasible_q_weights(settings, 4)
    assert w == (1.0, settings.y_weight, settings.y_weight, settings.y_weight) + (settings.yd_weight,) * 3
    assert settings.y_weight == 1000.0 and settings.yd_weight == 30.0


@pytest.fixture(scope="module")
def feasible_motion():
    model = build_human4(1.75, 75.0)
    options = {k: v for k, v in SYNTH31.items() if k != "alpha_sign"}  # both signs, as a run
    problem = FeasibleVhcProblem(model, "thigh", SYNTH31_POLYS, **options)
    return problem, problem.solve()


def _loop(problem, result, q_weights):
    art = synthesise(
        problem.model,
        problem.generator,
        result.polynomials,
        theta0=problem.theta_start,
        thetadot0=float(result.thetadot[0]),
        theta_end=problem.theta_end,
        q_weights=q_weights,
        r_weights=[],
        torque_limit_nm=None,
        table_points=Config().control.n_grid,
        generator_weights=problem.generator_weights,
    )
    n = problem.model.n
    opts = SimulationOptions(mode="sampled", periods=10, initial_offset=(0.02,) * n + (0.0,) * n)
    r = simulate_closed_loop(art.controller, opts)
    return r, r.to_json()


def test_the_default_feasible_weights_converge_from_the_default_start_at_physical_torques(feasible_motion):
    """Identity weights: |x_perp| grows from the start to the arrival (the body runs ahead); the default
    feasible weights: it falls, the knee's torque stays below 400 N m, and the offsets y never exceed their start
    (the path is held while the timing is not corrected: the arrival is early)."""
    problem, result = feasible_motion
    assert result.alpha_sign == 1
    _, identity = _loop(problem, result, [])
    assert identity["transverse_norm_at_arrival"] > identity["transverse_norm_initial"]
    settings = select_params(Config().control, FeasibleSettings, "feasible_")
    run, stiff = _loop(problem, result, list(feasible_q_weights(settings, problem.model.n)))
    assert stiff["transverse_norm_at_arrival"] < 0.5 * stiff["transverse_norm_initial"]
    assert stiff["peak_torque_nm"]["knee"] < 400.0
    assert stiff["arrival_delay_s"] < 0.0  # orbital stabilisation: the time along the motion is not corrected
    y = np.abs(run.x_perp[:, 1 : problem.model.n])
    assert np.all(y.max(axis=0) <= 1.05 * y[0] + 1e-3)
