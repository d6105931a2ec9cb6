"""simulation.json `start`: what a perturbed start does to the body before the controller acts, and the verdict
that names it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from imupipe.control.law import TransverseController
from imupipe.pipeline.control_spec import synthesise_from_spec
from imupipe.simulation.closed_loop import (
    ClosedLoopDiverged,
    SimulationOptions,
    initial_state,
    simulate_closed_loop,
)
from imupipe.simulation.start import start_departure
from imupipe.simulation.verdict import closed_loop_verdict

SPEC = Path(__file__).resolve().parents[2] / "configs" / "human4_rest_to_rest.toml"


@pytest.fixture(scope="module")
def controller() -> TransverseController:
    return synthesise_from_spec(SPEC)[0]


def test_the_exact_start_has_the_motion_own_acceleration_and_no_shift(controller):
    """On the orbit's start the law reproduces the reduced dynamics (eq. 4.39): theta's acceleration is the
    motion's, and nothing moved."""
    model = controller.system.model
    s = start_departure(controller, model, initial_state(controller))
    assert s["theta_accel_rad_s2"] == pytest.approx(s["planned_theta_accel_rad_s2"], rel=1e-6, abs=1e-9)
    assert s["com_shift_m"] == 0.0 and s["passive_gravity_torque_change_nm"] == 0.0
    alpha, _, _ = controller.system.orbit.reduced.coefficients(controller.system.orbit.theta0)
    assert s["alpha_kg_m2"] == pytest.approx(alpha)


def test_an_offset_start_reads_as_the_simulator_moves_it(controller):
    """Second method: the sampled loop's first 1 ms step (the held torque of the start's sample) changes
    theta's rate by the reported acceleration x dt (to O(dt)); the centre-of-mass shift is odd in the offset."""
    model = controller.system.model
    n = model.n
    off = (0.01,) * n + (0.0,) * n
    s = start_departure(controller, model, initial_state(controller, np.array(off)))
    opts = SimulationOptions(mode="sampled", periods=1, initial_offset=off, control_rate_hz=1000.0)
    try:
        r = simulate_closed_loop(controller, opts)
    except (
        ClosedLoopDiverged
    ) as err:  # this spec's controller holds a smaller domain: its first samples suffice
        assert err.partial is not None
        r = err.partial
    w = controller.system.vhc.theta_weights
    measured = float(w @ (r.qd[1] - r.qd[0])) / float(r.t_s[1] - r.t_s[0])
    assert measured == pytest.approx(s["theta_accel_rad_s2"], rel=0.02)
    assert abs(s["theta_accel_rad_s2"] - s["planned_theta_accel_rad_s2"]) > 1e-3  # the offset does push
    small = start_departure(controller, model, initial_state(controller, np.array((1e-5,) * n + (0.0,) * n)))
    minus = start_departure(controller, model, initial_state(controller, np.array((-1e-5,) * n + (0.0,) * n)))
    assert small["com_shift_m"] == pytest.approx(-minus["com_shift_m"], rel=1e-3)
    assert r.to_json()["start"] == pytest.approx(s)


def test_the_verdict_of_an_early_arrival_names_the_push_and_what_holds_it():
    doc = {
        "status": "completed",
        "arrived": True,
        "period_s": 3.06,
        "transverse_norm_initial": 0.122,
        "transverse_norm_at_arrival": 0.635,
        "arrival_delay_s": -1.76,
        "start": {
            "planned_theta_accel_rad_s2": 1.0,
            "alpha_kg_m2": 6.14,
            "theta_accel_rad_s2": 4.97,
            "com_shift_m": 0.0188,
            "passive_gravity_torque_change_nm": -13.4,
        },
    }
    out = closed_loop_verdict(doc, 0.02)
    v = out["verdict"]
    assert out["converging"] is False and "\n" not in v
    for words in (
        "centre of mass 1.9 cm forward",
        "13.4 N m of gravity torque the motion does not plan for",
        "theta starts at 4.97 rad/s^2 against the motion's 1",
        "too little authority over its timing",
        "control.feasible_y_weight / feasible_yd_weight with control.Q empty",
    ):
        assert words in v, words
    assert "other control.Q" not in v and "control.R" not in v
    del doc["start"]  # without the figures: the cause alone
    assert "too little authority" in closed_loop_verdict(doc, 0.02)["verdict"]
