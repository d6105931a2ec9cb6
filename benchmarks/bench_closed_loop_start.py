"""Why the default closed loop of a feasible sit-to-stand from rest does not converge (issue 12): measurements.

For each finished run directory (``imupipe run`` on ``imupipe synth [--preset NAME]``, every default except
``[input]``) the script loads the run's controller from its stage cache (``.cache/control.pkl``: ``pickle.load`` of
it is the artifact, see :mod:`imupipe.pipeline.cache`) and prints, for the closed loop of the full nonlinear model
(``"sampled"`` at 1 kHz, as the simulation stage runs it unless said otherwise), ``|x_perp|`` at the start and at
the arrival, its largest value, the arrival's shift [s] and the peak torque [N m]:

* the motion: generator weights, duration, ``thetadd0 = -gamma/alpha`` at the rest start, the slowest rate
  ``thetad*`` over the middle of the motion (the design's authority over ``I`` scales with it: eq. 4.62-4.64,
  ``2 thetad* / alpha``), whether the hip rises from the first samples (a seat would bear nothing);
* (c) the start: the motion's start posture and centre of mass, what +0.02 on every joint does before the
  controller acts (:func:`imupipe.simulation.start.start_departure`: the centre of mass's shift, the unplanned
  gravity torque about the passive joint, theta's acceleration), the same for a start that keeps the centre of
  mass (every actuated joint +0.02, the passive joint solved for it: :func:`com_kept_offset`) and its loop;
* today's loop from ``simulation.perturbation_rad`` 0.02, 0.01, 0.005 and 0 (the sampled-mode floor at arrival),
  and from +0.02 with ``Q = I`` (the weights before the feasible motion's y weights);
* every joint -0.02 (behind the motion), and an offset along the path only (``theta`` +0.04, ``y = 0``);
* remedy (1a): the finite-horizon problem started at seat-off of the nominal motion (hip +0.02 m);
* remedy (1b): a plant whose seat supplies the passive joint's torque so that ``theta`` follows the path's reduced
  dynamics ``alpha thetadd + beta thetad^2 + gamma = 0`` (eq. 4.39) until ``theta`` leaves its seated value by
  the seat clearance;
* remedy (3): the motion started at the seated ``theta0`` at a nonzero rate (0.3 and 1.0 rad/s);
* stiffer ``y`` weights (``Q_y`` 1e3 and 1e4, ``Q_yd`` 30 and 100);
* the sampled hold's floor: the exact start at 1 and 4 kHz;
* remedy (2)'s premise: a time-indexed LQR on the full linearisation ``(q - q*(t), qd - qd*(t))`` (no coordinate
  singular at rest: it sees the effect of ``y`` on ``thetadd`` from the first instant), from 0.002 and 0.02;
* ``--design``: the feasible motion's design re-solved from the run's own problem (``control.json``
  ``feasible_constraint``, the model of ``.cache/model.pkl``) with one option changed - another rate floor
  (``feasible_min_rate_fraction`` alone, as before c12c's absolute floor, or an absolute ``min_rate_rad_s``), a larger start acceleration (``min_rest_accel_rad_s2``), a larger
  ``alpha_margin``, the other sign of alpha, no range of motion - its controller synthesised as the run's
  (same Q, R, grid) and
  its closed loop from +0.02: besides the loop's figures, the motion's duration, the largest joint RMS
  deviation from the fitted path, ``|alpha|`` at its smallest (relative to its scale) and the posture's
  extremes (largest hip flexion, largest knee angle: > 0 is hyperextension) [deg].

* ``--mismatch``: model error, every plant segment mass scaled by ``1 + m`` (``simulation.mass_mismatch``): why the
  plain law does not converge - the nominal torque ``u*`` and the offset at which a proportional law balances the
  unmatched ``(s - 1) u*`` quasi-statically, ``y = K_y^-1 (s - 1) K u*`` (:func:`quasi_static_offset`) at four
  instants, and the loop's ``I``, ``|y|``, ``|yd|`` at the arrival - and the loop with the mass estimate
  (``simulation.mass_estimate_time_constant_s``, :mod:`imupipe.simulation.mass_estimate`) at m = -0.2, -0.1,
  +0.1, +0.2.

Run: ``python benchmarks/bench_closed_loop_start.py [--design | --mismatch] RUN_DIR [RUN_DIR ...]`` (a few seconds per row,
10-60 s per design row); the results
of the three issue-12 trials are in ``benchmarks/CLOSED_LOOP_START.md``.
"""

from __future__ import annotations

import argparse
import json
import pickle
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import interp1d
from scipy.optimize import brentq

from imupipe.balance.seat import joint_height_m
from imupipe.constants import DEG_PER_RAD
from imupipe.control.feasible import FeasibleVhcProblem
from imupipe.control.law import TransverseController
from imupipe.control.synthesis import build_controller_problem, synthesise_controller
from imupipe.dynamics.orbit import Orbit, integrate_orbit
from imupipe.dynamics.transverse import transverse_linearisation
from imupipe.errors import ImupipeError
from imupipe.pipeline.control_chain import synthesise
from imupipe.simulation.closed_loop import SimulationOptions, initial_state, simulate_closed_loop
from imupipe.simulation.perturbed import simulate_perturbed
from imupipe.simulation.start import start_departure

SEAT_CLEARANCE_M = 0.02  # motion.seat_clearance_m's default


def load_controller(run_dir: Path) -> TransverseController:
    """The controller of a finished run (its cached control artifact)."""
    with open(run_dir / ".cache" / "control.pkl", "rb") as stream:
        return pickle.load(stream).controller  # type: ignore[no-any-return]


def _row(tag: str, run: Callable[[], Any]) -> None:
    try:
        d = run().to_json()
    except (ImupipeError, ValueError) as err:
        print(f"  {tag}: fails: {str(err)[:140]}")
        return
    arrival = (
        f"arrival {d.get('arrival_delay_s', 0.0):+.2f} s"
        if d.get("arrived", True)
        else "not arrived within the simulated time"
    )
    print(
        f"  {tag}: |x_perp| {d['transverse_norm_initial']:.3f} -> {d['transverse_norm_final']:.3f}"
        f" (max {max(d['transverse_norm_per_period']):.3f}), {arrival},"
        f" peak {d['max_abs_torque_nm']:.0f} N m",
        flush=True,
    )


def _resynthesise(
    c: TransverseController, orbit: Orbit, q_weights: object | None = None
) -> TransverseController:
    system = transverse_linearisation(c.system.model, c.system.vhc, orbit)
    q = np.diag(c.Q) if q_weights is None else q_weights
    return synthesise_controller(
        build_controller_problem(system, q, np.diag(c.R), torque_limit_nm=c.torque_limit_nm)
    )


class SeatHeldPlant:
    """The model, with a seat that supplies the passive joint's torque so that ``theta`` follows the path's reduced
    dynamics while ``|theta - theta_seated| < dtheta_rad`` (duck-types the plant of ``simulate_closed_loop``)."""

    def __init__(self, c: TransverseController, theta_seated: float, dtheta_rad: float) -> None:
        self.model, self.reduced = c.system.model, c.system.orbit.reduced
        self.w = c.system.vhc.theta_weights
        self.n, self.B = self.model.n, self.model.B
        self.theta_seated, self.dtheta_rad = theta_seated, dtheta_rad

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        th, thd = float(self.w @ q), float(self.w @ qd)
        free = self.model.forward_dynamics(q, qd, tau)
        if abs(th - self.theta_seated) >= self.dtheta_rad:
            return free
        unit = np.zeros(self.n)
        unit[self.model.passive_index] = 1.0
        per_nm = self.model.forward_dynamics(q, qd, tau + unit) - free  # qdd is affine in the passive torque
        k = (float(self.reduced.thetaddot(th, thd)) - float(self.w @ free)) / float(self.w @ per_nm)
        return free + k * per_nm


def tracking_lqr(c: TransverseController, offset_rad: float, r_weight: float = 1e-4) -> str:
    """A time-indexed finite-horizon LQR on the full linearisation along the motion (Q = I, R = r I), its
    nonlinear closed loop from every joint + ``offset_rad``: the largest and final ``||x - x*(t)||``."""
    s, model = c.system, c.system.model
    n, b, orbit = model.n, model.B, s.orbit
    ts = np.linspace(0.0, orbit.period_s, 801)
    xs, us, a_mats, b_mats = [], [], [], []
    for t in ts:
        th, thd, _ = orbit.state(float(t))
        q, qd = s.vhc.phi(th), s.vhc.phi(th, 1) * thd
        u = s.feedback_torque(q, qd, np.zeros(n - 1))
        dq, dv, minv = model.forward_dynamics_derivatives(q, qd, b @ u)
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:], a[n:, :n], a[n:, n:] = np.eye(n), dq, dv
        bm = np.zeros((2 * n, n - 1))
        bm[n:] = minv @ b
        xs.append(np.concatenate([q, qd]))
        us.append(u)
        a_mats.append(a)
        b_mats.append(bm)
    ai, bi = interp1d(ts, np.array(a_mats), axis=0), interp1d(ts, np.array(b_mats), axis=0)
    qw, rinv = np.eye(2 * n), np.eye(n - 1) / r_weight

    def riccati(t: float, p: np.ndarray) -> np.ndarray:
        pm, a, bm = p.reshape(2 * n, 2 * n), ai(t), bi(t)
        return -(a.T @ pm + pm @ a - pm @ bm @ rinv @ bm.T @ pm + qw).ravel()

    sol = solve_ivp(riccati, (ts[-1], 0.0), qw.ravel(), t_eval=ts[::-1], rtol=1e-8, atol=1e-10)
    p = sol.y.T[::-1].reshape(-1, 2 * n, 2 * n)
    gains = interp1d(ts, np.array([rinv @ bi(t).T @ p[i] for i, t in enumerate(ts)]), axis=0)
    xi, ui = interp1d(ts, np.array(xs), axis=0), interp1d(ts, np.array(us), axis=0)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        tt = min(t, ts[-1])
        u = ui(tt) - gains(tt) @ (x - xi(tt))
        return np.concatenate([x[n:], model.forward_dynamics(x[:n], x[n:], b @ u)])

    x0 = xs[0] + np.concatenate([np.full(n, offset_rad), np.zeros(n)])
    run = solve_ivp(rhs, (0.0, ts[-1]), x0, t_eval=ts, rtol=1e-7, atol=1e-9)
    err = np.linalg.norm(run.y.T - np.array(xs)[: run.y.shape[1]], axis=1)
    return f"||x - x*|| {err[0]:.3f} -> {err[-1]:.3g} (max {err.max():.3g})"


def report(run_dir: Path) -> None:
    """Print the measurements of one run (see the module docstring)."""
    c = load_controller(run_dir)
    s = c.system
    orbit, model, n = s.orbit, s.model, s.model.n
    alpha, _, gamma = orbit.reduced.coefficients(orbit.theta0)
    q = np.array([s.vhc.phi(th) for th in orbit.theta])
    hip_z = joint_height_m(model.pin_model, q, "hip")
    k = len(orbit.t_s)
    first = np.searchsorted(orbit.t_s, 0.2)
    print(
        f"[{run_dir}] generator {s.vhc.generator} w {s.vhc.theta_weights.tolist()}, T {orbit.period_s:.3f} s,"
        f" thetadd0 {-gamma / alpha:.3f} rad/s^2, thetad* {orbit.thetadot[k // 10 : -k // 5].min():.3f} rad/s at"
        f" the slowest (middle), hip rising over the first 0.2 s: {bool(np.all(np.diff(hip_z[:first]) > 0))}"
    )

    def sim(
        offset: np.ndarray, plant: Any = None, ctl: TransverseController = c, mode: str = "sampled"
    ) -> Any:
        opts = SimulationOptions(mode=mode, periods=1, initial_offset=tuple(offset) + (0.0,) * n)
        return simulate_closed_loop(ctl, opts, plant=plant)

    start_rows(c)
    for pr in (0.02, 0.01, 0.005, 0.0):
        _row(f"today, every joint +{pr}", lambda pr=pr: sim(np.full(n, pr)))
    identity = _resynthesise(c, orbit, np.ones(2 * n - 1))
    _row("Q = I (before c12b), every joint +0.02", lambda: sim(np.full(n, 0.02), ctl=identity))
    _row("today, every joint -0.02", lambda: sim(np.full(n, -0.02)))
    direction = float(np.sign(orbit.theta[-1] - orbit.theta0))
    along = s.vhc.phi(orbit.theta0 + 0.04 * direction) - s.vhc.phi(orbit.theta0)
    _row("along the path only (theta +0.04, y = 0)", lambda: sim(along))
    off = np.full(n, 0.02)
    i = int(np.argmax(hip_z > hip_z[0] + SEAT_CLEARANCE_M))
    th_end = float(orbit.theta[-1])

    def from_(th0: float, thd0: float) -> TransverseController:
        return _resynthesise(c, integrate_orbit(orbit.reduced, th0, thd0, theta_end=th_end))

    _row(
        f"(1a) motion from seat-off (t {orbit.t_s[i]:.2f} s, thetad {orbit.thetadot[i]:.2f} rad/s), +0.02",
        lambda: sim(off, ctl=from_(float(orbit.theta[i]), float(orbit.thetadot[i]))),
    )
    dtheta = abs(float(orbit.theta[i]) - orbit.theta0)
    seated = orbit.theta0 + 0.02 * float(s.vhc.theta_weights.sum())
    _row(
        f"(1b) seat holds the passive joint until |dtheta| {dtheta:.3f} rad, +0.02",
        lambda: sim(off, plant=SeatHeldPlant(c, seated, dtheta)),
    )
    for rate in (0.3, 1.0):
        _row(
            f"(3) motion from theta0 at {rate} rad/s, +0.02",
            lambda rate=rate: sim(off, ctl=from_(orbit.theta0, rate)),
        )
    m = s.n_inputs
    for q_y, q_yd in ((1e3, 30.0), (1e4, 100.0)):
        stiff = _resynthesise(c, orbit, [1.0] + [q_y] * m + [q_yd] * m)
        _row(f"Q_y {q_y:g}, Q_yd {q_yd:g}, +0.02", lambda stiff=stiff: sim(off, ctl=stiff))
    for rate in (1000.0, 4000.0):  # the sampled hold's floor at the arrival, from the exact start
        opts = SimulationOptions(mode="sampled", periods=1, control_rate_hz=rate)
        _row(f"exact start, sampled at {rate:g} Hz", lambda opts=opts: simulate_closed_loop(c, opts))
    for pr in (0.002, 0.02):
        print(
            f"  (2) time-indexed LQR on the full state, every joint +{pr}: {tracking_lqr(c, pr)}", flush=True
        )


def com_kept_offset(c: TransverseController, offset_rad: float) -> np.ndarray:
    """Every actuated joint + ``offset_rad``, the passive joint offset so that the centre of mass's horizontal
    position stays the motion start's: a start the body balances as the motion's own (no unplanned gravity
    torque about the passive joint)."""
    model, orbit = c.system.model, c.system.orbit
    q0, _ = orbit.reduced.full_state(orbit.theta0, orbit.thetadot0)
    p, x0 = model.passive_index, float(model.com_in_world_m(q0)[0])

    def shift(a: float) -> float:
        d = np.full(model.n, offset_rad)
        d[p] = a
        return float(model.com_in_world_m(q0 + d)[0]) - x0

    d = np.full(model.n, offset_rad)
    d[p] = brentq(shift, -0.5, 0.5)
    return d


def start_rows(c: TransverseController) -> None:
    """(c): what the start offset does before the controller acts (:func:`imupipe.simulation.start.start_departure`)
    for +0.02 on every joint and for the centre-of-mass-kept offset of the same size, and the latter's loop."""
    model, n = c.system.model, c.system.model.n
    q0, _ = c.system.orbit.reduced.full_state(c.system.orbit.theta0, c.system.orbit.thetadot0)
    print(
        f"  motion start: q {np.round(DEG_PER_RAD * q0, 1).tolist()} deg, centre of mass"
        f" {model.com_in_world_m(q0)[0]:+.4f} m ahead of the ankle, passive gravity torque"
        f" {model.G(q0)[model.passive_index]:+.1f} N m"
    )
    for label, dq in (
        ("every joint +0.02", np.full(n, 0.02)),
        ("centre of mass kept", com_kept_offset(c, 0.02)),
    ):
        x0 = initial_state(c, np.concatenate([dq, np.zeros(n)]))
        d = start_departure(c, model, x0)
        xp = c.transverse_state(x0[:n], x0[n:])[1]
        print(
            f"  start {label} (dq {np.round(dq, 4).tolist()}): |x_perp| {np.linalg.norm(xp):.3f}, y"
            f" {np.round(xp[1:n], 3).tolist()}, centre of mass moved {100 * d['com_shift_m']:+.2f} cm, unplanned passive"
            f" gravity torque {d['passive_gravity_torque_change_nm']:+.1f} N m, thetadd {d['theta_accel_rad_s2']:.2f}"
            f" rad/s^2 (motion {d['planned_theta_accel_rad_s2']:.2f})",
            flush=True,
        )
    kept = com_kept_offset(c, 0.02)
    for hold in (False, True):
        opts = SimulationOptions(
            mode="sampled", periods=10, initial_offset=tuple(kept) + (0.0,) * n, hold_compensation=hold
        )
        _row(
            f"centre of mass kept, +0.02{' (hold compensation)' if hold else ''}",
            lambda opts=opts: simulate_closed_loop(c, opts),
        )


#: The design variants of ``--design``: a label and the :class:`FeasibleVhcProblem` options changed
#: (``min_rate_fraction``: the rate floor as a fraction of the recorded mean rate, as the config key).
DESIGNS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("as the run (control.json min_rate_rad_s)", {}),
    ("rate floor 0.25 x the recorded mean, no absolute floor (before c12c)", {"min_rate_fraction": 0.25}),
    ("absolute rate floor 0.2 rad/s", {"min_rate_rad_s": 0.2}),
    ("absolute rate floor 0.25 rad/s", {"min_rate_rad_s": 0.25}),
    ("rate floor 0.4 x the recorded mean", {"min_rate_fraction": 0.4}),
    ("rate floor 0.5 x the recorded mean", {"min_rate_fraction": 0.5}),
    ("rate floor 0.75 x the recorded mean", {"min_rate_fraction": 0.75}),
    ("start acceleration >= 2 rad/s^2, 120 intervals", {"min_rest_accel_rad_s2": 2.0, "n_intervals": 120}),
    ("start acceleration >= 3 rad/s^2, 120 intervals", {"min_rest_accel_rad_s2": 3.0, "n_intervals": 120}),
    ("alpha margin 0.1", {"alpha_margin": 0.1}),
    ("alpha < 0 (the other sign)", {"alpha_sign": -1}),
    ("no range of motion (as before c12b; the run's Q)", {"rom_deg": {}}),
    ("alpha < 0, no range of motion (as before c12b)", {"alpha_sign": -1, "rom_deg": {}}),
)


def feasible_problem(run_dir: Path, changes: dict[str, Any]) -> FeasibleVhcProblem:
    """The run's feasible problem (from ``control.json`` and the cached model) with ``changes`` applied."""
    block = json.loads((run_dir / "control.json").read_text())["feasible_constraint"]
    with open(run_dir / ".cache" / "model.pkl", "rb") as stream:
        model = pickle.load(stream)
    changes = dict(changes)
    keys = ("degree", "start_rate_rad_s", "end_at_rest", "alpha_margin", "min_rate_rad_s", "max_rate_rad_s")
    options: dict[str, Any] = {k: block[k] for k in (*keys, "min_rest_accel_rad_s2")}
    options["n_intervals"] = int(
        block["collocation"].split(", ")[1].split()[0]
    )  # "Hermite-Simpson, 60 intervals"
    if "min_rate_fraction" in changes:
        options["min_rate_rad_s"] = changes.pop("min_rate_fraction") * block["recorded"]["mean_rate_rad_s"]
    # the run's range of motion (a run before it had none: {} reproduces it); a change may replace it
    options["rom_deg"] = block.get("rom_deg", {})
    options.update(changes)
    weights = block["generator_weights"]
    return FeasibleVhcProblem(
        model,
        block["generator"],
        block["fitted_vhc_polynomials"],
        block["theta_start"],
        block["theta_end"],
        generator_weights=None if list(weights) == [block["generator"]] else weights,
        **options,
    )


def design_row(run_dir: Path, label: str, changes: dict[str, Any], offset_rad: float = 0.02) -> None:
    """One ``--design`` row: the re-solved motion, its controller as the run's, its loop from ``offset_rad``."""
    doc = json.loads((run_dir / "control.json").read_text())
    n_grid = tomllib.loads((run_dir / "config.resolved.toml").read_text())["control"]["n_grid"]
    try:
        problem = feasible_problem(run_dir, changes)
        r = problem.solve()
        art = synthesise(
            problem.model,
            problem.generator,
            r.polynomials,
            theta0=problem.theta_start,
            thetadot0=float(r.thetadot[0]),
            theta_end=problem.theta_end,
            stop_at_rest=problem.end_at_rest,
            q_weights=doc["Q_diag"],
            r_weights=doc["R_diag"],
            torque_limit_nm=None
            if all(v is None for v in doc["torque_limit_nm"])
            else doc["torque_limit_nm"],
            table_points=n_grid,
            riccati_tol=doc["riccati_tol"],
            generator_weights=problem.generator_weights,
        )
    except ImupipeError as err:
        print(f"  design {label}: refused: {str(err)[-150:]}", flush=True)
        return
    names = problem.model.joint_names
    q = np.array([r.vhc.phi(float(t)) for t in np.linspace(*problem.bounds, 201)])
    hip = float(DEG_PER_RAD * q[:, names.index("hip")].max()) if "hip" in names else float("nan")
    knee = float(DEG_PER_RAD * q[:, names.index("knee")].max()) if "knee" in names else float("nan")
    ankle = float(DEG_PER_RAD * q[:, names.index("ankle")].max()) if "ankle" in names else float("nan")
    print(
        f"  design {label}: T {r.duration_s:.2f} s, alpha {'>' if r.alpha_sign > 0 else '<'} 0 (|alpha| >="
        f" {r.alpha_min_rel:.3f} x scale), worst joint RMS {max(r.rms_deviation_deg.values()):.1f} deg, hip"
        f" up to {hip:.0f} deg, knee up to {knee:+.0f} deg, ankle up to {ankle:.0f} deg",
        flush=True,
    )
    n = problem.model.n
    # ten durations, as the simulation stage: a late motion arrives after one
    opts = SimulationOptions(mode="sampled", periods=10, initial_offset=(offset_rad,) * n + (0.0,) * n)
    _row(f"    every joint +{offset_rad}", lambda: simulate_closed_loop(art.controller, opts))


MISMATCHES = (-0.2, -0.1, 0.1, 0.2)
ESTIMATE_TIME_CONSTANT_S = 0.05  # the typical value of simulation.mass_estimate_time_constant_s


def quasi_static_offset(
    c: TransverseController, t_s: float, mass_scale: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(u*, y)`` at orbit time ``t_s``: the nominal torque [N m] and the offset [rad] at which the proportional
    law ``v = K_y y`` balances a plant ``mass_scale`` times the model (``ydd = v/s + (1 - 1/s) R``, ``R = -K u*``
    on the orbit, so ``v = (s - 1) K u*``; ``yd``, ``ydd`` and ``I`` held at 0)."""
    s = c.system
    th, thd, _ = s.orbit.state(t_s)
    q, qd = s.vhc.phi(th), s.vhc.phi(th, 1) * thd
    k, r = c.pfl_terms(q, qd)
    u_star = np.linalg.solve(k, -r)
    m = s.n_inputs
    k_y = c.gain(t_s)[:, 1 : m + 1]
    return u_star, np.linalg.solve(k_y, (mass_scale - 1.0) * k @ u_star)


def mismatch_rows(run_dir: Path) -> None:
    """The ``--mismatch`` rows of one run (see the module docstring)."""
    c = load_controller(run_dir)
    m, period = c.system.n_inputs, c.period_s
    print(
        f"[mismatch of {run_dir}] T {period:.2f} s, y = {[c.system.model.joint_names[i] for i in c.system.vhc.other_indices]}"
    )
    for frac in (0.0, 0.25, 0.5, 0.9):  # at the end itself K_y is singular (the terminal weight)
        u_star, y_plus = quasi_static_offset(c, frac * period, 1.2)
        print(
            f"  t {frac * period:.2f} s: u* {np.round(u_star, 1).tolist()} N m; at +0.2 the unmatched 0.2 u*"
            f" balanced by y = {np.round(y_plus, 3).tolist()} rad (at -0.2: the opposite)"
        )

    def run(mismatch: float, tc: float) -> Any:
        return simulate_perturbed(
            c,
            perturbation_rad=0.02,
            mass_mismatch=mismatch,
            periods=1,
            mode="sampled",
            mass_estimate_time_constant_s=tc,
        )

    for mismatch in MISMATCHES:
        try:
            res = run(mismatch, 0.0)
        except ImupipeError as err:
            print(f"  mismatch {mismatch:+}, the plain law: fails: {str(err)[:140]}")
        else:
            d = res.to_json()
            i = int(np.nonzero(res.tau_s >= period * (1 - 1e-9))[0][0]) if d["arrived"] else -1
            xp = res.x_perp[i]
            print(
                f"  mismatch {mismatch:+}, the plain law: at the arrival I {xp[0]:+.3f}, |y| {np.linalg.norm(xp[1 : m + 1]):.3f},"
                f" |yd| {np.linalg.norm(xp[m + 1 :]):.3f}"
            )
            _row(f"mismatch {mismatch:+}, the plain law", lambda res=res: res)
        _row(
            f"mismatch {mismatch:+}, mass estimate T_c {ESTIMATE_TIME_CONSTANT_S} s",
            lambda mismatch=mismatch: run(mismatch, ESTIMATE_TIME_CONSTANT_S),
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=Path, help="finished `imupipe run` output directories")
    parser.add_argument(
        "--design", action="store_true", help="only the feasible-design rows (DESIGNS), on runs with it"
    )
    parser.add_argument("--mismatch", action="store_true", help="only the model-error rows (mass mismatch)")
    args = parser.parse_args()
    for run_dir in args.run_dirs:
        if args.mismatch:
            mismatch_rows(run_dir)
            continue
        if not args.design:
            report(run_dir)
            continue
        print(f"[design of {run_dir}]", flush=True)
        for label, changes in DESIGNS:
            design_row(run_dir, label, changes)


if __name__ == "__main__":
    main()
