"""The transverse-linearisation controller, seed 004 eq. (4.45)-(4.76) and Sec. 4.5.3.

Given a full state ``(q, qd)`` of the planar model:

1. ``tau``: the orbit time of the state's projection onto the orbit in the generator's phase plane (the moving
   Poincare section, Sec. 4.5.3), by :class:`OrbitTable` (a polygon through uniform samples, weighted distance,
   warm-started from the previous ``tau`` so it stays continuous in time);
2. ``x_perp = [I(theta, thetad), y, yd]`` (eq. 4.59) with ``I`` the integral of motion (eq. 4.40, on a domain
   wider than the orbit's, :func:`wide_integral`) and ``y = q_O - Phi_O(theta)`` (eq. 4.45);
3. ``v = K(tau) x_perp`` (eq. 4.76, ``K = -R^-1 B^T P``: the Riccati convention of :mod:`imupipe.control.riccati`),
   ``K(tau)`` interpolated linearly in a :class:`GainTable`;
4. ``u = K(y, theta)^-1 [v - R(y, theta, yd, thetad)]`` (eq. 4.55), exactly, from Pinocchio's ``M^-1`` and
   ``C qd + G`` (:meth:`TransverseController.pfl_terms`, the terms of :meth:`TransverseSystem.pfl_terms`), then
   clipped to the torque limits per actuated joint.

A closed orbit takes the stabilising periodic Riccati solution (eq. 4.74-4.75); a finite (rest-to-rest) motion
the finite-horizon solution with a terminal weight (eq. 4.70-4.72) - the same controller interface.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.polynomial import chebyshev as cheb

from imupipe.control.lqr_problem import LQRProblem, PeriodicLQRProblem
from imupipe.control.riccati import solve_finite_horizon_riccati, solve_periodic_riccati
from imupipe.control.riccati_solution import FiniteHorizonRiccatiSolution, PeriodicRiccatiSolution
from imupipe.dynamics.integral import IntegralOfMotion, integral_of_motion, regular_interval
from imupipe.dynamics.transverse import TransverseSystem
from imupipe.errors import ConfigError, ModelError, SimulationError


@dataclass(frozen=True)
class OrbitTable:
    """The orbit ``(theta*(tau), thetad*(tau))`` sampled on a uniform grid, for the projection ``tau(x)``.

    Attributes:
        t_s: Grid ``(N,)`` [s] from 0 to ``period_s`` (for a periodic orbit the last point closes the curve).
        theta: ``theta*`` at the grid [rad], (N,).
        thetadot: ``thetad*`` at the grid [rad/s], (N,).
        weights: ``(w_theta, w_thetad)`` of the weighted distance [1/rad^2, s^2/rad^2].
        periodic: True for a closed orbit (``tau`` is taken modulo the period in the warm start).
    """

    t_s: np.ndarray
    theta: np.ndarray
    thetadot: np.ndarray
    weights: tuple[float, float]
    periodic: bool

    @staticmethod
    def from_samples(t_s: np.ndarray, theta: np.ndarray, thetadot: np.ndarray, periodic: bool) -> OrbitTable:
        """Table with the default weights ``1 / half-range^2`` of each phase-plane axis."""
        s_th = max(0.5 * float(np.ptp(theta)), 1e-6)
        s_thd = max(0.5 * float(np.ptp(thetadot)), 1e-6)
        return OrbitTable(np.asarray(t_s, float), np.asarray(theta, float), np.asarray(thetadot, float),
                          (1.0 / s_th**2, 1.0 / s_thd**2), periodic)

    @property
    def period_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def segment_projections(self, theta: float, thetadot: float) -> tuple[np.ndarray, np.ndarray]:
        """Weighted squared distance ``(N-1,)`` to every segment and the ``tau`` [s] of each foot point."""
        w0, w1 = self.weights
        d0, d1 = np.diff(self.theta), np.diff(self.thetadot)
        e0, e1 = theta - self.theta[:-1], thetadot - self.thetadot[:-1]
        den = np.maximum(w0 * d0 * d0 + w1 * d1 * d1, 1e-300)
        s = np.clip((w0 * e0 * d0 + w1 * e1 * d1) / den, 0.0, 1.0)
        r0, r1 = e0 - s * d0, e1 - s * d1
        dist2 = w0 * r0 * r0 + w1 * r1 * r1
        tau = self.t_s[:-1] + s * np.diff(self.t_s)
        return dist2, tau

    def project(self, theta: float, thetadot: float, tau_prev: float | None = None,
                window_s: float | None = None) -> float:
        """``tau`` [s] of the orbit point nearest to ``(theta, thetad)`` (Sec. 4.5.3).

        Args:
            theta: Generator angle [rad].
            thetadot: Generator velocity [rad/s].
            tau_prev: Warm start: the previous ``tau`` [s]; the search keeps to segments within ``window_s``
                of it (modulo the period for a closed orbit), so ``tau`` stays continuous in time where the
                orbit comes close to itself. None searches the whole orbit (what the exported C does).
            window_s: Half-width of the warm-start window [s]; default a quarter of the period.
        """
        dist2, tau = self.segment_projections(theta, thetadot)
        if tau_prev is not None:
            half = 0.25 * self.period_s if window_s is None else window_s
            gap = np.abs(tau - tau_prev)
            if self.periodic:
                gap = np.minimum(gap, self.period_s - gap)
            dist2 = np.where(gap <= half, dist2, np.inf)
        return float(tau[int(np.argmin(dist2))])


@dataclass(frozen=True)
class GainTable:
    """``K(tau)`` (eq. 4.76) on a uniform grid, linear interpolation, ``v = K(tau) x_perp``.

    Attributes:
        t_s: Uniform grid ``(N,)`` [s] from 0 to the period/duration.
        gains: ``K`` at the grid, ``(N, m, k)`` (m inputs, k = 2n - 1 transverse states).
    """

    t_s: np.ndarray
    gains: np.ndarray

    def __call__(self, tau: float) -> np.ndarray:
        """``K(tau)`` ``(m, k)``; ``tau`` is clipped to the grid."""
        t = self.t_s
        h = (t[-1] - t[0]) / (t.size - 1)
        s = (min(max(float(tau), float(t[0])), float(t[-1])) - t[0]) / h
        j = min(int(np.floor(s)), t.size - 2)
        w = s - j
        return (1.0 - w) * self.gains[j] + w * self.gains[j + 1]

    def flat_values(self) -> np.ndarray:
        """The gains as one row per grid point, entries ``K[i, j]`` row-major: ``(N, m k)``."""
        return self.gains.reshape(self.gains.shape[0], -1)


@dataclass(frozen=True)
class ChebyshevSeries:
    """``f(x) = sum_k c_k T_k(a + b x)`` (the integral's series, in a form casadi can also evaluate).

    Attributes:
        coefficients: ``c_k`` (K,).
        offset: ``a`` of the affine map of the domain onto ``[-1, 1]``.
        scale: ``b`` of the map.
    """

    coefficients: np.ndarray
    offset: float
    scale: float

    @staticmethod
    def from_numpy(series: cheb.Chebyshev) -> ChebyshevSeries:
        off, scl = series.mapparms()
        return ChebyshevSeries(np.asarray(series.coef, float), float(off), float(scl))

    def __call__(self, x: float) -> float:
        """``f(x)``; ``x`` mapped into ``[-1, 1]`` (clipped: the caller checks the domain)."""
        u = min(max(self.offset + self.scale * x, -1.0), 1.0)
        k = np.arange(self.coefficients.size)
        return float(np.cos(k * np.arccos(u)) @ self.coefficients)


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
            :func:`wide_integral`), so perturbed states keep a transverse coordinate.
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
        object.__setattr__(self, "_indices", (vhc.generator_index, others, list(model.actuated_indices)))
        object.__setattr__(self, "_selector", np.eye(model.n)[others])
        object.__setattr__(self, "psi", ChebyshevSeries.from_numpy(integral.psi_series))
        object.__setattr__(self, "j", ChebyshevSeries.from_numpy(integral.j_series))

    @property
    def period_s(self) -> float:
        return self.system.period_s

    @property
    def actuated_joints(self) -> tuple[str, ...]:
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
                " rad of the integral of motion: the state is too far from the orbit for this controller")
        thd0 = self.integral_of_motion.thetadot0
        return thetadot**2 - float(np.exp(-self.psi(theta))) * (thd0**2 - self.j(theta))

    def transverse_state(self, q: np.ndarray, qd: np.ndarray, tau_prev: float | None = None
                         ) -> tuple[float, np.ndarray]:
        """``(tau, x_perp)`` of a full state (Sec. 4.5.3, eq. 4.59)."""
        vhc = self.system.vhc
        g, others = vhc.generator_index, list(vhc.other_indices)
        th, thd = float(q[g]), float(qd[g])
        tau = self.orbit_table.project(th, thd, tau_prev)
        y = np.asarray(q, float)[others] - vhc.phi(th)[others]
        yd = np.asarray(qd, float)[others] - vhc.phi(th, 1)[others] * thd
        return tau, np.concatenate([[self.integral(th, thd)], y, yd])

    def evaluate(self, q: np.ndarray, qd: np.ndarray, tau_prev: float | None = None) -> ControlOutput:
        """The whole control law at ``(q, qd)`` (eq. 4.55, 4.59, 4.76)."""
        tau, x_perp = self.transverse_state(q, qd, tau_prev)
        v = self.gain_table(tau) @ x_perp
        k, r = self.pfl_terms(np.asarray(q, float), np.asarray(qd, float))
        try:
            u_raw = np.linalg.solve(k, v - r)
        except np.linalg.LinAlgError as err:
            raise ModelError(f"controller: K(y, theta) of eq. 4.55 is singular at q = {np.round(q, 6).tolist()}"
                             ) from err
        u = np.clip(u_raw, -self.torque_limit_nm, self.torque_limit_nm)
        return ControlOutput(tau, x_perp, v, u_raw, u)

    def pfl_terms(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(K, R)`` of ``ydd = K u + R`` (eq. 4.52-4.54) from Pinocchio's ``M^-1`` and ``C qd + G``.

        ``S = E^T - Phi_O' e_g^T``, ``K = S M^-1 B``, ``R = -S M^-1 (C qd + G) - Phi_O'' thetad^2`` (the same
        terms as :meth:`TransverseSystem.pfl_terms`, with the index arrays computed once).
        """
        model, vhc = self.system.model, self.system.vhc
        g, others, act = self._indices
        th, thd = float(q[g]), float(qd[g])
        s = self._selector.copy()
        s[:, g] -= vhc.phi(th, 1)[others]
        s_minv = s @ model.M_inverse(q)
        return s_minv[:, act], -s_minv @ model.nonlinear_effects(q, qd) - vhc.phi(th, 2)[others] * thd**2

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


@dataclass(frozen=True, eq=False)
class ControllerProblem:
    """Everything :func:`synthesise_controller` needs (build it with :func:`build_controller_problem`).

    Attributes:
        system: The transverse linearisation.
        Q: Weight on ``x_perp`` (2n-1, 2n-1); R: weight on ``v`` (n-1, n-1) (eq. 4.70).
        terminal_weight: ``P(T)`` for a finite motion (2n-1, 2n-1) (eq. 4.70); ignored for a closed orbit.
        torque_limit_nm: Saturation per actuated joint (n-1,).
        table_points: Samples of the orbit and gain tables over ``[0, T]``.
        tol: Riccati accuracy (relative).
    """

    system: TransverseSystem
    Q: np.ndarray
    R: np.ndarray
    terminal_weight: np.ndarray
    torque_limit_nm: np.ndarray
    table_points: int
    tol: float

    @property
    def kind(self) -> str:
        return "periodic" if self.system.orbit.kind == "periodic" else "finite_horizon"


def _diag(name: str, values: object, size: int) -> np.ndarray:
    raw = np.atleast_1d(np.asarray(values, float))
    arr = np.diag(raw) if raw.ndim == 1 and raw.size == size else raw
    if arr.shape != (size, size) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"lqr.{name}: expected {size} finite diagonal weights (or a {size}x{size} matrix),"
                          f" got shape {raw.shape}")
    return arr


def build_controller_problem(
    system: TransverseSystem,
    q_weights: object,
    r_weights: object,
    *,
    terminal_weight: object | None = None,
    torque_limit_nm: object | None = None,
    table_points: int = 401,
    tol: float = 1e-8,
) -> ControllerProblem:
    """Validate the weights and limits for ``system``.

    Args:
        system: Transverse linearisation along a periodic or finite orbit.
        q_weights: Diagonal (2n-1 values) or full matrix of ``Q`` on ``x_perp = [I, y, yd]``.
        r_weights: Diagonal (n-1 values) or full matrix of ``R`` on ``v``.
        terminal_weight: ``P(T)`` for a finite motion; default ``Q``.
        torque_limit_nm: Scalar or one value per actuated joint [N m]; None = no saturation.
        table_points: Uniform samples of the orbit/gain tables (>= 16; 401 is ~3 ms apart for T = 1.4 s).
        tol: Relative accuracy of the Riccati solve.
    """
    k, m = system.n_states, system.n_inputs
    q, r = _diag("Q", q_weights, k), _diag("R", r_weights, m)
    s = q if terminal_weight is None else _diag("terminal_weight", terminal_weight, k)
    lim = np.full(m, np.inf) if torque_limit_nm is None else np.asarray(torque_limit_nm, float) * np.ones(m)
    if lim.shape != (m,) or np.any(~(lim > 0)):
        raise ConfigError(f"control.torque_limit_nm: expected a positive value or {m} of them, got {torque_limit_nm}")
    if table_points < 16:
        raise ConfigError(f"control.table_points: expected >= 16, got {table_points}")
    return ControllerProblem(system, q, r, s, lim, int(table_points), float(tol))


def _alpha_keeps_sign(system: TransverseSystem, lo: float, hi: float, step: float = 2e-4) -> bool:
    """True when alpha keeps the sign it has at theta0 on a grid of ``[lo, hi]`` at most ``step`` apart [rad].

    A coarse scan (:func:`~imupipe.dynamics.integral.regular_interval`) misses a pair of close zeros of alpha
    (a thin sliver where alpha dips through zero and back, e.g. where an extrapolated VHC winds a joint round).
    """
    reduced, theta0 = system.orbit.reduced, system.orbit.theta0
    a0 = np.sign(reduced.alpha(theta0))
    grid = np.linspace(lo, hi, max(int(np.ceil((hi - lo) / step)) + 1, 2))
    return all(np.sign(reduced.alpha(float(t))) == a0 for t in grid)


def wide_integral(system: TransverseSystem, margin: float = 1.0) -> IntegralOfMotion:
    """The orbit's integral of motion on ``[min - m w, max + m w]`` (``w`` the orbit's theta range), kept to at
    most half-way to the nearest ``alpha = 0`` (a pole of ``beta/alpha``, ``gamma/alpha``).

    :func:`~imupipe.dynamics.orbit.integrate_orbit` builds ``I`` with a 25 % margin; a perturbed start of a
    multi-joint model can swing further before the loop pulls it back. The wider domain is used only when alpha
    keeps its sign on a fine grid of it and its series converge as well as the orbit's own (otherwise a pole
    inside, or a non-converged Chebyshev series, makes ``I`` garbage even on the orbit); the margin is halved
    until both hold, else the orbit's own integral is kept.
    """
    orbit = system.orbit
    th_min, th_max = float(orbit.theta.min()), float(orbit.theta.max())
    width = max(th_max - th_min, 1e-3)
    lo_reg, hi_reg = regular_interval(orbit.reduced, orbit.theta0, th_min - 4 * width, th_max + 4 * width)
    own = orbit.integral
    tail_ok = max(10.0 * own.series_tail, 1e-12)
    m = margin
    for _ in range(4):
        lo = th_min - min(m * width, 0.5 * (th_min - lo_reg))
        hi = th_max + min(m * width, 0.5 * (hi_reg - th_max))
        if lo >= own.domain[0] and hi <= own.domain[1]:
            return own
        if _alpha_keeps_sign(system, lo, hi):
            wide = integral_of_motion(orbit.reduced, orbit.theta0, orbit.thetadot0, (lo, hi))
            if wide.series_tail <= tail_ok:
                return wide
        m *= 0.5
    return own


def synthesise_controller(problem: ControllerProblem) -> TransverseController:
    """Solve the Riccati equation for ``problem`` and tabulate the orbit and ``K(tau)`` (eq. 4.70-4.76).

    Raises:
        NotStabilisableError: the periodic pair ``(A, B)`` is not stabilisable (from the solver).
        RiccatiNotConverged: the requested accuracy is not reached (from the solver).
    """
    system = problem.system
    period = system.period_s
    start = time.perf_counter()
    riccati: PeriodicRiccatiSolution | FiniteHorizonRiccatiSolution
    if problem.kind == "periodic":
        lqr: LQRProblem = PeriodicLQRProblem(system.A, system.B, problem.Q, problem.R, period=period)
        riccati = solve_periodic_riccati(lqr, tol=problem.tol)  # type: ignore[arg-type]
    else:
        lqr = LQRProblem(system.A, system.B, problem.Q, problem.R)
        riccati = solve_finite_horizon_riccati(lqr, problem.terminal_weight, t0=0.0, tf=period, tol=problem.tol)
    elapsed = time.perf_counter() - start
    t = np.linspace(0.0, period, problem.table_points)
    gains = riccati.K(t)
    if problem.kind == "periodic":
        gains[-1] = gains[0]
    states = np.array([system.orbit.state(float(ti))[:2] for ti in t])
    if problem.kind == "periodic":
        states[-1] = states[0]
    table = OrbitTable.from_samples(t, states[:, 0], states[:, 1], problem.kind == "periodic")
    return TransverseController(system, problem.kind, table, GainTable(t, gains), problem.torque_limit_nm,
                                riccati, elapsed, problem.Q, problem.R, wide_integral(system))
