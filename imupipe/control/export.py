"""The synthesised controller as one casadi Function, exported as self-contained C (seed 004 eq. 4.55, 4.59, 4.76).

``transverse_controller(q, qd) -> (u, tau, x_perp, v)`` writes the whole law of
:class:`~imupipe.control.law.TransverseController` symbolically:

* ``Phi, Phi', Phi''`` of the VHC by Horner's rule on its coefficients;
* ``I(theta, thetad) = thetad^2 - e^{-Psi(theta)} (thetad0^2 - J(theta))`` (eq. 4.40) with ``Psi``, ``J`` the
  orbit's Chebyshev series (Clenshaw's recurrence, argument clipped to ``[-1, 1]``);
* ``tau``: the projection onto the orbit polygon of :class:`OrbitTable` - every segment's clipped projection
  and weighted distance, reduced to the nearest by a chain of ``if_else`` (a table search without indexing);
* ``K(tau)``: casadi's linear interpolant on the gain table;
* ``u = K(y, theta)^-1 (v - R)`` (eq. 4.55) with ``M``, ``C qd``, ``G`` of :func:`symbolic_dynamics`
  (checked against Pinocchio to 1e-10), clipped to the torque limits; with ``mass_scale_input`` the law takes a
  third input, the body's mass scale over the model's ``s`` (the estimate of
  :mod:`imupipe.simulation.mass_estimate`, which the embedded side keeps), and returns ``s K^-1 (v - R)``.

The C (no dependency but libm) is written by :func:`imupipe.pipeline.controller_export.export_controller`
(:func:`imupipe.io.c_export.export_c`); the flat entry point takes ``x = [q, qd]`` (2n) and returns
``y = [u, tau, x_perp, v]`` (:func:`controller_layout`); with ``mass_scale_input``, ``x = [q, qd, mass_scale]``.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from imupipe.control.law import TransverseController
from imupipe.control.symbolic import symbolic_dynamics
from imupipe.control.tables import ChebyshevSeries
from imupipe.errors import ModelError


def aligned_model(pin_model: pin.Model) -> pin.Model:
    """The same chain with every ``*Unaligned`` joint (axis along +x, +y or +z) as Pinocchio's aligned joint.

    :func:`symbolic_dynamics` reads joint types from their short names (``JointModelRY``, ``JointModelPX``) and
    does not take the unaligned joints :func:`~imupipe.dynamics.chain.build_pinocchio_model` creates; for a
    coordinate axis both are the same joint.
    """
    out = pin.Model()
    out.name = pin_model.name
    out.gravity = pin_model.gravity
    for jid in range(1, pin_model.njoints):
        joint = pin_model.joints[jid]
        short = joint.shortname()
        if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
            axis = np.asarray(joint.extract().axis, float).ravel()
            i = int(np.argmax(np.abs(axis)))
            if abs(axis[i] - 1.0) > 1e-12 or np.linalg.norm(np.delete(axis, i)) > 1e-12:
                raise ModelError(
                    f"export: joint {pin_model.names[jid]!r} has axis {axis.tolist()}; the C export"
                    " needs +x, +y or +z"
                )
            kind = "R" if "Revolute" in short else "P"
            new = getattr(pin, f"JointModel{kind}{'XYZ'[i]}")()
        else:
            new = joint
        jid_new = out.addJoint(
            int(pin_model.parents[jid]), new, pin_model.jointPlacements[jid], pin_model.names[jid]
        )
        out.appendBodyToJoint(jid_new, pin_model.inertias[jid], pin.SE3.Identity())
    return out


def _horner(coefficients: np.ndarray, x: ca.SX) -> ca.SX:
    out = ca.SX(float(coefficients[-1]))
    for c in coefficients[-2::-1]:
        out = out * x + float(c)
    return out


def _polyder(coefficients: np.ndarray) -> np.ndarray:
    return coefficients[1:] * np.arange(1, coefficients.size) if coefficients.size > 1 else np.zeros(1)


def _weighted_sum(weights: np.ndarray, x: Any) -> Any:
    """``theta = w^T x`` (casadi SX or MX) over the non-zero weights (a joint generator: the joint's entry)."""
    idx = [int(i) for i in np.flatnonzero(weights)]
    terms = [x[i] if weights[i] == 1.0 else float(weights[i]) * x[i] for i in idx]
    out = terms[0]
    for term in terms[1:]:
        out = out + term
    return out


def _chebyshev(series: ChebyshevSeries, x: ca.SX) -> ca.SX:
    """Clenshaw's recurrence for ``sum_k c_k T_k(u)``, ``u = clip(offset + scale x, -1, 1)``."""
    u = ca.fmin(ca.fmax(series.offset + series.scale * x, -1.0), 1.0)
    b1, b2 = ca.SX(0.0), ca.SX(0.0)
    for c in series.coefficients[:0:-1]:
        b1, b2 = float(c) + 2.0 * u * b1 - b2, b1
    return float(series.coefficients[0]) + u * b1 - b2


def _projection_function(controller: TransverseController, name: str) -> ca.Function:
    """``tau(theta, thetad)``: the nearest foot point on the orbit polygon (same arithmetic as ``OrbitTable``).

    One segment's step is an SX function folded over the table (a loop in the generated C, the segment data a
    constant 6 x (N-1) matrix); ``dist < best`` keeps the first minimum, as ``numpy.argmin`` does.
    """
    table = controller.orbit_table
    w0, w1 = table.weights
    acc, x, seg = ca.SX.sym("acc", 2), ca.SX.sym("x", 2), ca.SX.sym("seg", 6)
    p0, p1, d0, d1, t0, h = (seg[i] for i in range(6))
    den = ca.fmax(w0 * d0 * d0 + w1 * d1 * d1, 1e-300)
    e0, e1 = x[0] - p0, x[1] - p1
    s = ca.fmin(ca.fmax((w0 * e0 * d0 + w1 * e1 * d1) / den, 0.0), 1.0)
    r0, r1 = e0 - s * d0, e1 - s * d1
    dist = w0 * r0 * r0 + w1 * r1 * r1
    closer = dist < acc[0]
    step = ca.Function(
        f"{name}_segment",
        [acc, x, seg],
        [ca.vertcat(ca.if_else(closer, dist, acc[0]), ca.if_else(closer, t0 + s * h, acc[1]))],
    )
    count = table.t_s.size - 1
    data = np.vstack(
        [
            table.theta[:-1],
            table.thetadot[:-1],
            np.diff(table.theta),
            np.diff(table.thetadot),
            table.t_s[:-1],
            np.diff(table.t_s),
        ]
    )
    folded = step.fold(count)
    th, thd = ca.MX.sym("theta"), ca.MX.sym("thetadot")
    final = folded(ca.DM([1e300, 0.0]), ca.repmat(ca.vertcat(th, thd), 1, count), ca.DM(data))
    return ca.Function(f"{name}_tau", [th, thd], [final[1, -1]], ["theta", "thetadot"], ["tau"])


def controller_function(
    controller: TransverseController, name: str = "transverse_controller", *, mass_scale_input: bool = False
) -> ca.Function:
    """The controller as ``Function(name, [q, qd], [u, tau, x_perp, v])`` (see the module docstring).

    Args:
        controller: The synthesised controller.
        name: The Function's (and the C entry point's) name.
        mass_scale_input: Take a third input ``mass_scale`` [-] (the body's masses over the model's, 1: the
            model) and scale the torque by it, as :meth:`TransverseController.evaluate` does with
            ``mass_scale``.
    """
    system = controller.system
    model, vhc = system.model, system.vhc
    n, w = model.n, vhc.theta_weights
    others, act = list(vhc.other_indices), list(model.actuated_indices)
    q, qd, tau = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("tau")
    th, thd = _weighted_sum(w, q), _weighted_sum(w, qd)
    coeffs = vhc.coefficients
    phi = [_horner(c, th) for c in coeffs]
    dphi = [_horner(_polyder(c), th) for c in coeffs]
    ddphi = [_horner(_polyder(_polyder(c)), th) for c in coeffs]
    y = ca.vertcat(*[q[i] - phi[i] for i in others])
    yd = ca.vertcat(*[qd[i] - dphi[i] * thd for i in others])
    thd0 = float(controller.integral_of_motion.thetadot0)
    integral = thd**2 - ca.exp(-_chebyshev(controller.psi, th)) * (thd0**2 - _chebyshev(controller.j, th))
    x_perp = ca.vertcat(integral, y, yd)
    table = controller.gain_table
    m, k = table.gains.shape[1:]
    interp = ca.interpolant(f"{name}_K", "linear", [table.t_s.tolist()], table.flat_values().ravel().tolist())
    gain = ca.reshape(interp(tau), k, m).T
    v = gain @ x_perp
    dyn = symbolic_dynamics(aligned_model(model.pin_model))
    s = ca.SX.zeros(n - 1, n)
    for row, i in enumerate(others):  # S = I[O, :] - Phi_O' w^T
        s[row, i] = 1.0
        for j in (int(k) for k in np.flatnonzero(w)):
            s[row, j] = s[row, j] - (dphi[i] if w[j] == 1.0 else float(w[j]) * dphi[i])
    s_minv = ca.solve(dyn.M(q), s.T).T  # S M^-1 (M symmetric)
    k_mat = ca.horzcat(*[s_minv[:, j] for j in act])
    r = -s_minv @ (dyn.C_qd(q, qd) + dyn.G(q)) - ca.vertcat(*[ddphi[i] for i in others]) * thd**2
    scale = ca.SX.sym("mass_scale")
    u = scale * ca.solve(k_mat, v - r)
    limits = controller.torque_limit_nm
    u = ca.vertcat(
        *[
            ca.fmin(ca.fmax(u[i], -float(lim)), float(lim)) if np.isfinite(lim) else u[i]
            for i, lim in enumerate(limits)
        ]
    )
    law = ca.Function(f"{name}_law", [q, qd, tau, scale], [u, x_perp, v])
    qm, qdm, sm = ca.MX.sym("q", n), ca.MX.sym("qd", n), ca.MX.sym("mass_scale")
    tau_m = _projection_function(controller, name)(_weighted_sum(w, qm), _weighted_sum(w, qdm))
    u_m, xp_m, v_m = law(qm, qdm, tau_m, sm if mass_scale_input else 1.0)
    inputs, names = (
        ([qm, qdm, sm], ["q", "qd", "mass_scale"]) if mass_scale_input else ([qm, qdm], ["q", "qd"])
    )
    return ca.Function(name, inputs, [u_m, tau_m, xp_m, v_m], names, ["u", "tau", "x_perp", "v"])


def controller_layout(
    controller: TransverseController, *, mass_scale_input: bool = False
) -> dict[str, list[list[object]]]:
    """The flat interface of :func:`controller_function`: ``{"inputs": [...], "outputs": [...]}``, each a list of
    ``[name, size]`` in order (``x = [q, qd]`` or ``[q, qd, mass_scale]``, ``y = [u, tau_s, x_perp, v]``)."""
    n, m, k = controller.system.model.n, controller.system.n_inputs, controller.system.n_states
    return {
        "inputs": [["q", n], ["qd", n]] + ([["mass_scale", 1]] if mass_scale_input else []),
        "outputs": [["u", m], ["tau_s", 1], ["x_perp", k], ["v", m]],
    }


def controller_manifest(
    controller: TransverseController, name: str, *, mass_scale_input: bool = False
) -> dict[str, Any]:
    """What an exported controller's ``NAME.json`` says: entry point, layout, joints, generator, table size."""
    return {
        "name": name,
        "entry_point": f"int {name}_eval(const double* x, double* y)",
        "layout": controller_layout(controller, mass_scale_input=mass_scale_input),
        "joints": list(controller.system.model.joint_names),
        "generator": controller.system.vhc.generator,
        "generator_weights": controller.system.vhc.weights_by_joint(),
        "actuated_joints": list(controller.actuated_joints),
        "kind": controller.kind,
        "period_s": controller.period_s,
        "table_points": int(controller.gain_table.t_s.size),
    }
