"""Closed-loop simulation of the full nonlinear model under the transverse controller (seed 004 eq. 4.10, 4.55).

The plant ``M(q) qdd + C(q, qd) qd + G(q) = B u`` (Pinocchio ABA) runs under the controller in one of two modes:

* ``"continuous"``: the control law inside the integrator's right-hand side - the
  continuous-time design of the theory, whose orbit is invariant, so the distance decays at the rate of the
  closed-loop multipliers; results are sampled at ``control_rate_hz``. Integrated by Dormand-Prince 5(4)
  (``rtol`` 1e-8, ``atol`` 1e-10): the tables make the law only piecewise smooth, which an 8th-order method
  pays for in rejected steps.
* ``"sampled"``: as an embedded controller runs: sampled at ``control_rate_hz`` from (optionally noisy)
  measurements, output held over the sample (zero-order hold), ``tau`` warm-started from the previous sample,
  the plant integrated by ``substeps`` RK4 steps per sample. The hold perturbs the orbit by O(1/rate): the
  distance settles at a floor instead of decaying to zero (cart-pendulum: ~4e-3 at 1 kHz, ~0.018 at 250 Hz);
  ``hold_compensation`` (the law evaluated half a sample ahead) restores the continuous decay.

The plant may differ from the controller's model (:func:`~imupipe.simulation.plant.scaled_plant`); in ``"sampled"``
mode the loop can measure the body's mass scale and scale the law's torque by it
(``mass_estimate_time_constant_s``, :mod:`imupipe.simulation.mass_estimate`).

The distance to the orbit is eq. (4.30): ``min_tau ||(q - q*(tau), qd - qd*(tau))||`` (Euclidean, SI units),
over a polygon through ``distance_points`` samples of the orbit (floor ~1e-8 at the default).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from imupipe.control.law import TransverseController
from imupipe.dynamics.model import PlanarModel
from imupipe.errors import ConfigError, ImupipeError, SimulationError

from .capacity import within_capacity
from .mass_estimate import MassScaleEstimate, check_time_constant, regression_terms, update
from .start import start_departure

#: A finite motion has arrived when its projection is within this fraction of the duration from the end.
_ARRIVAL_RTOL = 1e-9


@dataclass(frozen=True)
class SimulationOptions:
    """How to simulate.

    Attributes:
        mode: ``"continuous"`` or ``"sampled"`` (see the module docstring); noise needs ``"sampled"``.
        periods: Simulated time in orbit periods (durations for a finite motion) (>= 1).
        control_rate_hz: Controller sampling rate [Hz] (1000: an exoskeleton's loop).
        substeps: RK4 steps per control sample.
        initial_offset: Offset of ``(q, qd)`` (2n,) from the orbit's start ``(Phi(theta0), Phi' thetad0)``.
        noise_q: Std of the position measurement noise per joint [rad or m]; 0 = none.
        noise_qd: Std of the velocity measurement noise [rad/s or m/s]; 0 = none.
        seed: Seed of the noise generator.
        hold_compensation: ``"sampled"`` only: evaluate the law at the state predicted half a sample ahead
            (the controller's own model, the previous output), so the held output is the law's mean over the
            sample: the orbit-distance floor of the hold drops from O(1/rate) to O(1/rate^2). The recorded
            ``tau_s`` and ``x_perp`` are those of the sample's own state, not of the prediction.
        samples_per_period: Output samples per period in ``"continuous"`` mode (the control law is evaluated
            wherever the integrator needs it; ``control_rate_hz`` is then unused).
        distance_points: Orbit samples for the distance of eq. (4.30).
        max_distance: Stop with :class:`SimulationError` when the distance to the orbit exceeds this.
        mass_estimate_time_constant_s: ``"sampled"`` only: time constant [s] of the filtered estimate of the body's
            mass scale over the model's (:mod:`imupipe.simulation.mass_estimate`, from the measured rates'
            change under the applied torque), by which the law's torque is scaled; 0: no estimate (the
            model's masses).
    """

    mode: str = "continuous"
    periods: int = 10
    control_rate_hz: float = 1000.0
    substeps: int = 1
    initial_offset: tuple[float, ...] | None = None
    noise_q: float = 0.0
    noise_qd: float = 0.0
    seed: int = 0
    hold_compensation: bool = False
    samples_per_period: int = 200
    distance_points: int = 4001
    max_distance: float = 10.0
    mass_estimate_time_constant_s: float = 0.0

    def __post_init__(self) -> None:
        if self.periods < 1 or self.control_rate_hz <= 0 or self.substeps < 1:
            raise ConfigError(
                f"simulation: periods ({self.periods}), control_rate_hz ({self.control_rate_hz}) and"
                f" substeps ({self.substeps}) must be positive"
            )
        if self.mode not in ("continuous", "sampled"):
            raise ConfigError(f"simulation.mode: expected 'continuous' or 'sampled', got {self.mode!r}")
        if self.mode == "continuous" and (self.noise_q > 0 or self.noise_qd > 0):
            raise ConfigError("simulation.noise_q / noise_qd: sensor noise needs simulation.mode = 'sampled'")
        if check_time_constant(self.mass_estimate_time_constant_s) > 0 and self.mode != "sampled":
            raise ConfigError(
                "simulation.mass_estimate_time_constant_s: the mass estimate measures the rates' change over a"
                " control sample and needs simulation.mode = 'sampled'"
            )
        if self.noise_q < 0 or self.noise_qd < 0:
            raise ConfigError(f"simulation: noise std must be >= 0, got {self.noise_q}, {self.noise_qd}")


@dataclass(frozen=True)
class ClosedLoopResult:
    """A simulated closed loop, sampled at the control rate.

    Attributes:
        t_s: Times (N,) [s] (the control samples, or ``samples_per_period`` per period in continuous mode);
            q, qd: true joint states (N, n); u: applied efforts (N, n-1) [N m or N].
        tau_s: Projection of each sample onto the orbit (N,) [s]; x_perp: transverse states (N, 2n-1).
        orbit_distance: Distance to the orbit, eq. (4.30), (N,).
        period_s: The orbit's period (duration) [s].
        actuated_joints: Names of the columns of ``u``.
        capacity_nm: Capacity per actuated joint [N m] (inf = unknown).
        finite: The controller's motion is finite (rest-to-rest or to an end point), not a closed orbit. Orbital
            stabilisation does not correct the time along the motion, so a perturbed start arrives early or
            late, and past its end the state keeps moving (the end is not an equilibrium): the arrival (first
            sample whose projection reaches the end) is reported beside the final sample.
        start: The start state against the motion's start (:func:`imupipe.simulation.start.start_departure`:
            the unplanned theta acceleration, centre-of-mass shift, passive-joint gravity torque); None: not
            computed.
        mass_scale: The estimate of the body's mass scale the law used at each sample (N,) [-]
            (:mod:`imupipe.simulation.mass_estimate`); None: no estimate (the model's masses).
    """

    t_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    tau_s: np.ndarray
    x_perp: np.ndarray
    orbit_distance: np.ndarray
    period_s: float
    actuated_joints: tuple[str, ...]
    capacity_nm: dict[str, float]
    finite: bool = False
    start: dict[str, float] | None = None
    mass_scale: np.ndarray | None = None

    def _per_period(self, values: np.ndarray) -> np.ndarray:
        periods = max(int(round(self.t_s[-1] / self.period_s)), 1)  # a finite motion may arrive early
        k = np.minimum((self.t_s / self.period_s).astype(int), periods - 1)
        return np.array([values[k == i].max() for i in range(int(k.max()) + 1)])

    def distance_per_period(self) -> np.ndarray:
        """Max distance to the orbit within each period (P,)."""
        return self._per_period(self.orbit_distance)

    def transverse_norm_per_period(self) -> np.ndarray:
        """Max ``||x_perp||`` within each period (P,)."""
        return self._per_period(np.linalg.norm(self.x_perp, axis=1))

    def peak_torque_nm(self) -> dict[str, float]:
        """Largest |u| per actuated joint [N m]."""
        return {j: float(np.abs(self.u[:, i]).max()) for i, j in enumerate(self.actuated_joints)}

    def rms_torque_nm(self) -> dict[str, float]:
        """RMS of u per actuated joint [N m]."""
        return {j: float(np.sqrt(np.mean(self.u[:, i] ** 2))) for i, j in enumerate(self.actuated_joints)}

    def to_json(self) -> dict[str, object]:
        """The contract's ``simulation.json`` fields (plus per-period series)."""
        peak = self.peak_torque_nm()
        return {
            "periods": max(int(round(self.t_s[-1] / self.period_s)), 1),
            "period_s": float(self.period_s),
            "orbit_distance_initial": float(self.orbit_distance[0]),
            "orbit_distance_final": float(self.orbit_distance[-1]),
            "orbit_distance_per_period": self.distance_per_period().tolist(),
            "transverse_norm_per_period": self.transverse_norm_per_period().tolist(),
            "transverse_norm_initial": float(np.linalg.norm(self.x_perp[0])),
            "transverse_norm_final": float(np.linalg.norm(self.x_perp[-1])),
            "max_abs_torque_nm": float(max(peak.values())),
            "peak_torque_nm": peak,
            "rms_torque_nm": self.rms_torque_nm(),
            "capacity_nm": {j: (c if np.isfinite(c) else None) for j, c in self.capacity_nm.items()},
            "within_capacity": within_capacity(peak, self.capacity_nm),
            **(self._arrival() if self.finite else {}),
            **({"start": dict(self.start)} if self.start is not None else {}),
            **(self._mass_scale() if self.mass_scale is not None and self.mass_scale.size else {}),
        }

    def _mass_scale(self) -> dict[str, object]:
        """``mass_scale_estimate``: the estimate at the last sample, at the arrival (finite motion), its range."""
        assert self.mass_scale is not None
        out: dict[str, object] = {
            "final": float(self.mass_scale[-1]),
            "min": float(self.mass_scale.min()),
            "max": float(self.mass_scale.max()),
        }
        if self.finite:
            reached = np.nonzero(self.tau_s >= self.period_s * (1.0 - _ARRIVAL_RTOL))[0]
            out["at_arrival"] = float(self.mass_scale[int(reached[0]) if reached.size else -1])
        return {"mass_scale_estimate": out}

    def _arrival(self) -> dict[str, object]:
        reached = np.nonzero(self.tau_s >= self.period_s * (1.0 - _ARRIVAL_RTOL))[0]
        i = int(reached[0]) if reached.size else len(self.t_s) - 1
        return {
            "arrived": bool(reached.size),
            "arrival_time_s": float(self.t_s[i]),
            "arrival_delay_s": float(self.t_s[i] - self.period_s),
            "orbit_distance_at_arrival": float(self.orbit_distance[i]),
            "transverse_norm_at_arrival": float(np.linalg.norm(self.x_perp[i])),
        }


class ClosedLoopDiverged(SimulationError):
    """The closed loop left the orbit (distance above the bound, non-finite state, or the controller's domain).

    Attributes:
        t_s: Time of the failure [s]; distance: distance to the orbit there (eq. 4.30; inf if non-finite);
        reason: what happened, in words; partial: the samples up to the failure (None before the first one).
    """

    def __init__(
        self, message: str, *, t_s: float, distance: float, reason: str, partial: ClosedLoopResult | None
    ) -> None:
        super().__init__(message)
        self.t_s, self.distance, self.reason, self.partial = float(t_s), float(distance), reason, partial


class _OrbitPolygon:
    """The orbit in the full state space ``(q*, qd*)`` as a polygon, for eq. (4.30)."""

    def __init__(self, controller: TransverseController, points: int) -> None:
        orbit, vhc = controller.system.orbit, controller.system.vhc
        t = np.linspace(0.0, orbit.period_s, points)
        states = [orbit.state(float(ti)) for ti in t]
        self.x = np.array([np.concatenate([vhc.phi(th), vhc.phi(th, 1) * thd]) for th, thd, _ in states])

        self.periodic = controller.kind == "periodic"
        self.a, self.d = self.x[:-1], np.diff(self.x, axis=0)
        self.dd = np.maximum(np.einsum("ij,ij->i", self.d, self.d), 1e-300)

    def distance(self, x: np.ndarray) -> float:
        """Distance to the polygon: the nearest of every 16th vertex, then the segments within 32 of it."""
        i = int(np.argmin(np.sum((self.x[::16] - x) ** 2, axis=1))) * 16
        window = np.arange(i - 32, i + 32)
        m = self.a.shape[0]
        sl = window % m if self.periodic else window[(window >= 0) & (window < m)]
        a, d = self.a[sl], self.d[sl]
        s = np.clip(np.einsum("ij,ij->i", x - a, d) / self.dd[sl], 0, 1)
        near = float(np.sqrt(np.min(np.sum((x - a - s[:, None] * d) ** 2, axis=1))))
        if near > 0.05 * float(np.linalg.norm(self.d, axis=1).sum()):  # far away: search every segment
            s = np.clip(np.einsum("ij,ij->i", x - self.a, self.d) / self.dd, 0, 1)
            near = float(np.sqrt(np.min(np.sum((x - self.a - s[:, None] * self.d) ** 2, axis=1))))
        return near


def initial_state(controller: TransverseController, offset: np.ndarray | None = None) -> np.ndarray:
    """``(q, qd)`` (2n,) at the orbit's start plus ``offset``."""
    orbit = controller.system.orbit
    q0, qd0 = orbit.reduced.full_state(orbit.theta0, orbit.thetadot0)
    x0 = np.concatenate([q0, qd0])
    if offset is not None:
        off = np.asarray(offset, float)
        if off.shape != x0.shape:
            raise ConfigError(
                f"simulation.initial_offset: expected {x0.size} values (q then qd), got {off.size}"
            )
        x0 = x0 + off
    return x0


#: Right-hand-side evaluations per simulated second beyond which the continuous-mode integration is stopped
#: (working loops measured: cart-pendulum 570, human4 orbit 860, human4 rest-to-rest 13,500 per second).
_RHS_EVALS_PER_S = 100_000


def _continuous(
    controller: TransverseController,
    model: PlanarModel,
    x0: np.ndarray,
    t_end: float,
    t_eval: np.ndarray,
    distance_excess: Callable[[np.ndarray], float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The closed loop with the control law in the right-hand side (RK45): times and states (N, 2n) at
    ``t_eval``; for a finite motion only up to its arrival (the state's projection reaching the end of the
    motion), which is the last sample. ``distance_excess(x)`` > 0 (the state beyond the divergence bound) stops
    the integration there, its state the last sample: a diverging state otherwise drives the adaptive steps
    towards zero and the integration on for minutes (a tall, slow synthetic subject: > 13 min of CPU)."""
    n, b = model.n, model.B
    # A step size collapsing on a kink of the control law would otherwise run on for minutes: stop once the
    # evaluations outrun _RHS_EVALS_PER_S per simulated second (plus one second's worth to start).
    calls = [0]

    def rhs(_t: float, x: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] > _RHS_EVALS_PER_S * (_t + 1.0):
            raise SimulationError(
                f"closed loop (continuous mode): the integrator needed {calls[0]} evaluations by t = {_t:.4g} s "
                f"of {t_end:.4g} s: its steps collapse there (a kink of the control law, a stiff loop, or "
                "the loop leaving its domain); simulation.mode = 'sampled' simulates the sampled controller instead"
            )
        try:
            u = controller(x[:n], x[n:])
        except ImupipeError as err:
            raise SimulationError(f"closed loop at t = {_t:.4g} s: {err}") from err
        return np.concatenate([x[n:], model.forward_dynamics(x[:n], x[n:], b @ u)])

    events = []
    if controller.kind != "periodic":
        end = controller.period_s * (1.0 - _ARRIVAL_RTOL)
        vhc = controller.system.vhc

        def arrival(_t: float, x: np.ndarray) -> float:
            # only the projection: the rest of the control law is already evaluated by the right-hand side
            return controller.orbit_table.project(float(vhc.theta(x[:n])), float(vhc.theta(x[n:]))) - end

        arrival.terminal = True  # type: ignore[attr-defined]
        arrival.direction = 1.0  # type: ignore[attr-defined]
        events.append(arrival)
    if distance_excess is not None:

        def diverged(_t: float, x: np.ndarray) -> float:
            return distance_excess(x) if np.all(np.isfinite(x)) else 1.0

        diverged.terminal = True  # type: ignore[attr-defined]
        diverged.direction = 1.0  # type: ignore[attr-defined]
        events.append(diverged)
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        x0,
        method="RK45",
        rtol=1e-8,
        atol=1e-10,
        t_eval=t_eval,
        events=events or None,
        dense_output=bool(events),
    )
    if not sol.success:
        raise SimulationError(f"closed loop: integration failed at t = {sol.t[-1]:.4g} s ({sol.message})")
    ts, xs = np.asarray(sol.t), np.asarray(sol.y.T)
    fired = [
        (float(te[0]), ye[0])
        for te, ye in zip(sol.t_events or [], sol.y_events or [], strict=True)
        if te.size
    ]
    if fired:  # the terminal event that stopped it: its state is the last sample
        t_stop, x_stop = min(fired, key=lambda e: e[0])
        if ts.size == 0 or t_stop > ts[-1]:
            ts = np.append(ts, t_stop)
            xs = np.vstack([xs, np.asarray(x_stop)[None, :]])
    return ts, xs


def simulate_closed_loop(
    controller: TransverseController,
    options: SimulationOptions | None = None,
    *,
    plant: PlanarModel | None = None,
    capacity_nm: dict[str, float] | None = None,
) -> ClosedLoopResult:
    """Simulate the plant under ``controller`` (see the module docstring).

    Args:
        controller: The synthesised controller (its model is the nominal one).
        options: Duration, rate, initial offset, noise.
        plant: The simulated model; default the controller's (no mismatch).
        capacity_nm: Capacity per actuated joint [N m]; default the controller's torque limits.

    Raises:
        SimulationError: the state leaves the controller's domain, blows up or becomes non-finite.
    """
    opts = options or SimulationOptions()
    model = plant or controller.system.model
    n, b = model.n, model.B
    dt = (
        1.0 / opts.control_rate_hz
        if opts.mode == "sampled"
        else controller.period_s / opts.samples_per_period
    )
    steps = int(np.ceil(opts.periods * controller.period_s / dt))
    h = dt / opts.substeps
    rng = np.random.default_rng(opts.seed)
    polygon = _OrbitPolygon(controller, opts.distance_points)
    x = initial_state(controller, None if opts.initial_offset is None else np.asarray(opts.initial_offset))
    start = start_departure(controller, model, x)

    def f(state: np.ndarray, force: np.ndarray) -> np.ndarray:
        return np.concatenate([state[n:], model.forward_dynamics(state[:n], state[n:], force)])

    if opts.mode == "continuous":
        ts, xs = _continuous(
            controller,
            model,
            x,
            steps * dt,
            np.arange(steps + 1) * dt,
            lambda state: polygon.distance(state) - opts.max_distance,
        )
        steps = len(xs) - 1
    rows_x: list[np.ndarray] = []
    rows_t: list[float] = []
    rows_u: list[np.ndarray] = []
    rows_tau: list[float] = []
    rows_xp: list[np.ndarray] = []
    rows_d: list[float] = []
    rows_s: list[float] = []
    estimating = opts.mode == "sampled" and opts.mass_estimate_time_constant_s > 0
    estimate = MassScaleEstimate()
    last: tuple[np.ndarray, np.ndarray] | None = None  # the previous sample's measured (q, qd)
    caps = capacity_nm or {
        j: float(c) for j, c in zip(controller.actuated_joints, controller.torque_limit_nm, strict=True)
    }

    def partial() -> ClosedLoopResult | None:
        """The samples so far (for a diagnosis of a divergence)."""
        if not rows_x:
            return None
        xa = np.array(rows_x)
        return ClosedLoopResult(
            t_s=np.array(rows_t),
            q=xa[:, :n],
            qd=xa[:, n:],
            u=np.array(rows_u),
            tau_s=np.array(rows_tau),
            x_perp=np.array(rows_xp),
            orbit_distance=np.array(rows_d),
            period_s=controller.period_s,
            actuated_joints=controller.actuated_joints,
            capacity_nm=caps,
            finite=controller.kind != "periodic",
            start=start,
            mass_scale=np.array(rows_s) if estimating else None,
        )

    tau_prev: float | None = None
    force = np.zeros(n)
    compensate = opts.hold_compensation and opts.mode == "sampled"
    if compensate:
        # the prediction of the first sample needs an output held before it: the law's at the start (zero
        # torque would predict the body falling under gravity, a state off the orbit by ~dt g / 2)
        try:
            force = b @ controller.evaluate(x[:n], x[n:]).u
        except ImupipeError:
            pass  # the first sample's own evaluation reports it, with its time and distance
    finite_motion = controller.kind != "periodic"
    for step in range(steps + 1):
        if opts.mode == "continuous":
            x = xs[step]
        t_now = float(ts[step]) if opts.mode == "continuous" else step * dt
        finite = bool(np.all(np.isfinite(x)))
        dist = polygon.distance(x) if finite else float("inf")
        if not finite or dist > opts.max_distance:
            raise ClosedLoopDiverged(
                f"closed loop: distance to the orbit {dist:.3g} > {opts.max_distance:g} (or"
                f" non-finite state) at t = {t_now:.4g} s; the controller does not hold it",
                t_s=t_now,
                distance=dist,
                partial=partial(),
                reason=(
                    f"distance to the orbit {dist:.3g} exceeds the bound {opts.max_distance:g}"
                    if finite
                    else "the state became non-finite"
                ),
            )
        meas = x.copy()
        if opts.noise_q > 0 or opts.noise_qd > 0:
            meas += np.concatenate([rng.normal(0.0, opts.noise_q, n), rng.normal(0.0, opts.noise_qd, n)])
        now = meas
        if estimating and last is not None:  # eq. (2) of mass_estimate over the sample just held
            terms = regression_terms(controller, last, (now[:n], now[n:]), rows_u[-1], dt)
            estimate = update(estimate, terms, dt, opts.mass_estimate_time_constant_s)
        if compensate:
            nominal = controller.system.model
            qdd = nominal.forward_dynamics(meas[:n], meas[n:], force)
            meas = meas + 0.5 * dt * np.concatenate([meas[n:], qdd])
        try:
            out = controller.evaluate(meas[:n], meas[n:], tau_prev, estimate.scale)
            # the record is of the sample's own state: with the compensation the law saw the state half a
            # sample ahead, whose x_perp is not the state's (an exact start would read ~0.02, not 0)
            tau_now, xp_now = (
                (out.tau_s, out.x_perp)
                if not compensate
                else controller.transverse_state(now[:n], now[n:], tau_prev)
            )
        except ImupipeError as err:
            raise ClosedLoopDiverged(
                f"closed loop at t = {t_now:.4g} s: {err}",
                t_s=t_now,
                distance=dist,
                reason=str(err),
                partial=partial(),
            ) from err
        tau_prev = out.tau_s
        rows_x.append(x)
        rows_t.append(t_now)
        rows_u.append(out.u)
        rows_tau.append(tau_now)
        rows_xp.append(xp_now)
        rows_d.append(dist)
        rows_s.append(estimate.scale)
        last = (now[:n].copy(), now[n:].copy())
        if finite_motion and tau_now >= controller.period_s * (1.0 - _ARRIVAL_RTOL):
            break  # arrived: past its end a finite motion is not defined (the end is not an equilibrium)
        if step == steps or opts.mode == "continuous":
            continue
        force = b @ out.u
        for _ in range(opts.substeps):
            k1 = f(x, force)
            k2 = f(x + 0.5 * h * k1, force)
            k3 = f(x + 0.5 * h * k2, force)
            k4 = f(x + h * k3, force)
            x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    xs = np.array(rows_x)
    return ClosedLoopResult(
        mass_scale=np.array(rows_s) if estimating else None,
        t_s=np.array(rows_t),
        q=xs[:, :n],
        qd=xs[:, n:],
        u=np.array(rows_u),
        tau_s=np.array(rows_tau),
        x_perp=np.array(rows_xp),
        orbit_distance=np.array(rows_d),
        period_s=controller.period_s,
        actuated_joints=controller.actuated_joints,
        capacity_nm=caps,
        finite=controller.kind != "periodic",
        start=start,
    )
