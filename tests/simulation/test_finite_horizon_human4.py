"""configs/human4_rest_to_rest.toml: a finite (rest-to-rest) motion of human4 under the finite-horizon controller."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from imupipe.config.schema import SimulationConfig
from imupipe.control.tables import GainTable
from imupipe.pipeline.control_chain import ControlArtifact, simulate
from imupipe.pipeline.control_spec import run_control_spec, synthesise_from_spec
from imupipe.simulation.closed_loop import SimulationOptions, initial_state, simulate_closed_loop

SPEC = Path(__file__).resolve().parents[2] / "configs" / "human4_rest_to_rest.toml"


def test_rest_to_rest_spec_is_stabilised_by_the_finite_horizon_controller(tmp_path: Path) -> None:
    control, sim = run_control_spec(SPEC, tmp_path)
    assert control["kind"] == "finite_horizon"
    assert control["riccati_periodicity_error"] is None and control["riccati_residual"] < 1e-6
    assert sim["arrived"]
    assert sim["transverse_norm_at_arrival"] < 0.5 * sim["transverse_norm_initial"]
    assert sim["orbit_distance_at_arrival"] < 5 * sim["orbit_distance_initial"]  # arrives on the motion's end
    assert sim["arrival_time_s"] <= control["period_s"] * (1 + 1e-9)
    assert sim["within_capacity"]


def test_without_feedback_the_same_start_does_not_converge() -> None:
    """v = 0 (only the partial feedback linearisation): I stays where the perturbation put it and y drifts."""
    controller, _ = synthesise_from_spec(SPEC)
    table = controller.gain_table
    open_loop = dataclasses.replace(controller, gain_table=GainTable(table.t_s, np.zeros_like(table.gains)))
    n = controller.system.model.n
    offset = tuple([1e-3] * n + [0.0] * n)
    opts = SimulationOptions(periods=1, initial_offset=offset, samples_per_period=100)
    closed = simulate_closed_loop(controller, opts).to_json()
    free = simulate_closed_loop(open_loop, opts).to_json()
    assert free["transverse_norm_at_arrival"] > 0.5 * free["transverse_norm_initial"]
    assert closed["transverse_norm_at_arrival"] < 0.1 * free["transverse_norm_at_arrival"]


def test_hold_compensation_records_the_state_and_lowers_the_hold_floor_from_rest() -> None:
    """The exact rest start at 1 kHz: with the half-sample prediction the first sample's x_perp is that of the
    start itself (0), not of the prediction (with zero torque held before the start it would be the body
    falling under gravity: |x_perp| ~2e-3), and the zero-order hold's floor at the arrival drops (measured
    2.4e-4 plain, 2.5e-5 compensated)."""
    controller, _ = synthesise_from_spec(SPEC)
    n = controller.system.model.n
    assert controller.system.orbit.thetadot0 == 0.0
    x0 = initial_state(controller)
    fall = controller.system.model.forward_dynamics(x0[:n], x0[n:], np.zeros(n))
    ahead = x0 + 0.5e-3 * np.concatenate([x0[n:], fall])
    assert np.linalg.norm(controller.transverse_state(ahead[:n], ahead[n:])[1]) > 1e-3
    plain, compensated = (
        simulate_closed_loop(
            controller, SimulationOptions(mode="sampled", periods=1, hold_compensation=flag)
        ).to_json()
        for flag in (False, True)
    )
    assert compensated["transverse_norm_initial"] < 1e-12
    assert plain["transverse_norm_initial"] < 1e-12
    assert compensated["arrived"] and plain["arrived"]
    assert compensated["transverse_norm_at_arrival"] < 0.2 * plain["transverse_norm_at_arrival"]
    assert max(compensated["transverse_norm_per_period"]) < 0.2 * max(plain["transverse_norm_per_period"])
    # the run's simulation.hold_compensation reaches the loop: the stage's document is the library's
    art = ControlArtifact(controller=controller, doc={}, solve_time_s=0.0)
    common = dict(periods=1, perturbation_rad=0.0, mass_mismatch=0.0, seed=0, control_rate_hz=1000.0)
    for flag, want in ((False, plain), (True, compensated)):
        _, doc = simulate(art, **common, hold_compensation=flag)
        assert doc["transverse_norm_at_arrival"] == pytest.approx(
            want["transverse_norm_at_arrival"], rel=1e-9
        )
    assert SimulationConfig().hold_compensation is SimulationOptions().hold_compensation is False
