"""benchmarks/bench_closed_loop_start.py: the seat-held plant of remedy (1b) against the full model (RNEA)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from imupipe.control.law import TransverseController
from imupipe.pipeline.control_spec import synthesise_from_spec
from tests._benchmarks import load_benchmark

SPEC = Path(__file__).resolve().parents[2] / "configs" / "human4_rest_to_rest.toml"


@pytest.fixture(scope="module")
def controller() -> TransverseController:
    return synthesise_from_spec(SPEC)[0]


def _state(controller: TransverseController, t: float) -> tuple[float, float, np.ndarray, np.ndarray]:
    s = controller.system
    th, thd, _ = s.orbit.state(t)
    return th, thd, s.vhc.phi(th), s.vhc.phi(th, 1) * thd


def test_on_the_path_under_the_nominal_torque_the_seat_bears_nothing(
    controller: TransverseController,
) -> None:
    """On the orbit with the partial feedback linearisation's torque (v = 0) the free model already obeys the
    reduced dynamics (eq. 4.39), so the held plant's acceleration is the free model's."""
    bench = load_benchmark("bench_closed_loop_start")
    s = controller.system
    th, thd, q, qd = _state(controller, 0.3 * s.orbit.period_s)
    plant = bench.SeatHeldPlant(controller, th, 1.0)
    tau = s.model.B @ s.feedback_torque(q, qd, np.zeros(s.n_inputs))
    free = s.model.forward_dynamics(q, qd, tau)
    np.testing.assert_allclose(plant.forward_dynamics(q, qd, tau), free, atol=1e-6 * np.abs(free).max())


def test_off_the_path_the_seat_acts_on_the_passive_joint_only(controller: TransverseController) -> None:
    """Off the path (every joint +0.05 rad, a torque of 20 N m on every actuated joint) inside the seated band:
    the generator's acceleration is the reduced dynamics' and the inverse dynamics (RNEA) of the held
    acceleration differ from the applied torques at the passive joint only; outside the band the plant is free."""
    bench = load_benchmark("bench_closed_loop_start")
    s, model = controller.system, controller.system.model
    th, thd, q, qd = _state(controller, 0.3 * s.orbit.period_s)
    q = q + 0.05
    tau = model.B @ np.full(s.n_inputs, 20.0)
    w = s.vhc.theta_weights
    plant = bench.SeatHeldPlant(controller, float(w @ q), 0.1)
    held = plant.forward_dynamics(q, qd, tau)
    assert float(w @ held) == pytest.approx(s.orbit.reduced.thetaddot(float(w @ q), float(w @ qd)), rel=1e-6)
    seat = model.inverse_dynamics(q, qd, held) - tau
    actuated = list(model.actuated_indices)
    assert np.abs(seat[actuated]).max() < 1e-6 * np.abs(tau).max()
    assert abs(seat[model.passive_index]) > 1.0  # off the path the seat does bear a torque
    away = bench.SeatHeldPlant(controller, float(w @ q) + 0.2, 0.1)
    np.testing.assert_array_equal(away.forward_dynamics(q, qd, tau), model.forward_dynamics(q, qd, tau))


def test_the_design_rows_rebuild_the_runs_feasible_problem(tmp_path: Path) -> None:
    """--design rebuilds the run's feasible problem from control.json and the cached model: the same options
    (so the same solution), and one changed as asked (the rate floor as a fraction of the recorded mean)."""
    import json
    import pickle

    from dynamics_cases import CART_PHI

    from imupipe.control.feasible import FeasibleVhcProblem
    from imupipe.dynamics.chain import cart_pendulum_chain
    from imupipe.dynamics.urdf import model_from_chain

    bench = load_benchmark("bench_closed_loop_start")
    model = model_from_chain(cart_pendulum_chain(), passive_joint="pendulum")
    polys = {"cart": list(CART_PHI)}
    problem = FeasibleVhcProblem(
        model, "pendulum", polys, -0.08, 0.08, start_rate_rad_s=0.5, min_rate_rad_s=0.07, n_intervals=40
    )
    block = problem.solve().to_json()
    block["fitted_vhc_polynomials"] = polys
    block["recorded"] = {"mean_rate_rad_s": 0.4}
    (tmp_path / ".cache").mkdir()
    (tmp_path / "control.json").write_text(json.dumps({"feasible_constraint": block}))
    with open(tmp_path / ".cache" / "model.pkl", "wb") as stream:
        pickle.dump(model, stream)
    same = bench.feasible_problem(tmp_path, {})
    keys = ("theta_start", "theta_end", "start_rate_rad_s", "min_rate_rad_s", "alpha_margin", "result_degree")
    for key in (*keys, "min_rest_accel_rad_s2", "n_intervals", "max_rate_rad_s", "end_at_rest"):
        assert getattr(same, key) == getattr(problem, key), key
    assert same.generator_weights is None and same.fitted.is_joint_generator
    np.testing.assert_allclose(same.solve().thetadot_sq, problem.solve().thetadot_sq, rtol=1e-9, atol=1e-12)
    faster = bench.feasible_problem(tmp_path, {"min_rate_fraction": 0.5, "alpha_sign": 1})
    assert faster.min_rate_rad_s == pytest.approx(0.2) and faster.alpha_sign == 1
