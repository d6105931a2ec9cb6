"""Closed-loop nonlinear simulation of the transverse controller (seed 004 eq. 4.10, 4.55, 4.76)."""

from imupipe.simulation.capacity import HUMAN_CAPACITY_NM_PER_KG, joint_capacities_nm, within_capacity
from imupipe.simulation.closed_loop import (
    ClosedLoopDiverged,
    ClosedLoopResult,
    SimulationOptions,
    initial_state,
    simulate_closed_loop,
)
from imupipe.simulation.perturbed import simulate_perturbed
from imupipe.simulation.plant import scaled_plant

__all__ = [
    "HUMAN_CAPACITY_NM_PER_KG",
    "ClosedLoopDiverged",
    "ClosedLoopResult",
    "SimulationOptions",
    "initial_state",
    "joint_capacities_nm",
    "scaled_plant",
    "simulate_closed_loop",
    "simulate_perturbed",
    "within_capacity",
]
