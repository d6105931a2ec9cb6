"""Transverse coordinates, partial feedback linearisation and the transverse linearisation, seed 004
eq. (4.45)-(4.64), for any number of joints n with one passive joint, and a generator ``theta = w^T q`` that is
one joint or a linear combination of them (:class:`~imupipe.dynamics.reduced.VirtualConstraint`).

Coordinates. Let ``e`` be the eliminated joint (``w_e != 0``; the generator itself for a joint generator) and
``O`` the other n-1 joints. The excessive coordinates are ``y = q_O - Phi_O(theta)`` with ``theta = w^T q``
(eq. 4.45 with the seed's ``q_g`` replaced by ``w^T q``). The map ``q -> (theta, y)`` is invertible: with
``w^T Phi(theta) = theta``, ``w^T q = theta`` gives ``q_e = Phi_e(theta) - w_O^T y / w_e``, so

    q = Phi(theta) + E y,   E = I[:, O] - e_e w_O^T / w_e   (n x (n-1), w^T E = 0, E[O] = I),

and, E being constant, ``qd = Phi' thetad + E yd``, ``qdd = Phi' thetadd + Phi'' thetad^2 + E ydd`` (eq.
4.48-4.49: ``L = [E, Phi']``, ``N = Phi'' thetad^2``). For a joint generator ``w = e_g`` and ``E = I[:, O]``, the
seed's choice.

Partial feedback linearisation (eq. 4.52-4.55). ``ydd = (qdd - Phi' thetadd - Phi'' thetad^2)_O`` with
``thetadd = w^T qdd``, i.e. ``ydd = S qdd - Phi_O'' thetad^2`` with ``S = I[O, :] - Phi_O' w^T``; with
``qdd = M^-1 (B u - C qd - G)``:

    ydd = K u + R,   K = S M^-1 B,   R = -S M^-1 (C qd + G) - Phi_O'' thetad^2,   u = K^-1 (v - R) => ydd = v.

Transverse linearisation (eq. 4.58-4.64). The passive row ``P = B_perp rnea(q, qd, qdd) = 0`` gives (eq. 4.58)
``alpha thetadd + beta thetad^2 + gamma = W`` with ``W = alpha thetadd + beta thetad^2 + gamma - P``, zero at
``y = yd = v = 0``. With ``(theta, thetad, thetadd)`` held, ``dq/dy = E``, ``dqd/dyd = E`` and ``dqdd/dv = E``, so
exactly, on the orbit (eq. 4.61),

    g_y = -B_perp dtau/dq E,   g_yd = -B_perp dtau/dqd E,   g_v = -B_perp M E     (Pinocchio RNEA derivatives),

and with ``x_perp = [I, y, yd]`` (eq. 4.59, ``I`` of ``(theta, thetad) = (w^T q, w^T qd)``), eq. (4.43) linearised
gives (4.62)-(4.64): ``a11 = -2 thetad beta/alpha``, ``a12 = 2 thetad g_y/alpha``, ``a13 = 2 thetad g_yd/alpha``
(the seed prints g_y for a13), ``b1 = 2 thetad g_v/alpha``. ``alpha, beta, gamma`` depend only on the path
``Phi`` (eq. 4.38), so a combination generator changes nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from imupipe.errors import ModelError

from .model import PlanarModel
from .orbit import Orbit
from .reduced import VirtualConstraint


@dataclass(frozen=True, eq=False)
class TransverseSystem:
    """``d/dt x_perp = A(t) x_perp + B(t) v`` along ``orbit`` (eq. 4.62) plus the maps to and from the full state.

    Attributes:
        model: The planar model.
        vhc: The virtual constraint ``q = Phi(theta)``.
        orbit: The nominal solution ``theta*(t)`` (``A``, ``B`` are T-periodic for a periodic orbit).
    """

    model: PlanarModel
    vhc: VirtualConstraint
    orbit: Orbit
    _last: list = field(default_factory=list, init=False, repr=False, compare=False)
    _embedding: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_embedding", self.vhc.embedding())

    @property
    def n_states(self) -> int:
        """Dimension 2n - 1 of the transverse state ``x_perp = [I, y, ydot]``."""
        return 2 * self.model.n - 1

    @property
    def n_inputs(self) -> int:
        """Number of inputs n - 1 (the actuated joints)."""
        return self.model.n - 1

    @property
    def period_s(self) -> float:
        """Period of the orbit (duration of a finite motion) [s]."""
        return self.orbit.period_s

    # ----- linearisation -----------------------------------------------------------------------------------
    def g_terms(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(g_y, g_yd, g_v)`` (each (n-1,)) on the orbit at time ``t`` (eq. 4.61), exact."""
        return self._g_terms(*self.orbit.state(t))

    def _g_terms(self, th: float, thd: float, thdd: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phi, dphi, ddphi = self.vhc.phi012(th)
        dtau_dq, dtau_dv, mass = self.model.inverse_dynamics_derivatives(
            phi, dphi * thd, dphi * thdd + ddphi * thd**2
        )
        p, emb = self.model.passive_index, self._embedding
        return -(dtau_dq[p] @ emb), -(dtau_dv[p] @ emb), -(mass[p] @ emb)

    def matrices(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(A(t), B(t))``, shapes (2n-1, 2n-1) and (2n-1, n-1) (eq. 4.63-4.64).

        The last evaluation is cached, so ``A(t)`` followed by ``B(t)`` costs one evaluation.
        """
        cache = self._last
        if cache and cache[0] == t:
            return cache[1].copy(), cache[2].copy()
        a, b = self._matrices(t)
        cache[:] = [t, a, b]
        return a.copy(), b.copy()

    def _matrices(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        m = self.n_inputs
        th, thd, thdd = self.orbit.state(t)  # once: g_terms(t) would evaluate it again
        alpha, beta, _ = self.orbit.reduced.coefficients(th)
        g_y, g_yd, g_v = self._g_terms(th, thd, thdd)
        k = 2.0 * thd / alpha
        a = np.zeros((2 * m + 1, 2 * m + 1))
        a[0, 0] = -k * beta
        a[0, 1 : m + 1] = k * g_y
        a[0, m + 1 :] = k * g_yd
        a[1 : m + 1, m + 1 :] = np.eye(m)
        b = np.zeros((2 * m + 1, m))
        b[0] = k * g_v
        b[m + 1 :] = np.eye(m)
        return a, b

    def matrices_batch(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(A(t), B(t))`` at every time of ``t_s`` (K,): shapes (K, 2n-1, 2n-1) and (K, 2n-1, n-1).

        The same quantities as :meth:`matrices` (eq. 4.61-4.64), evaluated in one pass: the orbit's dense
        output and ``Phi, Phi', Phi''`` are vectorised over the batch and each time costs one ``crba``, one
        ``rnea``, one gravity and one ``computeRNEADerivatives`` call (the scalar path evaluates ``alpha``,
        ``beta``, ``gamma`` twice). The last batch is cached, so ``A`` then ``B`` of one batch
        (:meth:`batch_coefficients`) cost one evaluation.
        """
        import pinocchio as pin

        ts = np.asarray(t_s, dtype=float).ravel()
        cache = self._last
        if (
            len(cache) == 4
            and cache[3] is not None
            and cache[3].shape == ts.shape
            and np.array_equal(cache[3], ts)
        ):
            return cache[1].copy(), cache[2].copy()
        orbit, vhc, model = self.orbit, self.vhc, self.model
        m, p, emb = self.n_inputs, model.passive_index, self._embedding
        tw = np.mod(ts, orbit.period_s) if orbit.kind == "periodic" else np.clip(ts, 0.0, orbit.period_s)
        x = np.asarray(orbit._dense(tw)).reshape(2, -1)
        th, thd = x[0], x[1]
        coef = vhc._derivatives  # type: ignore[attr-defined]
        phis = []
        for d in range(3):
            c = coef[d]
            phis.append(np.vander(th, c.shape[1], increasing=True) @ c.T)  # (K, n)
        phi, dphi, ddphi = phis
        pm, data = model.pin_model, model._data  # type: ignore[attr-defined]
        k_n = ts.size
        alpha, beta = np.empty(k_n), np.empty(k_n)
        g_y, g_yd, g_v = np.empty((k_n, m)), np.empty((k_n, m)), np.empty((k_n, m))
        for i in range(k_n):
            q, dq, ddq = phi[i], dphi[i], ddphi[i]
            gravity = float(pin.computeGeneralizedGravity(pm, data, q)[p])
            mm = np.array(pin.crba(pm, data, q))
            mrow = np.concatenate([mm[:p, p], mm[p, p:]])  # row p of the symmetric M (upper triangle stored)
            a_i = float(mrow @ dq)
            b_i = float(pin.rnea(pm, data, q, dq, ddq)[p]) - gravity
            thdd = -(b_i * thd[i] ** 2 + gravity) / a_i if a_i != 0.0 else float("inf")
            dtq, dtv, mass = pin.computeRNEADerivatives(
                pm, data, q, dq * thd[i], dq * thdd + ddq * thd[i] ** 2
            )
            dtq, dtv, mass = np.asarray(dtq), np.asarray(dtv), np.asarray(mass)
            mrow = np.concatenate([mass[:p, p], mass[p, p:]])
            alpha[i], beta[i] = a_i, b_i
            g_y[i], g_yd[i], g_v[i] = -(dtq[p] @ emb), -(dtv[p] @ emb), -(mrow @ emb)
        k = 2.0 * thd / alpha
        a = np.zeros((k_n, 2 * m + 1, 2 * m + 1))
        a[:, 0, 0] = -k * beta
        a[:, 0, 1 : m + 1] = k[:, None] * g_y
        a[:, 0, m + 1 :] = k[:, None] * g_yd
        a[:, 1 : m + 1, m + 1 :] = np.eye(m)
        b = np.zeros((k_n, 2 * m + 1, m))
        b[:, 0] = k[:, None] * g_v
        b[:, m + 1 :] = np.eye(m)
        cache[:] = [None, a, b, ts.copy()]
        return a.copy(), b.copy()

    def batch_coefficients(
        self,
    ) -> tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]:
        """Vectorised ``(A, B)``: callables ``t (K,) -> (K, ., .)`` for ``LQRProblem(..., vectorised=True)``."""
        return (lambda ts: self.matrices_batch(ts)[0]), (lambda ts: self.matrices_batch(ts)[1])

    def A(self, t: float) -> np.ndarray:
        """A(t) of the transverse linearisation ``x_perp' = A(t) x_perp + B(t) v`` (seed 004 eq. 4.55)."""
        return self.matrices(t)[0]

    def B(self, t: float) -> np.ndarray:
        """B(t) of the transverse linearisation (seed 004 eq. 4.55)."""
        return self.matrices(t)[1]

    def sample(self, t_s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, A, B)`` on ``t_s`` (default: the orbit's grid): shapes (N,), (N, 2n-1, 2n-1), (N, 2n-1, n-1)
        (:meth:`matrices_batch`)."""
        t = self.orbit.t_s if t_s is None else np.asarray(t_s, float)
        a, b = self.matrices_batch(t)
        return t, a, b

    # ----- coordinates and feedback ------------------------------------------------------------------------
    def coordinates(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``x_perp = [I(theta, thetad), y, yd]`` (2n-1,) of a full state (eq. 4.59)."""
        others = list(self.vhc.other_indices)
        th, thd = float(self.vhc.theta(q)), float(self.vhc.theta(qd))
        y = np.asarray(q, float)[others] - self.vhc.phi(th)[others]
        yd = np.asarray(qd, float)[others] - self.vhc.phi(th, 1)[others] * thd
        return np.concatenate([[float(self.orbit.integral.value(th, thd))], y, yd])

    def phase(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Orbit time ``tau`` [s] of the point of the orbit nearest to ``(theta, thetad)`` in the phase plane:
        the moving Poincare section through a full state (seed 004 Sec. 4.5.3)."""
        p = np.array([self.vhc.theta(q), self.vhc.theta(qd)], float)
        o = self.orbit
        d2 = (o.theta - p[0]) ** 2 + (o.thetadot - p[1]) ** 2
        i = int(np.argmin(d2))
        dt = o.t_s[1] - o.t_s[0]

        def dist2(t: float) -> float:
            th, thd, _ = o.state(t)
            return (th - p[0]) ** 2 + (thd - p[1]) ** 2

        res = minimize_scalar(
            dist2, bounds=(o.t_s[i] - dt, o.t_s[i] + dt), method="bounded", options={"xatol": 1e-12}
        )
        return o.wrap(float(res.x))

    def transverse_state(self, q: np.ndarray, qd: np.ndarray) -> tuple[float, np.ndarray]:
        """``(tau, x_perp)`` of a full state ``(q, qd)``."""
        return self.phase(q, qd), self.coordinates(q, qd)

    def periodic_feedback(
        self, gain: Callable[[float], np.ndarray]
    ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """``v(q, qd) = gain(tau) x_perp`` with ``tau`` the phase of the state (e.g. a periodic LQR gain
        ``K(t)`` of shape (n-1, 2n-1) evaluated on the moving Poincare section)."""

        def v(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
            tau, x = self.transverse_state(q, qd)
            return np.asarray(gain(tau)) @ x

        return v

    def pfl_terms(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(K, R)`` of ``ydd = K u + R`` (eq. 4.52-4.54), shapes (n-1, n-1) and (n-1,)."""
        model, vhc, others = self.model, self.vhc, list(self.vhc.other_indices)
        th, thd = float(vhc.theta(q)), float(vhc.theta(qd))
        s = np.eye(model.n)[others] - np.outer(vhc.phi(th, 1)[others], vhc.theta_weights)
        minv = model.M_inverse(q)
        k = s @ minv @ model.B
        r = -s @ minv @ model.nonlinear_effects(q, qd) - self.vhc.phi(th, 2)[others] * thd**2
        return k, r

    def feedback_torque(self, q: np.ndarray, qd: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Actuator efforts ``u = K^-1 (v - R)`` (n-1,) that give ``ydd = v`` (eq. 4.55)."""
        k, r = self.pfl_terms(q, qd)
        try:
            return np.linalg.solve(k, np.asarray(v, float) - r)
        except np.linalg.LinAlgError as err:
            raise ModelError("partial feedback linearisation: K(y, theta) is singular at this state") from err


def transverse_linearisation(model: PlanarModel, vhc: VirtualConstraint, orbit: Orbit) -> TransverseSystem:
    """Build the transverse linearisation of ``model`` under ``vhc`` along ``orbit`` (eq. 4.59-4.64)."""
    if tuple(vhc.joint_names) != model.joint_names:
        raise ModelError("transverse linearisation: the VHC and the model name different joints")
    ovhc = orbit.reduced.vhc
    if (
        ovhc.generator != vhc.generator
        or not np.array_equal(ovhc.theta_weights, vhc.theta_weights)
        or ovhc.eliminated != vhc.eliminated
        or ovhc.coefficients.shape != vhc.coefficients.shape
        or not np.array_equal(ovhc.coefficients, vhc.coefficients)
    ):
        raise ModelError("transverse linearisation: the orbit solves the reduced dynamics of a different VHC")
    if model.n < 2:
        raise ModelError("transverse linearisation needs n >= 2 joints")
    return TransverseSystem(model, vhc, orbit)
