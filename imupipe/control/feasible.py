"""The nearest virtual holonomic constraint that a passive joint allows (seed 004 eq. 4.36-4.44, §5.3.1).

Seed 004's hypothesis is that one actuator can be removed when the motion is driven along a VHC with that joint
passive. The reduced dynamics (eq. 4.39) ``alpha thetadd + beta thetad^2 + gamma = 0`` of the person's fitted
path may have zeros of ``alpha`` that no motion passes (:mod:`imupipe.dynamics.singular`); then the useful
answer is the closest path that a motion with the passive joint does follow from one end of the range to the
other, and how far it is from the person's. Build the problem, then solve it::

    problem = FeasibleVhcProblem(model, "knee", fitted_polynomials, theta_start=-1.75, theta_end=0.0)
    result = problem.solve()          # FeasibleVhc: polynomials, deviation [deg], duration, Y(theta), check

Formulation (casadi ``Opti`` + ipopt with exact Hessians; ``alpha, beta, gamma`` from the symbolic passive row
of :func:`~imupipe.dynamics.symbolic_rnea.passive_row_function`, a recursive Newton-Euler pass: ~360 operations for human4 against ~6500 for
the Lagrangian M and C qd of :func:`imupipe.control.symbolic.symbolic_dynamics`, which made ipopt ~20x
slower; checked against Pinocchio):

* Variables: for each joint but the generator, the Legendre coefficients of ``Phi_j`` in the scaled generator
  ``x = (2 theta - (lo + hi)) / (hi - lo)`` over the range (as :mod:`imupipe.vhc.basis`; converted exactly to
  monomials in theta for the output), ``Y_k = thetad^2`` [(rad/s)^2] and ``S_k = dY/dtheta`` at the nodes
  ``theta_k`` of a uniform grid of ``n_intervals`` intervals from ``theta_start`` to ``theta_end``.
* Reduced dynamics in ``Y`` form: ``(alpha / 2) dY/dtheta + beta Y + gamma = 0`` (the integral of motion
  eq. 4.40 solves it), linear in ``Y``, written without dividing by ``alpha``: at every node with ``S_k``, and
  at every interval midpoint with the Hermite cubic's midpoint value and slope (Hermite-Simpson collocation,
  local error O(h^5), global O(h^4) in the grid step h).
* Constraints: ``sign * alpha >= alpha_margin * alpha_scale`` at nodes and midpoints (``alpha_scale`` the
  median of ``|M(Phi)_p| |Phi'|`` along the fitted path, so alpha cannot cancel); ``Y_0 = start_rate^2``;
  ``Y >= min_rate^2`` at every other node and midpoint (a monotonic motion), lowered near a rest end to the
  ``2 min_rest_accel |theta - theta_rest|`` of a motion accelerating from it (:func:`~imupipe.control.feasible_nlp.y_floor`:
  the same motion on every grid; not in the first interval's midpoint from rest, nor in the last interval with
  ``end_at_rest``, where ``Y_N = 0``); optionally ``Y <= max_rate^2``; at a rest
  end ``|thetadd| = |dY/dtheta| / 2 >= min_rest_accel`` towards the motion (else the optimum sits the rest end on
  an equilibrium, ``gamma = 0``, which takes an unbounded time to leave).
* Objective: the mean over the range and over the joints of ``(Phi_j - Phi_fit_j)^2`` [deg^2], exact in the
  Legendre basis (``mean_x P_k^2 = 1/(2k+1)``), plus ``regularisation`` times the same mean of the difference
  of ``d^2 Phi_j / dx^2`` (discourages wiggles of the extra degrees; zero when the fitted path is feasible,
  so a feasible fitted path is returned unchanged).
* ``Phi_j``, ``Phi_j'``, ``Phi_j''`` at the grid points are variables too, tied to the coefficients by linear
  equalities (the same optimum; each collocation constraint then involves one grid point's variables, so the
  exact Hessian is block-diagonal and cheap to derive and evaluate).
* ``sign`` is tried both ways unless ``alpha_sign`` forces it (one programme, built once, the sign a
  parameter); every solve starts from the fitted coefficients.

The result checks itself by a second method: :func:`imupipe.dynamics.orbit.integrate_orbit` of the new VHC
from ``(theta_start, sqrt(Y_0))`` must reach ``theta_end`` (a finite motion, DOP853) with ``thetad^2`` equal to
``Y`` at the grid points (relative to ``max(Y, min_rate^2)``: near a rest end a rate difference is the square
root of a Y difference), and :func:`imupipe.dynamics.singular.singular_points` must find no zero of ``alpha`` in
the range; otherwise :class:`~imupipe.errors.ModelError`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.polynomial import Legendre, Polynomial
from numpy.polynomial import legendre as leg
from scipy.optimize import brentq

from imupipe.constants import DEG_PER_RAD
from imupipe.control.feasible_nlp import Attempt, solve_signs
from imupipe.control.feasible_rom import (
    DEFAULT_ROM_DEG,
    ROM_CHECK_TOL_DEG,
    JointLimit,
    joint_limits,
    posture_extremes_deg,
    rom_excesses,
)
from imupipe.dynamics.model import PlanarModel
from imupipe.dynamics.orbit import integrate_orbit
from imupipe.dynamics.reduced import VirtualConstraint, reduced_dynamics
from imupipe.dynamics.singular import singular_points
from imupipe.errors import ImupipeError, ModelError

#: Collocation intervals of a first solve, and the most a refinement doubles them to (:func:`solve_refined`).
DEFAULT_N_INTERVALS = 60
DEFAULT_MAX_INTERVALS = 240


class CollocationError(ModelError):
    """ipopt converged but the solution fails a check between the grid points (range of motion, ``alpha = 0``,
    ``thetad^2`` of the integrated orbit against ``Y``): a finer grid may pass it (:func:`solve_refined`).

    Attributes:
        attempt: The converged solution that failed the check (a refinement starts from it).
    """

    def __init__(self, message: str, attempt: Attempt) -> None:
        super().__init__(message)
        self.attempt = attempt


@dataclass(frozen=True, eq=False)
class FeasibleVhcProblem:
    """The closest VHC to a fitted one along which a motion with ``model.passive_joint`` passive runs from
    ``theta_start`` to ``theta_end`` (see the module doc for the formulation).

    Attributes:
        model: The planar model; its ``passive_joint`` is the joint without actuator.
        generator: The joint whose coordinate is theta, or the name of a combination ``theta = w^T q``
            (``generator_weights``).
        polynomials: The fitted ``{joint: [c0, c1, ...]}`` (monomials in theta [rad], low to high) for every
            joint but the generator (a combination: as :meth:`VirtualConstraint.from_polynomials` takes them).
        theta_start: Where the motion starts [rad] (generator coordinate).
        theta_end: Where it ends [rad]; the direction of motion is ``sign(theta_end - theta_start)``.
        degree: Polynomial degree of the result; None: the fitted degree + 2.
        start_rate_rad_s: ``|thetad|`` at ``theta_start`` [rad/s]; 0: the motion starts from rest.
        end_at_rest: Require ``thetad = 0`` at ``theta_end`` (else the end rate is free, >= ``min_rate_rad_s``).
        alpha_sign: +1 or -1 forces the sign of alpha along the range; None: both are tried, the closer kept.
        alpha_margin: Minimum ``|alpha|`` relative to ``alpha_scale`` (median of ``|M(Phi)_p| |Phi'|`` along
            the fitted path) [-].
        min_rate_rad_s: Minimum ``|thetad|`` inside the range [rad/s] (a monotonic motion).
        max_rate_rad_s: Maximum ``|thetad|`` on the range [rad/s] (e.g. the recorded peak); None: unbounded.
        min_rest_accel_rad_s2: At a rest end (start from rest, ``end_at_rest``), minimum ``|thetadd|`` [rad/s^2]
            towards the motion: without it the optimum puts the rest end on an equilibrium of the reduced
            dynamics (``gamma = 0``), which the motion leaves, or reaches, only after an unbounded time.
        n_intervals: Collocation intervals of the theta grid [-].
        regularisation: Weight of the mean squared ``d^2 Phi / dx^2`` change against the mean squared ``Phi``
            change [-].
        duration_guess_s: The initial guess of ipopt has ``thetad = (theta_end - theta_start) / duration_guess_s``
            [s] (a sit-to-stand lasts ~2 s).
        max_iter: ipopt iteration limit [-].
        check_tol: Largest relative difference of ``thetad^2`` between the integrated orbit and ``Y`` accepted
            by the check (relative to ``max(Y, min_rate^2)``) [-].
        generator_weights: ``{joint: w_j}`` of a combination generator ``theta = w^T q`` [-]; None: a joint.
            The free variables are then the joints but the eliminated one, whose function follows from
            ``w^T Phi = theta``; its departure from the fit counts in the objective like the others'.
        rom_deg: ``{joint: (lowest, highest)}`` [deg], the joints' range of motion (contract signs,
            :mod:`imupipe.control.feasible_rom`), enforced at every node and midpoint and checked on a dense grid
            after the solve; a joint the model lacks is not limited; ``{}``: no limits.
    """

    model: PlanarModel
    generator: str
    polynomials: Mapping[str, Sequence[float]]
    theta_start: float
    theta_end: float
    degree: int | None = None
    start_rate_rad_s: float = 0.0
    end_at_rest: bool = False
    alpha_sign: int | None = None
    alpha_margin: float = 0.05
    min_rate_rad_s: float = 0.05
    max_rate_rad_s: float | None = None
    min_rest_accel_rad_s2: float = 1.0
    n_intervals: int = DEFAULT_N_INTERVALS
    regularisation: float = 1e-4
    duration_guess_s: float = 2.0
    max_iter: int = 1000
    check_tol: float = 1e-3
    generator_weights: Mapping[str, float] | None = None
    rom_deg: Mapping[str, Sequence[float]] = field(default_factory=lambda: dict(DEFAULT_ROM_DEG))
    fitted: VirtualConstraint = field(init=False, repr=False)
    limits: tuple[JointLimit, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        fitted = VirtualConstraint.from_polynomials(
            self.model.joint_names, self.generator, self.polynomials, self.generator_weights
        )
        object.__setattr__(self, "fitted", fitted)
        object.__setattr__(self, "limits", joint_limits(self.model.joint_names, self.rom_deg))
        if (
            not (np.isfinite(self.theta_start) and np.isfinite(self.theta_end))
            or self.theta_start == self.theta_end
        ):
            raise ModelError(
                f"feasible VHC: theta_start ({self.theta_start}) and theta_end ({self.theta_end}) must be"
                " finite and differ"
            )
        if self.degree is not None and self.degree < 1:
            raise ModelError(f"feasible VHC: degree must be >= 1, got {self.degree}")
        if self.alpha_sign not in (None, 1, -1):
            raise ModelError(f"feasible VHC: alpha_sign must be +1, -1 or None, got {self.alpha_sign}")
        if min(self.start_rate_rad_s, self.min_rate_rad_s, self.alpha_margin, self.min_rest_accel_rad_s2) < 0:
            raise ModelError(
                "feasible VHC: start_rate_rad_s, min_rate_rad_s, min_rest_accel_rad_s2 and alpha_margin"
                " must be >= 0"
            )
        if self.max_rate_rad_s is not None and not self.max_rate_rad_s > max(
            self.min_rate_rad_s, self.start_rate_rad_s
        ):
            raise ModelError(
                f"feasible VHC: max_rate_rad_s ({self.max_rate_rad_s}) must exceed min_rate_rad_s and"
                " start_rate_rad_s"
            )
        if self.n_intervals < 4:
            raise ModelError(f"feasible VHC: n_intervals must be >= 4, got {self.n_intervals}")
        if self.end_at_rest and self.start_rate_rad_s == 0.0 and self.n_intervals < 8:
            raise ModelError("feasible VHC: a rest-to-rest motion needs n_intervals >= 8")

    # ----- derived --------------------------------------------------------------------------------------------
    @property
    def fitted_degree(self) -> int:
        """Polynomial degree of the fitted constraint."""
        return int(self.fitted.coefficients.shape[1] - 1)

    @property
    def result_degree(self) -> int:
        """Polynomial degree of the result: ``degree``, else the fitted degree + 2."""
        return int(self.degree) if self.degree is not None else self.fitted_degree + 2

    @property
    def bounds(self) -> tuple[float, float]:
        """The theta range ``(low, high)`` [rad], whatever the direction."""
        return float(min(self.theta_start, self.theta_end)), float(max(self.theta_start, self.theta_end))

    @property
    def direction(self) -> float:
        """+1 when theta increases from ``theta_start`` to ``theta_end``, else -1."""
        return 1.0 if self.theta_end > self.theta_start else -1.0

    def grid(self) -> np.ndarray:
        """Nodes and midpoints, ``2 n_intervals + 1`` points from ``theta_start`` to ``theta_end`` [rad]."""
        return np.linspace(self.theta_start, self.theta_end, 2 * self.n_intervals + 1)

    def fitted_legendre(self) -> np.ndarray:
        """(n_other, degree + 1) Legendre coefficients of the fitted path over the range (zeros above its degree)."""
        lo, hi = self.bounds
        d = max(self.result_degree, self.fitted_degree)
        out = np.zeros((len(self.fitted.other_indices), d + 1))
        for r, i in enumerate(self.fitted.other_indices):
            c = Polynomial(self.fitted.coefficients[i]).convert(kind=Legendre, domain=[lo, hi]).coef
            out[r, : c.size] = c
        return out

    def deviation_map(self) -> np.ndarray:
        """(rows, n_other): the change of every departing joint's coefficients from the free joints' change.

        A joint generator: the identity (the generator itself never departs). A combination: the embedding
        ``E`` of :meth:`VirtualConstraint.embedding` (the eliminated joint moves by ``-w_O^T d / w_e``)."""
        if self.fitted.is_joint_generator:
            return np.eye(len(self.fitted.other_indices))
        return self.fitted.embedding()

    def deviating_joints(self) -> list[str]:
        """The joints of :meth:`deviation_map`'s rows, in order."""
        names = self.model.joint_names
        if self.fitted.is_joint_generator:
            return [names[i] for i in self.fitted.other_indices]
        return list(names)

    def alpha_scale(self) -> float:
        """Median of ``|M(Phi)_p| |Phi'|`` along the fitted path [kg m^2]: the size alpha has without cancelling."""
        p = self.model.passive_index
        th = self.grid()
        vals = [
            np.linalg.norm(self.model.M(self.fitted.phi(t))[p]) * np.linalg.norm(self.fitted.phi(t, 1))
            for t in th
        ]
        return float(np.median(vals))

    def solve(self, warm: Attempt | None = None) -> FeasibleVhc:
        """Solve for each allowed sign of alpha, keep the closest converged path, check it (module doc).

        ``warm``: a converged solution of this problem on another grid: only its sign of alpha is solved, started
        from it (:func:`solve_refined`).

        Raises:
            ModelError: ipopt converges for no sign (the message names the largest constraint violations), or
                the second-method check fails (orbit does not reach the end, rates differ, alpha = 0 in range).
        """
        if self.degree is not None and self.degree < self.fitted_degree:
            raise ModelError(
                f"feasible VHC: degree {self.degree} is below the fitted degree {self.fitted_degree}"
            )
        if self.fitted.is_joint_generator:  # the generator's own range is the fitted one: no path changes it
            own = [lim for lim in self.limits if lim.index == self.fitted.eliminated_index]
            outside = rom_excesses(self.fitted, own, self.bounds, ROM_CHECK_TOL_DEG)
            if outside:
                raise ModelError(
                    f"feasible VHC: {self._what()}: the generator's fitted range leaves its range of motion"
                    f" ({outside[0].describe()}; {own[0].describe()}, control.feasible_rom_deg)"
                )
        signs = (
            (warm.sign,)
            if warm is not None
            else (self.alpha_sign,)
            if self.alpha_sign is not None
            else (1, -1)
        )
        attempts: list[Attempt] = solve_signs(self, [int(s) for s in signs], warm)
        ok = [a for a in attempts if a.success]
        if not ok:
            tried = "; ".join(a.describe() for a in attempts)
            fitted_out = rom_excesses(self.fitted, self.limits, self.bounds, ROM_CHECK_TOL_DEG)
            note = (
                "; the fitted path itself leaves the range of motion: "
                + ", ".join(e.describe() for e in fitted_out)
                if fitted_out
                else ""
            )
            raise ModelError(f"feasible VHC: {self._what()}: no path found ({tried}){note}")
        best = min(ok, key=lambda a: a.objective)
        return _result(self, best, attempts)

    def _what(self) -> str:
        rest = (
            "from rest"
            if self.start_rate_rad_s == 0
            else f"from |thetad| = {self.start_rate_rad_s:.3g} rad/s"
        )
        end = ", ending at rest" if self.end_at_rest else ""
        return (
            f"{self.generator} from {self.theta_start:.4g} to {self.theta_end:.4g} rad {rest}{end}, passive"
            f" {self.model.passive_joint}, degree {self.result_degree}, |thetad| >= {self.min_rate_rad_s:.3g} rad/s"
            f" inside, |alpha| >= {self.alpha_margin:.3g} x {self.alpha_scale():.3g} kg m^2"
            + (f", {len(self.limits)} joint limits" if self.limits else "")
        )


@dataclass(frozen=True, eq=False)
class FeasibleVhc:
    """The nearest feasible VHC and its checks.

    Attributes:
        problem: The problem it solves.
        vhc: The new constraint (monomials in theta).
        polynomials: ``{joint: [c0, c1, ...]}`` of it (contract ``[vhc]``; monomials in theta [rad]).
        alpha_sign: The sign alpha keeps over the range.
        theta: Grid (nodes and midpoints) from ``theta_start`` to ``theta_end`` [rad].
        thetadot_sq: ``Y = thetad^2`` on the grid [(rad/s)^2] (Hermite-Simpson solution).
        rms_deviation_deg, max_deviation_deg: Per joint, ``Phi_j - Phi_fit_j`` over the range (RMS exact in the
            Legendre basis; max on 2001 points) [deg].
        duration_s: ``integral dtheta / sqrt(Y)`` (piecewise-linear Y on the grid, exact at a rest end) [s].
        orbit_duration_s: The duration of the integrated orbit (second method) [s].
        rate_max_rel_diff: Largest ``|thetad_orbit - sqrt(Y)| / max(sqrt(Y), min_rate)`` on the grid [-] (near
            a rest end it is sqrt-amplified: a Y error eps gives a rate error sqrt(eps)).
        y_max_rel_diff: Largest ``|thetad_orbit^2 - Y| / max(Y, min_rate^2)`` on the grid [-] (the checked one).
        alpha_min_rel: ``min sign * alpha / alpha_scale`` on 2001 points of the range [-] (> 0: no zero).
        objective_deg2: Optimal objective [deg^2].
        ipopt_status, ipopt_iterations, solve_time_s: Of the kept sign's solve (time: all signs tried).
        attempts: One line per sign tried.
    """

    problem: FeasibleVhcProblem
    vhc: VirtualConstraint
    polynomials: dict[str, list[float]]
    alpha_sign: int
    theta: np.ndarray
    thetadot_sq: np.ndarray
    rms_deviation_deg: dict[str, float]
    max_deviation_deg: dict[str, float]
    duration_s: float
    orbit_duration_s: float
    rate_max_rel_diff: float
    y_max_rel_diff: float
    alpha_min_rel: float
    objective_deg2: float
    ipopt_status: str
    ipopt_iterations: int
    solve_time_s: float
    attempts: tuple[str, ...]
    orbit: Any = field(repr=False)

    @property
    def thetadot(self) -> np.ndarray:
        """Signed rate on the grid [rad/s]."""
        return self.problem.direction * np.sqrt(np.maximum(self.thetadot_sq, 0.0))

    def to_json(self) -> dict[str, Any]:
        """Everything but the timing (reruns stay byte-identical)."""
        p = self.problem
        return {
            "generator": p.generator,
            "generator_weights": p.fitted.weights_by_joint(),
            "passive_joint": p.model.passive_joint,
            "theta_start": p.theta_start,
            "theta_end": p.theta_end,
            "degree": p.result_degree,
            "start_rate_rad_s": p.start_rate_rad_s,
            "end_at_rest": p.end_at_rest,
            "min_rate_rad_s": p.min_rate_rad_s,
            "max_rate_rad_s": p.max_rate_rad_s,
            "min_rest_accel_rad_s2": p.min_rest_accel_rad_s2,
            "alpha_margin": p.alpha_margin,
            "alpha_sign": self.alpha_sign,
            "rom_deg": {
                lim.name: [round(lim.low_rad * DEG_PER_RAD, 9), round(lim.high_rad * DEG_PER_RAD, 9)]
                for lim in p.limits
            },
            "posture_deg": posture_extremes_deg(self.vhc, p.bounds),
            "vhc_polynomials": self.polynomials,
            "rms_deviation_deg": self.rms_deviation_deg,
            "max_deviation_deg": self.max_deviation_deg,
            "duration_s": self.duration_s,
            "orbit_duration_s": self.orbit_duration_s,
            "end_rate_rad_s": float(abs(self.thetadot[-1])),
            "check": {
                "method": "integrate_orbit (DOP853) from (theta_start, sqrt(Y_0)) to theta_end; singular_points",
                "rate_max_rel_diff": self.rate_max_rel_diff,
                "thetadot_sq_max_rel_diff": self.y_max_rel_diff,
                "alpha_min_rel": self.alpha_min_rel,
                "alpha_zeros_in_range": 0,
                "tolerance": p.check_tol,
            },
            "collocation": f"Hermite-Simpson, {p.n_intervals} intervals",
            "ipopt_status": self.ipopt_status,
            "ipopt_iterations": self.ipopt_iterations,
            "attempts": list(self.attempts),
        }


def solve_refined(problem: FeasibleVhcProblem, max_intervals: int = DEFAULT_MAX_INTERVALS) -> FeasibleVhc:
    """``problem.solve()``, with the grid doubled while the solution fails a check between its points
    (:class:`CollocationError`: Hermite-Simpson's error falls ~16x per doubling), up to ``max_intervals``.

    Raises:
        ModelError: The problem's own refusals (no solution, bad settings) at once; the last check that failed,
            naming every grid tried, when ``max_intervals`` is reached.
    """
    tried: list[int] = []
    current, warm = problem, None
    while True:
        tried.append(current.n_intervals)
        try:
            return current.solve(warm)
        except CollocationError as err:
            if 2 * current.n_intervals > max_intervals:
                grids = ", ".join(str(n) for n in tried)
                raise CollocationError(
                    f"{err} (with {grids} collocation intervals; a larger control.feasible_max_intervals may pass)",
                    err.attempt,
                ) from err
            warm = err.attempt
        current = dataclasses.replace(current, n_intervals=2 * current.n_intervals)


def nearest_feasible_vhc(
    model: PlanarModel,
    generator: str,
    polynomials: Mapping[str, Sequence[float]],
    theta_start: float,
    theta_end: float,
    **options: Any,
) -> FeasibleVhc:
    """``FeasibleVhcProblem(model, generator, polynomials, theta_start, theta_end, **options).solve()``."""
    return FeasibleVhcProblem(model, generator, polynomials, theta_start, theta_end, **options).solve()


# ----- result and its check -----------------------------------------------------------------------------------
def _monomials(problem: FeasibleVhcProblem, legendre: np.ndarray) -> dict[str, list[float]]:
    lo, hi = problem.bounds
    out: dict[str, list[float]] = {}
    d = legendre.shape[1] - 1
    for r, i in enumerate(problem.fitted.other_indices):
        c = Legendre(legendre[r], domain=[lo, hi]).convert(kind=Polynomial).coef
        full = np.zeros(d + 1)
        full[: c.size] = c
        out[problem.model.joint_names[i]] = full.tolist()
    return out


def _result(problem: FeasibleVhcProblem, best: Attempt, attempts: list[Attempt]) -> FeasibleVhc:
    model = problem.model
    polys = _monomials(problem, best.legendre)
    vhc = VirtualConstraint.from_polynomials(
        model.joint_names, problem.generator, polys, problem.generator_weights
    )
    reduced = reduced_dynamics(model, vhc)
    lo, hi = problem.bounds
    fit = problem.fitted_legendre()
    diff = problem.deviation_map() @ (best.legendre - fit)
    w = np.diag(1.0 / (2.0 * np.arange(diff.shape[1]) + 1.0))
    dense = np.linspace(lo, hi, 2001)
    names = problem.deviating_joints()
    rms = {j: float(DEG_PER_RAD * np.sqrt(max(diff[r] @ w @ diff[r], 0.0))) for r, j in enumerate(names)}
    mx = {
        j: float(DEG_PER_RAD * np.max(np.abs(leg.legval((2 * dense - lo - hi) / (hi - lo), diff[r]))))
        for r, j in enumerate(names)
    }
    # Y on nodes + midpoints (the Hermite midpoint values), for the duration and the check.
    th = problem.grid()
    y_all = _hermite_samples(problem, reduced, best.y)
    sq = np.sqrt(np.maximum(y_all, 0.0))
    duration = float(np.sum(2.0 * np.abs(np.diff(th)) / np.maximum(sq[:-1] + sq[1:], 1e-300)))

    what = problem._what()
    scale = problem.alpha_scale()
    points = singular_points(reduced, lo, hi)
    alpha_dense = np.array([reduced.alpha(float(t)) for t in dense]) * best.sign / scale
    outside = rom_excesses(vhc, problem.limits, (lo, hi), ROM_CHECK_TOL_DEG)
    if outside:
        worst = max(outside, key=lambda e: e.excess_deg)
        raise CollocationError(
            f"feasible VHC: {what}: ipopt converged ({best.status}, alpha {'>' if best.sign > 0 else '<'} 0) but"
            f" the path leaves the range of motion between grid points: {worst.describe()}"
            " (control.feasible_rom_deg)",
            best,
        )
    if points:
        where = ", ".join(f"{p.theta:.4g}" for p in points)
        raise CollocationError(
            f"feasible VHC: {what}: ipopt converged ({best.status}) but alpha = 0 between grid points at"
            f" {problem.generator} = {where} rad",
            best,
        )
    try:
        orbit = integrate_orbit(
            reduced,
            problem.theta_start,
            problem.direction * np.sqrt(max(best.y[0], 0.0)),
            theta_end=problem.theta_end,
            stop_at_rest=problem.end_at_rest,
            max_excursion_rad=2.0 * (hi - lo) + 1.0,
        )
    except ImupipeError as err:
        raise ModelError(f"feasible VHC: {what}: the check by integration fails: {err}") from err
    reached = abs(float(orbit.theta[-1]) - problem.theta_end)
    if orbit.kind != "finite" or reached > max(1e-3 * (hi - lo), 1e-6):
        raise ModelError(
            f"feasible VHC: {what}: the integrated orbit ({orbit.kind}) stops at {problem.generator} ="
            f" {orbit.theta[-1]:.6g} rad, {reached:.3g} rad short of the end"
        )
    floor = max(problem.min_rate_rad_s, 1e-9)
    rel, rel_y = _rate_difference(orbit, th, sq, problem.direction, floor)
    if not rel_y <= problem.check_tol:
        raise CollocationError(
            f"feasible VHC: {what}: the integrated orbit's thetad^2 differs from the collocation's Y"
            f" by {rel_y:.3g} (relative) > {problem.check_tol:.3g}",
            best,
        )
    return FeasibleVhc(
        problem=problem,
        vhc=vhc,
        polynomials=polys if vhc.is_joint_generator else vhc.polynomials(),
        alpha_sign=best.sign,
        theta=th,
        thetadot_sq=y_all,
        rms_deviation_deg=rms,
        max_deviation_deg=mx,
        duration_s=duration,
        orbit_duration_s=float(orbit.period_s),
        rate_max_rel_diff=float(rel),
        y_max_rel_diff=float(rel_y),
        alpha_min_rel=float(np.min(alpha_dense)),
        objective_deg2=best.objective,
        ipopt_status=best.status,
        ipopt_iterations=best.iterations,
        solve_time_s=float(sum(a.time_s for a in attempts)),
        attempts=tuple(a.describe() for a in attempts),
        orbit=orbit,
    )


def _hermite_samples(problem: FeasibleVhcProblem, reduced: Any, y_nodes: np.ndarray) -> np.ndarray:
    """Y at nodes and midpoints: the node slopes from the dynamics, the Hermite cubic's midpoint value."""
    th = problem.grid()
    h = (problem.theta_end - problem.theta_start) / problem.n_intervals
    slopes = []
    for k, t in enumerate(th[::2]):
        a, b, g = reduced.coefficients(float(t))
        slopes.append(-2.0 * (b * y_nodes[k] + g) / a)
    sl = np.array(slopes)
    mid = 0.5 * (y_nodes[:-1] + y_nodes[1:]) + h / 8.0 * (sl[:-1] - sl[1:])
    out = np.empty(th.size)
    out[::2] = y_nodes
    out[1::2] = mid
    return out


def _rate_difference(
    orbit: Any, theta: np.ndarray, rate: np.ndarray, direction: float, floor: float
) -> tuple[float, float]:
    """``thetad_orbit`` at the grid's theta (root finding in t on the dense output) against ``rate = sqrt(Y)``:
    ``(max |thetad_orbit - rate| / max(rate, floor), max |thetad_orbit^2 - Y| / max(Y, floor^2))``."""
    ts, th = np.asarray(orbit.t_s), np.asarray(orbit.theta) * direction
    worst_rate, worst_y = 0.0, 0.0
    for target, r in zip(theta, rate, strict=True):
        tt = target * direction
        j = int(np.searchsorted(th, tt))
        if j <= 0:
            t_hit = 0.0
        elif j >= th.size:
            t_hit = float(ts[-1])
        else:
            a, b = float(ts[j - 1]), float(ts[j])
            fa = orbit.state(a)[0] * direction - tt
            fb = orbit.state(b)[0] * direction - tt
            t_hit = (
                a
                if fa == 0
                else b
                if fb == 0 or fa * fb > 0
                else float(brentq(lambda t, tt=tt: orbit.state(t)[0] * direction - tt, a, b, xtol=1e-14))
            )
        thd = orbit.state(t_hit)[1] * direction
        worst_rate = max(worst_rate, abs(thd - r) / max(r, floor))
        worst_y = max(worst_y, abs(thd * thd - r * r) / max(r * r, floor * floor))
    return float(worst_rate), float(worst_y)
