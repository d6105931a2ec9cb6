"""Solutions of the reduced dynamics (eq. 4.39): closed orbits (eq. 4.44) and finite (rest-to-rest) motions.

``integrate_orbit`` integrates ``thetadd = -(beta thetad^2 + gamma)/alpha`` from ``(theta0, thetad0)`` with
DOP853 (rtol = atol = 1e-12) and stops at the first of:

* ``alpha(theta) -> 0`` (``|alpha|`` below 1e-3 of its start value): :class:`SingularityError` naming the
  point - the reduced dynamics cannot pass ``alpha = 0`` unless ``beta thetad^2 + gamma`` vanishes there too;
* a return to the section through the start point normal to the phase velocity, in the start direction and
  within ``closure_tol`` of the start: a closed orbit of period ``T`` (kind ``"periodic"``);
* ``theta = theta_end`` or, with ``stop_at_rest``, ``thetad = 0``: a finite motion (kind ``"finite"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import OdeSolution, solve_ivp
from scipy.optimize import brentq

from imupipe.errors import ModelError, SingularityError

from .integral import IntegralOfMotion, integral_of_motion, regular_interval
from .reduced import ReducedDynamics

_RTOL = 1e-12
_ATOL = 1e-12
#: Longest integration :func:`integrate_orbit` searches for a closure or an end [s].
DEFAULT_T_MAX_S = 100.0


@dataclass(frozen=True, eq=False)
class Orbit:
    """A solution ``theta*(t)`` of the reduced dynamics on ``[0, period_s]``.

    Attributes:
        reduced: The reduced dynamics it solves.
        kind: ``"periodic"`` (closed orbit, ``theta*(t + T) = theta*(t)``) or ``"finite"``.
        period_s: Period (periodic) or duration (finite) [s].
        t_s, theta, thetadot, thetaddot: Samples on a uniform grid over ``[0, period_s]`` ((N,) each; [s],
            [rad], [rad/s], [rad/s^2]).
        integral: ``I(.; theta0, thetad0)`` on a domain covering the orbit (eq. 4.40).
        closure_error: ``|x(T) - x(0)|`` in the phase plane (periodic), else 0.
        integral_max_abs: ``max |I|`` over the samples (should be ~1e-10 or less).
    """

    reduced: ReducedDynamics
    kind: str
    period_s: float
    t_s: np.ndarray
    theta: np.ndarray
    thetadot: np.ndarray
    thetaddot: np.ndarray
    integral: IntegralOfMotion
    closure_error: float
    integral_max_abs: float
    _dense: OdeSolution = field(repr=False)

    @property
    def theta0(self) -> float:
        """theta at the start of the orbit [rad]."""
        return float(self.theta[0])

    @property
    def thetadot0(self) -> float:
        """theta rate at the start of the orbit [rad/s]."""
        return float(self.thetadot[0])

    def wrap(self, t: float) -> float:
        """Time folded into ``[0, T]`` (periodic) or clipped to it (finite)."""
        if self.kind == "periodic":
            return float(np.mod(t, self.period_s))
        return float(np.clip(t, 0.0, self.period_s))

    def state(self, t: float) -> tuple[float, float, float]:
        """``(theta*, thetad*, thetadd*)`` at time ``t`` [s] (dense output, accurate to ~1e-11)."""
        th, thd = self._dense(self.wrap(t))
        return float(th), float(thd), float(self.reduced.thetaddot(float(th), float(thd)))


def _rhs(reduced: ReducedDynamics):  # type: ignore[no-untyped-def]
    def f(_t: float, x: np.ndarray) -> np.ndarray:
        return np.array([x[1], reduced.thetaddot(float(x[0]), float(x[1]))])

    return f


def _singularity(
    reduced: ReducedDynamics, theta_hit: float, direction: float, theta0: float, generator: str
) -> SingularityError:
    a_hit = reduced.alpha(theta_hit)
    root = theta_hit
    step = 1e-4 * max(1.0, abs(theta_hit))
    th = theta_hit
    for _ in range(10000):
        nxt = th + direction * step
        if np.sign(reduced.alpha(nxt)) != np.sign(a_hit):
            root = brentq(reduced.alpha, min(th, nxt), max(th, nxt), xtol=1e-14)
            break
        th = nxt
    a, b, g = reduced.coefficients(root)
    return SingularityError(
        f"alpha(theta) = 0 at {generator} = {root:.6g} rad (reached from theta0 = {theta0:.6g} rad): the reduced"
        f" dynamics alpha thetadd + beta thetad^2 + gamma = 0 has an unbounded thetadd there (gamma = {g:.3g} != 0),"
        " so no motion from this initial condition passes it; change the VHC or the initial condition",
        theta=root,
        theta0=theta0,
    )


def integrate_orbit(
    reduced: ReducedDynamics,
    theta0: float,
    thetadot0: float = 0.0,
    *,
    theta_end: float | None = None,
    stop_at_rest: bool = False,
    t_max_s: float = DEFAULT_T_MAX_S,
    max_excursion_rad: float = 2.0 * np.pi,
    closure_tol: float = 1e-7,
    samples: int = 801,
) -> Orbit:
    """Integrate the reduced dynamics from ``(theta0, thetad0)`` and classify the motion (see module doc).

    Raises:
        SingularityError: ``alpha(theta) = 0`` is reached (or holds at the start).
        ModelError: the start is an equilibrium, theta leaves ``theta0 +- max_excursion_rad``, or no closure /
            end within ``t_max_s``.
    """
    generator = reduced.vhc.generator
    a0 = reduced.alpha(theta0)
    q0 = reduced.vhc.phi(theta0)
    alpha_scale = float(
        np.linalg.norm(reduced.model.M(q0)[reduced.model.passive_index])
        * np.linalg.norm(reduced.vhc.phi(theta0, 1))
    )
    if abs(a0) <= 1e-9 * alpha_scale:
        raise SingularityError(
            f"alpha(theta0) = 0 at {generator} = {theta0:.6g} rad: no motion starts there", theta=theta0
        )
    thdd0 = reduced.thetaddot(theta0, thetadot0)
    f0 = np.array([thetadot0, thdd0])
    if np.linalg.norm(f0) < 1e-12:
        raise ModelError(
            f"({generator}, rate) = ({theta0}, {thetadot0}) is an equilibrium of the reduced dynamics: no motion"
        )
    x0 = np.array([theta0, thetadot0])

    def ev_alpha(_t: float, x: np.ndarray) -> float:
        return reduced.alpha(float(x[0])) / a0 - 1e-3

    ev_alpha.terminal = True  # type: ignore[attr-defined]

    t_start = [0.0]  # start of the current segment: no event fires at a segment's first point

    def ev_section(t: float, x: np.ndarray) -> float:
        value = float(f0 @ (x - x0))
        return value if t > t_start[0] else abs(value) + 1.0

    ev_section.terminal = True  # type: ignore[attr-defined]
    ev_section.direction = 1.0  # type: ignore[attr-defined]

    def ev_escape(_t: float, x: np.ndarray) -> float:
        return max_excursion_rad - abs(float(x[0]) - theta0)

    ev_escape.terminal = True  # type: ignore[attr-defined]
    events = [ev_alpha, ev_section, ev_escape]
    if theta_end is not None:

        def ev_end(_t: float, x: np.ndarray) -> float:
            return float(x[0] - theta_end)

        ev_end.terminal = True  # type: ignore[attr-defined]
        events.append(ev_end)
    if stop_at_rest:

        def ev_rest(t: float, x: np.ndarray) -> float:
            if t > t_start[0]:
                return float(x[1])
            moving = float(x[1]) or reduced.thetaddot(float(x[0]), 0.0)  # direction the rate is heading
            return float(np.sign(moving)) * (abs(float(x[1])) + 1.0)

        ev_rest.terminal = True  # type: ignore[attr-defined]
        events.append(ev_rest)

    scale = max(1.0, float(np.linalg.norm(x0)))
    ts: list[float] = [0.0]
    interpolants: list[object] = []
    x, kind = x0, ""
    for _ in range(200):
        sol = solve_ivp(
            _rhs(reduced),
            (t_start[0], t_max_s),
            x,
            method="DOP853",
            rtol=_RTOL,
            atol=_ATOL,
            events=events,
            dense_output=True,
        )
        ts.extend(sol.sol.ts[1:].tolist())
        interpolants.extend(sol.sol.interpolants)
        if sol.t_events[0].size:
            th_hit, thd_hit = sol.y_events[0][0]
            raise _singularity(reduced, float(th_hit), float(np.sign(thd_hit) or 1.0), theta0, generator)
        if sol.t_events[2].size:
            raise ModelError(
                f"{generator} leaves {theta0:.6g} +- {max_excursion_rad:.3g} rad from ({theta0}, {thetadot0}):"
                " the reduced dynamics has no closed orbit or rest point there"
            )
        if any(ev.size for ev in sol.t_events[3:]):
            kind = "finite"
            break
        if sol.t_events[1].size:
            if np.linalg.norm(sol.y_events[1][0] - x0) < closure_tol * scale:
                kind = "periodic"
                break
            t_start[0], x = float(sol.t[-1]), sol.y[:, -1]
            continue
        break
    if not kind:
        raise ModelError(
            f"no closed orbit, end point or rest reached within t_max = {t_max_s} s from "
            f"({generator}, rate) = ({theta0}, {thetadot0}): the motion does not return"
        )
    period = float(ts[-1])
    dense = OdeSolution(np.array(ts), interpolants)
    t = np.linspace(0.0, period, samples)
    th, thd = dense(t)
    thdd = np.array([reduced.thetaddot(float(a), float(b)) for a, b in zip(th, thd, strict=True)])
    closure = float(np.linalg.norm(dense(period) - x0)) if kind == "periodic" else 0.0
    width = max(float(np.ptp(th)), 1e-3)
    th_min, th_max = float(th.min()), float(th.max())
    lo_reg, hi_reg = regular_interval(reduced, theta0, th_min - width, th_max + width)
    # A margin for perturbed states, kept well away from any alpha = 0 (a pole of beta/alpha, gamma/alpha).
    lo = th_min - max(0.0, min(0.25 * width, 0.5 * (th_min - lo_reg)))
    hi = th_max + max(0.0, min(0.25 * width, 0.5 * (hi_reg - th_max)))
    integral = integral_of_motion(reduced, theta0, thetadot0, (lo, hi))
    i_max = float(np.max(np.abs(integral.value(th, thd))))
    return Orbit(reduced, kind, period, t, th, thd, thdd, integral, closure, i_max, dense)
