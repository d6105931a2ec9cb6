"""The transverse-linearisation controller, seed 004 eq. (4.45)-(4.76) and Sec. 4.5.3.

Given a full state ``(q, qd)`` of the planar model:

1. ``tau``: the orbit time of the state's projection onto the orbit in the generator's phase plane (the moving
   Poincare section, Sec. 4.5.3), by :class:`OrbitTable` (a polygon through uniform samples, weighted distance,
   warm-started from the previous ``tau`` so it stays continuous in time);
2. ``x_perp = [I(theta, thetad), y, yd]`` (eq. 4.59) with ``theta = w^T q`` (a joint or a combination of joints,
   :mod:`imupipe.dynamics.transverse`), ``I`` the integral of motion (eq. 4.40, on a domain wider than the
   orbit's, :func:`~imupipe.control.synthesis.wide_integral`) and ``y = q_O - Phi_O(theta)`` (eq. 4.45);
3. ``v = K(tau) x_perp`` (eq. 4.76, ``K = -R^-1 B^T P``: the Riccati convention of :mod:`imupipe.control.riccati`),
   ``K(tau)`` interpolated linearly in a :class:`GainTable`;
4. ``u = K(y, theta)^-1 [v - R(y, theta, yd, thetad)]`` (eq. 4.55), exactly, from Pinocchio's ``M^-1`` and
   ``C qd + G`` (:meth:`TransverseController.pfl_terms`, the terms of :meth:`TransverseSystem.pfl_terms`), then
   clipped to the torque limits per actuated joint.

A closed orbit takes the stabilising periodic Riccati solution (eq. 4.74-4.75); a finite (rest-to-rest) motion
the finite-horizon solution with a terminal weight (eq. 4.70-4.72) - the same controller interface.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from imupipe.control.riccati_solution import FiniteHorizonRiccatiSolution, PeriodicRiccatiSolution
from imupipe.control.tables import ChebyshevSeries, GainTable, OrbitTable
from imupipe.dynamics.integral import IntegralOfMotion
from imupipe.dynamics.transverse import TransverseSystem
from imupipe.errors import ModelError, SimulationError

__all__ = ["ChebyshevSeries", "ControlOutput", "GainTable", "OrbitTable", "TransverseController"]


@dataclass(frozen=True)
class ControlOutput:
    """One evaluation of the controller.

    Attributes:
        tau_s: Orbit time of the state's projection [s].
        x_perp: Transverse state ``[I, y, yd]`` (2n-1,) (eq. 4.59).
        v: Transverse input ``K(tau) x_perp`` (n-1,) (eq. 4.76).
        u_unsaturated: ``K(y, theta)^-1 (v - R)`` per actuated joint (n-1,) [N m or N] (eq. 4.55).
        u: ``u_unsaturated`` clipped to the torque limits (n-1,).
    """

    tau_s: float
    x_perp: np.ndarray
    v: np.ndarray
    u_unsaturated: np.ndarray
    u: np.ndarray

    @property
    def saturated(self) -> bool:
        """True when the torque limit clipped any component of ``u``."""
        return bool(np.any(self.u != self.u_unsaturated))


@dataclass(frozen=True, eq=False)
class TransverseController:
    """The synthesised controller (see the module docstring); build it with :func:`synthesise_controller`.

    Attributes:
        system: The transverse linearisation (model, VHC, orbit) it was designed on.
        kind: ``"periodic"`` or ``"finite_horizon"``.
        orbit_table: Phase-plane samples for the projection ``tau(x)``.
        gain_table: ``K(tau)`` samples.
        torque_limit_nm: Saturation per actuated joint (n-1,) [N m, N for prismatic]; inf = none.
        riccati: The Riccati solution the gains come from.
        riccati_solve_time_s: Wall time of the Riccati solve [s].
        Q: State weight (2n-1, 2n-1); R: input weight (n-1, n-1).
        integral_of_motion: ``I(.; theta0, thetad0)`` (eq. 4.40) on a domain wider than the orbit's own (see
            :func:`~imupipe.control.synthesis.wide_integral`), so perturbed states keep a transverse coordinate.
    """

    system: TransverseSystem
    kind: str
    orbit_table: OrbitTable
    gain_table: GainTable
    torque_limit_nm: np.ndarray
    riccati: PeriodicRiccatiSolution | FiniteHorizonRiccatiSolution
    riccati_solve_time_s: float
    Q: np.ndarray
    R: np.ndarray
    integral_of_motion: IntegralOfMotion
    psi: ChebyshevSeries = field(init=False, repr=False)
    j: ChebyshevSeries = field(init=False, repr=False)
    _indices: tuple[int, list[int], list[int]] = field(init=False, repr=False)
    _selector: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        integral = self.integral_of_motion
        vhc, model = self.system.vhc, self.system.model
        others = list(vhc.other_indices)
        object.__setattr__(self, "_indices", (vhc.eliminated_index, others, list(model.actuated_indices)))
        object.__setattr__(self, "_selector", np.eye(model.n)[others])
        object.__setattr__(self, "psi", ChebyshevSeries.from_numpy(integral.psi_series))
        object.__setattr__(self, "j", ChebyshevSeries.from_numpy(integral.j_series))

    @property
    def period_s(self) -> float:
        """Period of the orbit (duration of a finite motion) [s]."""
        return self.system.period_s

    @property
    def actuated_joints(self) -> tuple[str, ...]:
        """Names of the actuated joints, in the order of ``u``."""
        names = self.system.model.joint_names
        return tuple(names[i] for i in self.system.model.actuated_indices)

    def gain(self, tau: float) -> np.ndarray:
        """``K(tau)`` (n-1, 2n-1) as implemented (the table)."""
        return self.gain_table(tau)

    def integral(self, theta: float, thetadot: float) -> float:
        """``I(theta, thetad)`` (eq. 4.40) from the orbit's integral of motion."""
        lo, hi = self.integral_of_motion.domain
        if not lo - 1e-9 <= theta <= hi + 1e-9:
            raise SimulationError(
                f"controller: {self.system.vhc.generator} = {theta:.6g} rad left the domain [{lo:.6g}, {hi:.6g}]"
                " rad of the integral of motion: the state is too far from the orbit for this controller"
            )
        thd0 = self.integral_of_motion.thetadot0
        return thetadot**2 - float(np.exp(-self.psi(theta))) * (thd0**2 - self.j(theta))

    def transverse_state(
        self, q: np.ndarray, qd: np.ndarray, tau_prev: float | None = None
    ) -> tuple[float, np.ndarray]:
        """``(tau, x_perp)`` of a full state (Sec. 4.5.3, eq. 4.59)."""
        vhc = self.system.vhc
        others = self._indices[1]
        th, thd = float(vhc.theta(q)), float(vhc.theta(qd))
        tau = self.orbit_table.project(th, thd, tau_prev)
        y = np.asarray(q, float)[others] - vhc.phi(th)[others]
        yd = np.asarray(qd, float)[others] - vhc.phi(th, 1)[others] * thd
        return tau, np.concatenate([[self.integral(th, thd)], y, yd])

    def evaluate(
        self, q: np.ndarray, qd: np.ndarray, tau_prev: float | None = None, mass_scale: float = 1.0
    ) -> ControlOutput:
        """The whole control law at ``(q, qd)`` (eq. 4.55, 4.59, 4.76).

        Args:
            q: Joint positions (n,) [rad or m].
            qd: Joint rates (n,) [rad/s or m/s].
            tau_prev: The previous projection (warm start) [s]; None: the whole orbit.
            mass_scale: The body's segment masses over the model's, as estimated
                (:mod:`imupipe.simulation.mass_estimate`) [-]: ``u = s K^-1 (v - R)``, the exact partial feedback
                linearisation of a plant whose every mass (and inertia) is ``s`` times the model's; 1: the model.
        """
        tau, x_perp = self.transverse_state(q, qd, tau_prev)
        v = self.gain_table(tau) @ x_perp
        k, r = self.pfl_terms(np.asarray(q, float), np.asarray(qd, float))
        try:
            u_raw = float(mass_scale) * np.linalg.solve(k, v - r)
        except np.linalg.LinAlgError as err:
            raise ModelError(
                f"controller: K(y, theta) of eq. 4.55 is singular at q = {np.round(q, 6).tolist()}"
            ) from err
        u = np.clip(u_raw, -self.torque_limit_nm, self.torque_limit_nm)
        return ControlOutput(tau, x_perp, v, u_raw, u)

    def pfl_terms(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(K, R)`` of ``ydd = K u + R`` (eq. 4.52-4.54) from Pinocchio's ``M^-1`` and ``C qd + G``.

        ``S = I[O, :] - Phi_O' w^T``, ``K = S M^-1 B``, ``R = -S M^-1 (C qd + G) - Phi_O'' thetad^2`` with
        ``theta = w^T q`` (the same terms as :meth:`TransverseSystem.pfl_terms`, with the index arrays computed
        once).
        """
        model, vhc = self.system.model, self.system.vhc
        _, others, act = self._indices
        th, thd = float(vhc.theta(q)), float(vhc.theta(qd))
        s = self._selector - np.outer(vhc.phi(th, 1)[others], vhc.theta_weights)
        s_minv = s @ model.M_inverse(q)
        return s_minv[:, act], -s_minv @ model.nonlinear_effects(q, qd) - vhc.phi(th, 2)[others] * thd**2

    def offset_rates(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``yd = qd_O - Phi_O'(theta) thetad`` (n-1,) of a full state (eq. 4.45, 4.59) [rad/s or m/s]."""
        vhc = self.system.vhc
        others = self._indices[1]
        th, thd = float(vhc.theta(q)), float(vhc.theta(qd))
        return np.asarray(qd, float)[others] - vhc.phi(th, 1)[others] * thd

    def offset_acceleration(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """``ydd`` (n-1,) of a full state with accelerations ``qdd`` (n,): ``S qdd - Phi_O'' thetad^2``
        (the second derivative of ``y = q_O - Phi_O(theta)``, eq. 4.45, 4.52)."""
        vhc = self.system.vhc
        others = self._indices[1]
        th, thd = float(vhc.theta(q)), float(vhc.theta(qd))
        s = self._selector - np.outer(vhc.phi(th, 1)[others], vhc.theta_weights)
        return s @ np.asarray(qdd, float) - vhc.phi(th, 2)[others] * thd**2

    def __call__(self, q: np.ndarray, qd: np.ndarray, tau_prev: float | None = None) -> np.ndarray:
        """Actuator efforts ``u`` (n-1,) at ``(q, qd)``."""
        return self.evaluate(q, qd, tau_prev).u

    @cached_property
    def sampled_system(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, A, B)`` of eq. 4.62 at the table grid and its midpoints: (2N-1,), (2N-1, k, k), (2N-1, k, m)."""
        return self._sampled(1)

    def _sampled(self, substeps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, A, B)`` at ``2 substeps`` equal parts of every table interval (2 substeps (N-1) + 1 points)."""
        t = self.gain_table.t_s
        w = np.arange(2 * substeps) / (2 * substeps)
        fine = np.concatenate([(t[:-1, None] + w[None, :] * np.diff(t)[:, None]).ravel(), t[-1:]])
        return self.system.sample(fine)

    def _monodromy(self, closed_loop: bool, substeps: int) -> np.ndarray:
        _, a, b = self.sampled_system if substeps == 1 else self._sampled(substeps)
        g = self.gain_table.gains
        n_int = g.shape[0] - 1
        if closed_loop:
            w = (np.arange(2 * substeps) / (2 * substeps))[None, :, None, None]
            gains = ((1.0 - w) * g[:-1, None] + w * g[1:, None]).reshape(-1, *g.shape[1:])
            a = a + b @ np.concatenate([gains, g[-1:]])
        x = np.eye(a.shape[1])
        h = np.repeat(np.diff(self.gain_table.t_s) / substeps, substeps)
        for j in range(n_int * substeps):
            a0, am, a1 = a[2 * j], a[2 * j + 1], a[2 * j + 2]
            k1 = a0 @ x
            k2 = am @ (x + 0.5 * h[j] * k1)
            k3 = am @ (x + 0.5 * h[j] * k2)
            k4 = a1 @ (x + h[j] * k3)
            x = x + h[j] / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    def monodromy(self, closed_loop: bool = True, rtol: float = 1e-4, max_substeps: int = 16) -> np.ndarray:
        """Transition matrix over ``[0, T]`` of ``x' = (A + B K_table) x`` (or ``x' = A x``), (k, k).

        Classical RK4 with ``s`` steps per table interval (``K_table`` is linear inside each interval, so RK4
        keeps its order), ``A``, ``B`` sampled at the steps. ``s`` starts at 1 and doubles until two successive
        results agree to ``rtol`` (of the largest entry) or ``s = max_substeps``: on an orbit where ``A(t)``
        varies faster than the table resolves (large ``beta/alpha``), one step per interval is not the
        transition matrix (the open-loop ``I``-multiplier then drifts from 1, the two closed-loop computations
        disagree).
        """
        x = self._monodromy(closed_loop, 1)
        s = 1
        while s < max_substeps:
            s *= 2
            nxt = self._monodromy(closed_loop, s)
            done = float(np.max(np.abs(nxt - x))) <= rtol * max(float(np.max(np.abs(nxt))), 1.0)
            x = nxt
            if done:
                break
        return x

    def closed_loop_multipliers(self) -> np.ndarray:
        """Multipliers of ``x' = (A + B K_table(t)) x`` over one period (eq. 4.69): the gain as implemented.

        For a finite motion: the eigenvalues of the transition matrix over its duration."""
        return np.linalg.eigvals(self.monodromy(True))

    def open_loop_multipliers(self) -> np.ndarray:
        """Multipliers of ``x' = A(t) x`` over one period (or the finite motion's duration)."""
        return np.linalg.eigvals(self.monodromy(False))
