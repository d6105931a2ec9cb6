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
