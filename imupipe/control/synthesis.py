"""Build a controller problem (weights, limits) for a transverse system, then solve it: the Riccati equation
(periodic, eq. 4.74-4.75, or finite-horizon with a terminal weight, eq. 4.70-4.72) and the run-time tables of
:class:`~imupipe.control.law.TransverseController`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from imupipe.control.law import TransverseController
from imupipe.control.lqr_problem import LQRProblem, PeriodicLQRProblem
from imupipe.control.riccati import solve_finite_horizon_riccati, solve_periodic_riccati
from imupipe.control.riccati_solution import FiniteHorizonRiccatiSolution, PeriodicRiccatiSolution
from imupipe.control.tables import GainTable, OrbitTable
from imupipe.dynamics.integral import IntegralOfMotion, integral_of_motion, regular_interval
from imupipe.dynamics.transverse import TransverseSystem
from imupipe.errors import ConfigError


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
        raise ConfigError(
            f"lqr.{name}: expected {size} finite diagonal weights (or a {size}x{size} matrix),"
            f" got shape {raw.shape}"
        )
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
        raise ConfigError(
            f"control.torque_limit_nm: expected a positive value or {m} of them, got {torque_limit_nm}"
        )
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
        riccati = solve_finite_horizon_riccati(
            lqr, problem.terminal_weight, t0=0.0, tf=period, tol=problem.tol
        )
    elapsed = time.perf_counter() - start
    t = np.linspace(0.0, period, problem.table_points)
    gains = riccati.K(t)
    if problem.kind == "periodic":
        gains[-1] = gains[0]
    states = np.array([system.orbit.state(float(ti))[:2] for ti in t])
    if problem.kind == "periodic":
        states[-1] = states[0]
    table = OrbitTable.from_samples(t, states[:, 0], states[:, 1], problem.kind == "periodic")
    return TransverseController(
        system,
        problem.kind,
        table,
        GainTable(t, gains),
        problem.torque_limit_nm,
        riccati,
        elapsed,
        problem.Q,
        problem.R,
        wide_integral(system),
    )
