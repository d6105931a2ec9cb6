"""The passive row of the reduced dynamics (seed 004 eq. 4.38) written symbolically in casadi by a recursive
Newton-Euler pass over a Pinocchio model's numbers (joint placements, axes, inertias, gravity).

A few hundred operations for human4, where the Lagrangian ``M`` and ``C qd`` of
:func:`imupipe.control.symbolic.symbolic_dynamics` take thousands: the exact Hessians of an optimisation over
the constraint (:mod:`imupipe.control.feasible`) stay cheap. Checked against Pinocchio in the tests.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from imupipe.dynamics.model import PlanarModel
from imupipe.errors import ModelError


def passive_row_function(model: PlanarModel) -> Any:
    """casadi Function ``(q, Phi', Phi'') -> [alpha; beta; gamma]`` (eq. 4.38) of the passive row.

    ``alpha = (M Phi')_p``, ``beta = (M Phi'' + C(q, Phi') Phi')_p``, ``gamma = G_p`` by a symbolic recursive
    Newton-Euler pass (Featherstone's spatial algebra in each link's frame, Pinocchio's conventions: the same
    joint placements, axes, inertias and gravity) - a few hundred operations, where the Lagrangian of
    :func:`imupipe.control.symbolic.symbolic_dynamics` has thousands, which makes ipopt's exact Hessian cheap.
    Checked against ``ReducedDynamics.coefficients`` (Pinocchio) in the tests.
    """
    import casadi as ca

    pm = model.pin_model
    n = model.n
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    gravity = np.asarray(pm.gravity.linear, float)
    zero = ca.SX.zeros(n)
    p = model.passive_index
    rows = []
    for vel, acc, grav in ((zero, dq, False), (dq, ddq, False), (zero, zero, True)):
        rows.append(_rnea_sx(pm, q, vel, acc, gravity if grav else np.zeros(3))[p])
    return ca.Function("alpha_beta_gamma", [q, dq, ddq], [ca.vertcat(*rows)], ["q", "dphi", "ddphi"], ["abg"])


def _joint_axis(joint: Any) -> tuple[str, np.ndarray]:
    short = joint.shortname().removeprefix("JointModel")
    if short in ("RevoluteUnaligned", "PrismaticUnaligned"):
        axis = np.asarray(joint.extract().axis, float).ravel()
        return ("R" if short.startswith("Revolute") else "P"), axis / np.linalg.norm(axis)
    if len(short) == 2 and short[0] in "RP" and short[1] in "XYZ":
        return short[0], np.eye(3)["XYZ".index(short[1])]
    raise ModelError(f"feasible VHC: joint type {joint.shortname()} is not a 1-DoF revolute/prismatic joint")


def _rnea_sx(pm: Any, q: Any, v: Any, a: Any, gravity: np.ndarray) -> list[Any]:
    """``M(q) a + C(q, v) v + G(q)`` (G with ``gravity``), symbolic, for a serial chain of 1-DoF joints."""
    import casadi as ca

    def rot(axis: np.ndarray, angle: Any) -> Any:
        k = ca.SX(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
        return ca.SX.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)

    nj = int(pm.njoints)
    frames, subspaces = [], []
    w_prev, v_prev = ca.SX.zeros(3), ca.SX.zeros(3)
    aw_prev, av_prev = ca.SX.zeros(3), ca.SX(-gravity)
    forces = []
    for jid in range(1, nj):
        kind, axis = _joint_axis(pm.joints[jid])
        i = int(pm.joints[jid].idx_v)
        placement = pm.jointPlacements[jid]
        r_p, p_p = ca.SX(np.asarray(placement.rotation)), ca.SX(np.asarray(placement.translation).ravel())
        u = ca.SX(axis)
        if kind == "R":
            rmat, pos = r_p @ rot(axis, q[i]), p_p
            s_w, s_v = u, ca.SX.zeros(3)
        else:
            rmat, pos = r_p, p_p + r_p @ u * q[i]
            s_w, s_v = ca.SX.zeros(3), u
        frames.append((rmat, pos))
        subspaces.append((kind, u, i))
        # parent motion -> child frame: w = R^T w_p, v = R^T (v_p + w_p x p)
        w = rmat.T @ w_prev + s_w * v[i]
        lin = rmat.T @ (v_prev + ca.cross(w_prev, pos)) + s_v * v[i]
        sw_q, sv_q = s_w * v[i], s_v * v[i]
        aw = rmat.T @ aw_prev + s_w * a[i] + ca.cross(w, sw_q)
        av = (
            rmat.T @ (av_prev + ca.cross(aw_prev, pos)) + s_v * a[i] + ca.cross(w, sv_q) + ca.cross(lin, sw_q)
        )
        inertia = pm.inertias[jid]
        m, c, ic = (
            float(inertia.mass),
            ca.SX(np.asarray(inertia.lever).ravel()),
            ca.SX(np.asarray(inertia.inertia)),
        )

        def apply(wx: Any, vx: Any, m: float = m, c: Any = c, ic: Any = ic) -> tuple[Any, Any]:
            f = m * (vx - ca.cross(c, wx))
            return f, ic @ wx + ca.cross(c, f)

        f_a, n_a = apply(aw, av)
        f_v, n_v = apply(w, lin)
        forces.append([f_a + ca.cross(w, f_v), n_a + ca.cross(w, n_v) + ca.cross(lin, f_v)])
        w_prev, v_prev, aw_prev, av_prev = w, lin, aw, av
    tau: list[Any] = [None] * (nj - 1)
    for k in range(nj - 2, -1, -1):
        f, nm = forces[k]
        kind, u, i = subspaces[k]
        tau[i] = ca.dot(u, nm) if kind == "R" else ca.dot(u, f)
        if k > 0:
            rmat, pos = frames[k]
            f_par = rmat @ f
            forces[k - 1][0] = forces[k - 1][0] + f_par
            forces[k - 1][1] = forces[k - 1][1] + rmat @ nm + ca.cross(pos, f_par)
    return tau
