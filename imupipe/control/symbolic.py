"""The planar chain's dynamics written symbolically in casadi, from a Pinocchio model's parameters.

Pinocchio's PyPI wheels have no casadi bindings, so code generation needs its own symbolic copy of the model.
It is built from the same numbers (joint placements, joint types, link inertias) via the Lagrangian, and checked
against Pinocchio's M, C, G (seed 004 eq. 4.10: M(q) q'' + C(q, q') q' + G(q) = B u) to 1e-10 in the tests.

Coordinates are one per degree of freedom (``nv``): for an unbounded revolute joint (Pinocchio ``RUBY``, stored
as cos/sin) the coordinate is the angle.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from imupipe.errors import ModelError

_AXES = {"X": 0, "Y": 1, "Z": 2}


def _rot(axis: int, angle: ca.SX) -> ca.SX:
    c, s = ca.cos(angle), ca.sin(angle)
    if axis == 0:
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if axis == 1:
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _joint_kind(shortname: str) -> tuple[str, int]:
    """('R' | 'P', axis index) from a Pinocchio joint short name such as JointModelRY or JointModelRUBY."""
    name = shortname.removeprefix("JointModel")
    if name.startswith("RUB") and len(name) == 4:
        return "R", _AXES[name[3]]
    if len(name) == 2 and name[0] in "RP" and name[1] in _AXES:
        return name[0], _AXES[name[1]]
    raise ModelError(f"symbolic dynamics: joint type {shortname} is not a 1-DoF revolute/prismatic joint")


@dataclass(frozen=True)
class SymbolicDynamics:
    """casadi Functions of the chain: ``M(q)``, ``C_qd(q, qd) = C(q, qd) qd``, ``G(q)``, ``fd(q, qd, tau)``."""

    n: int
    M: ca.Function
    C_qd: ca.Function
    G: ca.Function
    fd: ca.Function


def symbolic_dynamics(pin_model: object) -> SymbolicDynamics:
    """Build the Lagrangian dynamics of a serial chain of 1-DoF joints from a ``pinocchio.Model``."""
    model = pin_model
    n = int(model.nv)  # type: ignore[attr-defined]
    q = ca.SX.sym("q", n)
    qd = ca.SX.sym("qd", n)
    gravity = np.array(model.gravity.linear, dtype=np.float64)  # type: ignore[attr-defined]
    rot_w = {0: ca.SX.eye(3)}
    pos_w = {0: ca.SX.zeros(3)}
    kinetic = ca.SX(0)
    potential = ca.SX(0)
    for jid in range(1, int(model.njoints)):  # type: ignore[attr-defined]
        joint = model.joints[jid]  # type: ignore[attr-defined]
        if joint.nv != 1:
            raise ModelError(f"symbolic dynamics: joint {model.names[jid]} has {joint.nv} DoF, expected 1")  # type: ignore[attr-defined]
        kind, axis = _joint_kind(joint.shortname())
        parent = int(model.parents[jid])  # type: ignore[attr-defined]
        placement = model.jointPlacements[jid]  # type: ignore[attr-defined]
        r_parent = rot_w[parent] @ ca.SX(np.asarray(placement.rotation))
        p_joint = pos_w[parent] + rot_w[parent] @ ca.SX(np.asarray(placement.translation))
        qi = q[joint.idx_v]
        if kind == "R":
            rot = r_parent @ _rot(axis, qi)
            pos = p_joint
        else:
            e = np.zeros(3)
            e[axis] = 1.0
            rot = r_parent
            pos = p_joint + r_parent @ ca.SX(e) * qi
        rot_w[jid], pos_w[jid] = rot, pos
        inertia = model.inertias[jid]  # type: ignore[attr-defined]
        mass = float(inertia.mass)
        com = pos + rot @ ca.SX(np.asarray(inertia.lever))
        v_com = ca.jtimes(com, q, qd)
        # Body angular velocity from R^T R' (skew-symmetric).
        rdot = ca.reshape(ca.jtimes(ca.vec(rot), q, qd), 3, 3)
        w_skew = rot.T @ rdot
        omega = ca.vertcat(w_skew[2, 1], w_skew[0, 2], w_skew[1, 0])
        i_com = ca.SX(np.asarray(inertia.inertia))
        kinetic += 0.5 * mass * ca.dot(v_com, v_com) + 0.5 * ca.dot(omega, i_com @ omega)
        potential += -mass * ca.dot(ca.SX(gravity), com)
    mass_matrix = ca.hessian(kinetic, qd)[0]
    grav = ca.gradient(potential, q)
    # Lagrange: M q'' + (M' q' - dT/dq) + dV/dq = tau, with M' q' = d(M q')/dq q'.
    c_qd = ca.jtimes(mass_matrix @ qd, q, qd) - ca.gradient(kinetic, q)
    mass_matrix, c_qd, grav = (ca.simplify(x) for x in (mass_matrix, c_qd, grav))
    tau = ca.SX.sym("tau", n)
    qdd = ca.solve(mass_matrix, tau - c_qd - grav)
    return SymbolicDynamics(
        n,
        ca.Function("M", [q], [mass_matrix], ["q"], ["M"]),
        ca.Function("C_qd", [q, qd], [c_qd], ["q", "qd"], ["C_qd"]),
        ca.Function("G", [q], [grav], ["q"], ["G"]),
        ca.Function("fd", [q, qd, tau], [qdd], ["q", "qd", "tau"], ["qdd"]),
    )
