"""What a perturbed start does to the body before the controller acts: for ``simulation.json`` ``start`` and the
verdict's words (:mod:`imupipe.simulation.verdict`).

A finite motion from rest with a passive joint (the ankle of a sit-to-stand) is planned with that joint carrying
no torque: the body balances on it along the path, and at the start only the planned ``thetadd0 = -gamma /
alpha`` (eq. 4.39) sets it moving. An offset of every joint moves the centre of mass over the passive joint; the
gravity torque about it that the path does not plan for accelerates ``theta`` by about that torque / ``alpha``.
On the issue-12 trials +0.02 rad on every joint moves the centre of mass 1.9-2.1 cm forward and ``theta``
starts at 3.5-5.0 rad/s^2 against the planned 1.0 (``benchmarks/CLOSED_LOOP_START.md``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from imupipe.control.law import TransverseController
from imupipe.errors import ImupipeError


def start_departure(controller: TransverseController, plant: Any, x0: np.ndarray) -> dict[str, float]:
    """The start state ``x0 = (q, qd)`` against the motion's start, as the plant sees it.

    Args:
        controller: The controller (its orbit, constraint and law).
        plant: The simulated model (``forward_dynamics``, ``com_in_world_m``, ``G``, ``passive_index``).
        x0: The start state (2n,) [rad, rad/s].

    Returns:
        ``theta_accel_rad_s2``: ``w^T qdd`` at ``x0`` under the law's torque [rad/s^2];
        ``planned_theta_accel_rad_s2``: the motion's own at its start [rad/s^2];
        ``com_shift_m``: the centre of mass's horizontal (world x) shift from the motion's start [m];
        ``passive_gravity_torque_change_nm``: the change of the gravity torque about the passive joint [N m]
        (the torque the path does not plan for at rest); ``alpha_kg_m2``: ``alpha`` at the motion's start
        [kg m^2]. A figure the plant cannot give (no centre of mass or gravity vector, a law undefined at
        ``x0``) is left out, never NaN.
    """
    system = controller.system
    orbit, vhc = system.orbit, system.vhc
    n = system.model.n
    q, qd = np.asarray(x0[:n], float), np.asarray(x0[n:], float)
    q0, _ = orbit.reduced.full_state(orbit.theta0, orbit.thetadot0)
    out: dict[str, float] = {
        "planned_theta_accel_rad_s2": float(orbit.state(0.0)[2]),
        "alpha_kg_m2": float(orbit.reduced.alpha(orbit.theta0)),
    }
    try:
        qdd = plant.forward_dynamics(q, qd, system.model.B @ controller(q, qd))
        out["theta_accel_rad_s2"] = float(vhc.theta_weights @ qdd)
    except (ImupipeError, np.linalg.LinAlgError):  # outside the law's domain: the simulation reports it
        pass
    if hasattr(plant, "com_in_world_m"):
        out["com_shift_m"] = float(plant.com_in_world_m(q)[0] - plant.com_in_world_m(q0)[0])
    if hasattr(plant, "G"):
        p = plant.passive_index
        out["passive_gravity_torque_change_nm"] = float(plant.G(q)[p] - plant.G(q0)[p])
    return {k: v for k, v in out.items() if np.isfinite(v)}
