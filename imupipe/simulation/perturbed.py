"""The closed loop as `imupipe control` and the simulation stage run it: from the motion's start with every joint
offset, the plant's masses scaled, the torques judged against the human's and the actuator's capacity."""

from __future__ import annotations

from typing import Any

from imupipe.control.law import TransverseController
from imupipe.simulation.capacity import joint_capacities_nm
from imupipe.simulation.closed_loop import ClosedLoopResult, SimulationOptions, simulate_closed_loop
from imupipe.simulation.plant import scaled_plant


def simulate_perturbed(
    controller: TransverseController,
    *,
    perturbation_rad: float,
    mass_mismatch: float = 0.0,
    body_mass_kg: float | None = None,
    **options: Any,
) -> ClosedLoopResult:
    """:func:`simulate_closed_loop` from ``(Phi(theta0) + perturbation_rad, Phi' thetad0)`` (every joint offset,
    rates not) on the plant with every segment mass scaled by ``1 + mass_mismatch``.

    Args:
        controller: The synthesised controller (its model is the nominal one).
        perturbation_rad: Offset of every joint at the start [rad or m].
        mass_mismatch: Relative error of every segment mass of the plant [-]; 0: the controller's model.
        body_mass_kg: The wearer's mass for the human capacity; None: the actuator limits only.
        options: The other fields of :class:`SimulationOptions` (periods, mode, rates, noise, seed...).

    Raises:
        SimulationError: from :func:`simulate_closed_loop` (``ClosedLoopDiverged`` when the loop leaves the orbit).
    """
    model = controller.system.model
    offset = tuple([perturbation_rad] * model.n + [0.0] * model.n)
    plant = scaled_plant(model, 1.0 + mass_mismatch) if mass_mismatch else None
    capacity = joint_capacities_nm(
        controller.actuated_joints, body_mass_kg=body_mass_kg, actuator_limit_nm=controller.torque_limit_nm
    )
    return simulate_closed_loop(
        controller, SimulationOptions(initial_offset=offset, **options), plant=plant, capacity_nm=capacity
    )
