"""configs/human4_rest_to_rest.toml: a finite (rest-to-rest) motion of human4 under the finite-horizon controller."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from imupipe.control.tables import GainTable
from imupipe.pipeline.control_spec import run_control_spec, synthesise_from_spec
from imupipe.simulation.closed_loop import SimulationOptions, simulate_closed_loop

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
