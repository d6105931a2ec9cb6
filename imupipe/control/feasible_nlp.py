"""The nonlinear programme behind :class:`~imupipe.control.feasible.FeasibleVhcProblem`: built once, one ipopt
solve per sign of alpha (casadi ``Opti``, the sign a parameter), Hermite-Simpson collocation of
``(alpha / 2) dY/dtheta + beta Y + gamma = 0`` in a scaled Legendre basis (the formulation is in
:mod:`imupipe.control.feasible`)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.polynomial import legendre as leg

from imupipe.constants import DEG_PER_RAD
from imupipe.control.feasible_rom import JointLimit
from imupipe.dynamics.model import PlanarModel
from imupipe.dynamics.reduced import VirtualConstraint
from imupipe.dynamics.symbolic_rnea import passive_row_function
from imupipe.interrupts import interruption, native_interrupts


class FeasibleVhcProblem(Protocol):
    """What the programme reads of :class:`imupipe.control.feasible.FeasibleVhcProblem` (that module imports this
    one; the attributes are documented there): the model, the fitted constraint, the range and the options."""

    @property
    def model(self) -> PlanarModel: ...
    @property
    def fitted(self) -> VirtualConstraint: ...
    @property
    def theta_start(self) -> float: ...
    @property
    def theta_end(self) -> float: ...
    @property
    def bounds(self) -> tuple[float, float]: ...
    @property
    def direction(self) -> float: ...
    @property
    def fitted_degree(self) -> int: ...
    @property
    def result_degree(self) -> int: ...
    @property
    def start_rate_rad_s(self) -> float: ...
    @property
    def end_at_rest(self) -> bool: ...
    @property
    def alpha_margin(self) -> float: ...
    @property
    def min_rate_rad_s(self) -> float: ...
    @property
    def max_rate_rad_s(self) -> float | None: ...
    @property
    def min_rest_accel_rad_s2(self) -> float: ...
    @property
    def n_intervals(self) -> int: ...
    @property
    def regularisation(self) -> float: ...
    @property
    def duration_guess_s(self) -> float: ...
    @property
    def max_iter(self) -> int: ...
    @property
    def limits(self) -> tuple[JointLimit, ...]: ...
    def grid(self) -> np.ndarray: ...
    def fitted_legendre(self) -> np.ndarray: ...
    def deviation_map(self) -> np.ndarray: ...
    def alpha_scale(self) -> float: ...


_CONSTR_TOL = 1e-10  # ipopt's constraint violation tolerance (the equalities in their own units)


@dataclass(frozen=True)
class Attempt:
    """One ipopt solve for one sign of alpha: status, objective [deg^2], the Legendre coefficients (joints, d + 1),
    ``Y`` on the grid, the largest violation per constraint and the wall time [s]."""

    sign: int
    success: bool
    status: str
    iterations: int
    objective: float
    legendre: np.ndarray
    y: np.ndarray
    violations: dict[str, float]
    time_s: float

    def describe(self) -> str:
        """One line: the sign of alpha tried, ipopt's status and iterations, the objective [deg^2] or the worst violations."""
        side = "alpha > 0" if self.sign > 0 else "alpha < 0"
        if self.success:
            return f"{side}: ipopt {self.status} after {self.iterations} iterations, objective {self.objective:.4g} deg^2"
        worst = ", ".join(
            f"{k} {v:.3g}" for k, v in sorted(self.violations.items(), key=lambda kv: -kv[1]) if v > 0
        )
        return f"{side}: ipopt {self.status} after {self.iterations} iterations" + (
            f", largest violations: {worst}" if worst else ""
        )


def _basis(problem: FeasibleVhcProblem, d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Legendre values, d/dtheta and d^2/dtheta^2 on the grid: (P, d + 1) each."""
    lo, hi = problem.bounds
    x = (2.0 * problem.grid() - (lo + hi)) / (hi - lo)
    k = 2.0 / (hi - lo)
    eye = np.eye(d + 1)
    v0 = leg.legvander(x, d)
    v1 = np.column_stack([leg.legval(x, leg.legder(eye[i], 1)) * k for i in range(d + 1)])
    v2 = np.column_stack([leg.legval(x, leg.legder(eye[i], 2)) * k * k for i in range(d + 1)])
    return v0, v1, v2


def _weight(d: int, regularisation: float) -> np.ndarray:
    """W with ``mean_x (sum c_k P_k)^2 + reg mean_x (d^2/dx^2 sum c_k P_k)^2 = c^T W c`` (exact)."""
    w = np.diag(1.0 / (2.0 * np.arange(d + 1) + 1.0))
    if regularisation <= 0.0 or d < 2:
        return w
    eye = np.eye(d + 1)
    d2 = np.zeros((d + 1, d + 1))
    for i in range(d + 1):
        c = leg.legder(eye[i], 2)
        d2[: c.size, i] = c
    return w + regularisation * d2.T @ w @ d2


def solve_for_sign(problem: FeasibleVhcProblem, sign: int) -> Attempt:
    """Solve the programme with ``sign * alpha >= margin``, started from the fitted coefficients."""
    return solve_signs(problem, (sign,))[0]


def solve_signs(
    problem: FeasibleVhcProblem, signs: Sequence[int], warm: Attempt | None = None
) -> list[Attempt]:
    """Solve the programme for each sign of alpha in ``signs``, each started from the fitted coefficients, or from
    ``warm``: a solution of the same problem on a coarser grid (its coefficients, its ``Y`` interpolated onto
    this grid's nodes), as a refinement starts (:func:`imupipe.control.feasible.solve_refined`).

    The programme is built and handed to ipopt once (the sign is a parameter of it): building it (the casadi
    graph expanded, its exact Hessian derived) costs about as much as one solve. The joint functions
    ``Phi_j``, ``Phi_j'``, ``Phi_j''`` at the grid points are variables of their own, tied to the coefficients
    by linear equalities: the same optimum, but every collocation constraint then depends on the variables of
    its own grid point only, so the Hessian of the Lagrangian is block-diagonal (~1 ms to evaluate instead of
    ~3-8 ms when every constraint is dense in the coefficients) and cheap to derive.

    Returns:
        One :class:`Attempt` per sign, in order; ``time_s`` of the first includes the building.
    """
    t0 = time.perf_counter()
    nlp = _build(problem, warm)
    out = []
    for sign in signs:
        out.append(_solve(problem, nlp, int(sign), t0))
        t0 = time.perf_counter()
    return out


def y_floor(problem: FeasibleVhcProblem, theta: np.ndarray, h: float) -> np.ndarray:
    """The least ``Y = thetad^2`` [(rad/s)^2] at each grid point ``theta`` [rad]: ``min_rate^2``, but near a rest
    end the rate of a motion that accelerates at ``min_rest_accel`` from it, ``2 a |theta - theta_rest|``.

    A motion from rest cannot move at ``min_rate`` at once: a floor of ``min_rate^2`` from the first node on asked
    for ``thetadd >= min_rate^2 / (2 h)``, so the programme's solution depended on the grid (a fast 5xSTS rise,
    min_rate 0.63 rad/s, asked 7.9 rad/s^2 at 60 intervals; a finer grid made it infeasible). With
    ``min_rest_accel`` 0 the ramp is one interval long (that older floor).
    """
    ymin = problem.min_rate_rad_s**2
    a = problem.min_rest_accel_rad_s2 if problem.min_rest_accel_rad_s2 > 0 else ymin / (2.0 * abs(h))
    floor = np.full(theta.size, ymin)
    if problem.start_rate_rad_s**2 < ymin:
        floor = np.minimum(floor, 2.0 * a * np.abs(theta - problem.theta_start))
    if problem.end_at_rest:
        floor = np.minimum(floor, 2.0 * a * np.abs(problem.theta_end - theta))
    return floor


@dataclass(frozen=True)
class _Programme:
    """The built programme: casadi ``Opti``, its variables and expressions, and the initial guesses."""

    opti: Any
    sign: Any
    coef: Any
    y: Any
    s: Any
    dyn_nodes: Any
    dyn_mids: Any
    margin: Any
    rom: Any
    objective: Any
    initial: tuple[tuple[Any, np.ndarray], ...]
    shape: tuple[int, int]
    hi_node: int
    y_floor: np.ndarray


def _build(problem: FeasibleVhcProblem, warm: Attempt | None = None) -> _Programme:
    """The programme of the module doc, with ``sign`` a parameter; started from ``warm`` when given."""
    import casadi as ca

    model = problem.model
    n = model.n
    fitted = problem.fitted
    elim, w = fitted.eliminated_index, fitted.theta_weights
    others = fitted.other_indices
    d = max(problem.result_degree, problem.fitted_degree)
    v0, v1, v2 = _basis(problem, d)
    th = problem.grid()
    npts = th.size
    n_int = problem.n_intervals
    h = (problem.theta_end - problem.theta_start) / n_int
    scale = problem.alpha_scale()
    fit = problem.fitted_legendre()
    start = fit if warm is None else warm.legendre
    y0 = problem.start_rate_rad_s**2
    ymin = problem.min_rate_rad_s**2

    abg = passive_row_function(model).map(npts)

    opti = ca.Opti()
    sign = opti.parameter()
    coef = opti.variable(len(others), d + 1)
    y = opti.variable(n_int + 1)
    s = opti.variable(n_int + 1)
    initial: list[tuple[Any, np.ndarray]] = [(coef, start)]
    rows0: list[Any] = []
    rows1: list[Any] = []
    rows2: list[Any] = []
    for i in range(n):
        if i == elim:
            rows0.append(ca.DM(th).T)
            rows1.append(ca.DM.ones(1, npts))
            rows2.append(ca.DM.zeros(1, npts))
        else:  # Phi, Phi', Phi'' on the grid: variables tied to the coefficients (a local Hessian)
            r = others.index(i)
            z = opti.variable(3, npts)
            for k, (rows, v) in enumerate(((rows0, v0), (rows1, v1), (rows2, v2))):
                opti.subject_to(z[k, :] == ca.mtimes(coef[r, :], ca.DM(v.T)))
                rows.append(z[k, :])
            initial.append((z, np.vstack([v0 @ start[r], v1 @ start[r], v2 @ start[r]])))
    if not fitted.is_joint_generator:  # Phi_e = (theta - sum_O w_j Phi_j) / w_e: w^T Phi = theta exactly
        for rows in (rows0, rows1, rows2):
            rows[elim] = (rows[elim] - sum(float(w[i]) * rows[i] for i in others if w[i] != 0.0)) / float(
                w[elim]
            )
    out = abg(ca.vertcat(*rows0), ca.vertcat(*rows1), ca.vertcat(*rows2))
    alpha, beta, gamma = out[0, :].T / scale, out[1, :].T / scale, out[2, :].T / scale  # per unit alpha_scale
    nodes = list(range(0, npts, 2))
    mids = list(range(1, npts, 2))
    y_mid = 0.5 * (y[:-1] + y[1:]) + h / 8.0 * (s[:-1] - s[1:])
    s_mid = 1.5 / h * (y[1:] - y[:-1]) - 0.25 * (s[:-1] + s[1:])
    dyn_nodes = 0.5 * alpha[nodes] * s + beta[nodes] * y + gamma[nodes]
    dyn_mids = 0.5 * alpha[mids] * s_mid + beta[mids] * y_mid + gamma[mids]
    margin = sign * alpha - problem.alpha_margin
    opti.subject_to(dyn_nodes == 0)
    opti.subject_to(dyn_mids == 0)
    opti.subject_to(margin >= 0)
    # the range of motion at every node and midpoint (a joint generator's own range is the fitted one)
    rom_rows = [
        ca.vertcat(rows0[lim.index].T - lim.low_rad, lim.high_rad - rows0[lim.index].T)
        for lim in problem.limits
        if not (fitted.is_joint_generator and lim.index == elim)
    ]
    rom = ca.vertcat(*rom_rows) if rom_rows else ca.DM.zeros(1, 1)
    if rom_rows:
        opti.subject_to(rom >= 0)
    opti.subject_to(y[0] == y0)
    floor = y_floor(problem, th, h)
    lo_node = 1
    hi_node = n_int if problem.end_at_rest else n_int + 1
    if hi_node > lo_node:
        opti.subject_to(y[lo_node:hi_node] >= ca.DM(floor[::2][lo_node:hi_node]))
    mid_lo = 0 if y0 >= ymin else 1
    mid_hi = n_int - 1 if problem.end_at_rest else n_int
    if mid_hi > mid_lo:
        opti.subject_to(y_mid[mid_lo:mid_hi] >= ca.DM(floor[1::2][mid_lo:mid_hi]))
    if problem.end_at_rest:
        opti.subject_to(y[-1] == 0)
        # thetadd = (dY/dtheta) / 2; decelerating: the rate falls along the direction of motion
        opti.subject_to(-problem.direction * s[-1] >= 2.0 * problem.min_rest_accel_rad_s2)
    if problem.max_rate_rad_s is not None:
        opti.subject_to(y <= problem.max_rate_rad_s**2)
        opti.subject_to(y_mid <= problem.max_rate_rad_s**2)
    if y0 == 0.0:
        opti.subject_to(problem.direction * s[0] >= 2.0 * problem.min_rest_accel_rad_s2)
    diff = coef - ca.DM(fit)
    deviation = problem.deviation_map()  # every joint that departs from the fit, from the free joints' change
    if not fitted.is_joint_generator:
        diff = ca.mtimes(ca.DM(deviation), diff)
    wt = ca.DM(_weight(d, problem.regularisation))
    objective = DEG_PER_RAD**2 * sum(
        ca.mtimes([diff[r, :], wt, diff[r, :].T]) for r in range(deviation.shape[0])
    )
    objective = objective / max(deviation.shape[0], 1)
    opti.minimize(objective)

    rate_guess = abs(problem.theta_end - problem.theta_start) / problem.duration_guess_s
    y_guess = np.full(n_int + 1, max(rate_guess**2, 4.0 * ymin, y0))
    y_guess[0] = y0
    if problem.end_at_rest:
        y_guess[-1] = 0.0
    if warm is not None:  # the coarse solution's Y at this grid's nodes
        coarse = np.linspace(problem.theta_start, problem.theta_end, warm.y.size)
        y_guess = np.interp(th[::2] * problem.direction, coarse * problem.direction, warm.y)
    initial += [(y, y_guess), (s, np.gradient(y_guess, h))]
    opti.solver(
        "ipopt",
        {"print_time": False, "error_on_fail": False, "expand": True},
        {
            "print_level": 0,
            "sb": "yes",
            "max_iter": int(problem.max_iter),
            "tol": 1e-10,
            "constr_viol_tol": _CONSTR_TOL,
            "acceptable_iter": 0,
        },
    )
    return _Programme(
        opti,
        sign,
        coef,
        y,
        s,
        dyn_nodes,
        dyn_mids,
        margin,
        rom,
        objective,
        tuple(initial),
        (len(others), d + 1),
        hi_node,
        floor[::2],
    )


def _solve(problem: FeasibleVhcProblem, nlp: _Programme, sign: int, t0: float) -> Attempt:
    """One solve of the built programme with ``sign * alpha >= margin``, from the initial guesses."""
    opti = nlp.opti
    opti.set_value(nlp.sign, float(sign))
    for var, value in nlp.initial:
        opti.set_initial(var, value)
    y0 = problem.start_rate_rad_s**2
    with native_interrupts() as signals:  # casadi turns Ctrl-C into a failed solve: never a result
        try:
            sol = opti.solve()
            val = sol.value
            stats = sol.stats()
        except RuntimeError:  # pragma: no cover - error_on_fail=False normally returns
            val = opti.debug.value
            stats = opti.stats()
    status = str(stats.get("return_status", "unknown"))
    if signals or status == "User_Requested_Stop":
        raise interruption(signals)
    iters = int(stats.get("iter_count", -1))
    success = bool(stats.get("success", False))
    violations = {
        "reduced dynamics (rel. alpha_scale)": float(
            max(np.max(np.abs(val(nlp.dyn_nodes))), np.max(np.abs(val(nlp.dyn_mids))))
        ),
        "alpha margin": float(max(0.0, -np.min(val(nlp.margin)))),
        "range of motion [deg]": float(DEG_PER_RAD * max(0.0, -np.min(val(nlp.rom)))),
    }
    yv = np.asarray(val(nlp.y), float).ravel()
    # Y = thetad^2 is a square: a value below zero by no more than the constraint tolerance is the round-off of
    # Y_0 = 0 (from rest) or Y_N = 0 (at rest), e.g. -6e-34; anything further below stays for the check
    yv[(yv < 0.0) & (yv >= -_CONSTR_TOL)] = 0.0
    hi_node = nlp.hi_node
    inside = (yv - nlp.y_floor)[1:hi_node] if hi_node > 1 else np.zeros(0)
    sv = np.asarray(val(nlp.s), float).ravel()
    rest = []
    if y0 == 0.0:
        rest.append(2.0 * problem.min_rest_accel_rad_s2 - problem.direction * sv[0])
    if problem.end_at_rest:
        rest.append(2.0 * problem.min_rest_accel_rad_s2 + problem.direction * sv[-1])
    if rest:
        violations["rest-end |dY/dtheta| >= 2 min_rest_accel [rad/s^2]"] = float(max(0.0, *rest))
    if problem.max_rate_rad_s is not None:
        violations["Y <= max_rate^2 [(rad/s)^2]"] = float(max(0.0, np.max(yv) - problem.max_rate_rad_s**2))
    violations["Y >= min_rate^2 [(rad/s)^2]"] = float(max(0.0, -np.min(inside))) if inside.size else 0.0
    return Attempt(
        sign,
        success,
        status,
        iters,
        float(val(nlp.objective)),
        np.asarray(val(nlp.coef), float).reshape(nlp.shape),
        yv,
        violations,
        time.perf_counter() - t0,
    )
