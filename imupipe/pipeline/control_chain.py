"""The control chain: model + VHC + initial condition + weights -> orbit, controller, closed loop.

Used by the ``control`` and ``simulation`` stages (VHC fitted from data) and by ``imupipe control SPEC.toml``
(VHC given, :mod:`imupipe.pipeline.control_spec`): both run :func:`synthesise` and :func:`closed_loop`. It only
sequences library calls (:mod:`imupipe.dynamics`, :mod:`imupipe.control`, :mod:`imupipe.simulation`) and turns
their results into the contract's ``control.json`` / ``simulation.json`` (no timings in the run's, so reruns are
byte-identical).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from imupipe.config.schema import ControlConfig, ModelConfig
from imupipe.pipeline.params import select_params


@dataclass(frozen=True, eq=False)
class ControlArtifact:
    """What the control stage hands on: the controller and its ``control.json`` document."""

    controller: Any
    doc: dict[str, Any]
    solve_time_s: float


def planar_model(model: ModelConfig) -> Any:
    """The :class:`~imupipe.dynamics.model.PlanarModel` of a ``[model]`` section: its URDF with the passive joint,
    or the built-in human4 scaled to ``[model.human]``.

    Raises:
        ModelError: the URDF is not a planar serial chain, or the passive joint is not one of its joints.
    """
    from imupipe.dynamics.urdf import build_human4, load_urdf

    if model.urdf:
        return load_urdf(model.urdf, passive_joint=model.passive_joint)
    h = model.human
    return build_human4(h.height_m, h.mass_kg, preset=h.preset, passive_joint=model.passive_joint)


def synthesise(
    model: Any,
    generator: str,
    polynomials: Mapping[str, Sequence[float]],
    *,
    theta0: float,
    thetadot0: float,
    q_weights: Sequence[float],
    r_weights: Sequence[float],
    torque_limit_nm: float | Sequence[float] | None,
    table_points: int,
    stop_at_rest: bool = False,
    riccati_tol: float = 1e-8,
    theta_end: float | None = None,
    generator_weights: Mapping[str, float] | None = None,
    terminal_weight: Sequence[float] | None = None,
    t_max_s: float | None = None,
) -> ControlArtifact:
    """Orbit of the reduced dynamics from ``(theta0, thetadot0)``, transverse linearisation, Riccati, controller.

    ``theta_end``: end the motion there (a finite motion, finite-horizon Riccati); None: a closed orbit or, with
    ``stop_at_rest``, the first rest point. ``generator_weights``: ``{joint: w_j}`` when the generator is the
    combination ``theta = w^T q`` (:meth:`VirtualConstraint.from_polynomials`); None: a joint.
    ``torque_limit_nm``: one value for every actuated joint or one each [N m]; None: unlimited.
    ``terminal_weight``: diagonal of ``P(T)`` of a finite motion; None: ``Q``. ``t_max_s``: longest integration
    of the reduced dynamics [s]; None: :data:`~imupipe.dynamics.orbit.DEFAULT_T_MAX_S`.

    Raises:
        SingularityError: alpha(theta) = 0 on the way (no motion passes; the message says where).
        ModelError / NotStabilisableError / RiccatiNotConverged: from the library, with their reasons.
    """
    from imupipe.control.document import control_document
    from imupipe.control.synthesis import build_controller_problem, synthesise_controller
    from imupipe.dynamics.orbit import DEFAULT_T_MAX_S, integrate_orbit
    from imupipe.dynamics.reduced import VirtualConstraint, reduced_dynamics
    from imupipe.dynamics.transverse import transverse_linearisation

    vhc = VirtualConstraint.from_polynomials(model.joint_names, generator, polynomials, generator_weights)
    reduced = reduced_dynamics(model, vhc)
    orbit = integrate_orbit(
        reduced,
        theta0,
        thetadot0,
        theta_end=theta_end,
        stop_at_rest=stop_at_rest,
        t_max_s=DEFAULT_T_MAX_S if t_max_s is None else t_max_s,
    )
    system = transverse_linearisation(model, vhc, orbit)
    k, m = system.n_states, system.n_inputs
    q = list(q_weights) or [1.0] * k
    r = list(r_weights) or [1.0] * m
    problem = build_controller_problem(
        system,
        q,
        r,
        terminal_weight=terminal_weight,
        torque_limit_nm=torque_limit_nm,
        table_points=table_points,
        tol=riccati_tol,
    )
    controller = synthesise_controller(problem)
    doc = control_document(controller)
    solve_time = float(doc.pop("riccati_solve_time_s", controller.riccati_solve_time_s))  # the one wall time
    doc["riccati_tol"] = float(riccati_tol)
    return ControlArtifact(controller=controller, doc=doc, solve_time_s=solve_time)


def recorded_control(
    model: Any, recorded: Any, vhc_result: Any, phases: Sequence[Any], c: ControlConfig
) -> ControlArtifact:
    """The control stage's design on the recording: the fitted (or the nearest feasible) constraint, its orbit
    and controller, and the whole ``control.json`` (validity of the orbit, the recorded phases' check).

    Args:
        model: The :class:`~imupipe.dynamics.model.PlanarModel`.
        recorded: The recorded :class:`~imupipe.kinematics.AnglesResult`.
        vhc_result: The fitted constraints (:class:`~imupipe.vhc.fit.VhcResult`).
        phases: The motion generator's phases (``MotionArtifact.choice.phases``).
        c: ``[control]``.

    Returns:
        The controller and its ``control.json`` document.
    """
    from imupipe.control.constraint_choice import FeasibleSettings, OrbitStart, plan_control
    from imupipe.control.validity import orbit_validity
    from imupipe.dynamics.driven_angles import held_joints_json, model_angles
    from imupipe.dynamics.fitted_constraint import joint_constraint
    from imupipe.dynamics.recorded_phases import recorded_check, recorded_selection

    angles, held = model_angles(recorded, model.joint_names, c.shoulder_if_unmeasured_rad)
    fitted = joint_constraint(vhc_result, model.joint_names, c.phase, held)
    start = select_params(c, OrbitStart)
    feasible = select_params(c, FeasibleSettings, "feasible_")
    plan = plan_control(c.constraint, start, feasible, model, fitted, angles, phases, c.phase, c.Q)
    vhc = fitted.constraint
    art = synthesise(
        model,
        vhc.generator,
        plan.polynomials,
        theta0=plan.theta0_rad,
        thetadot0=plan.thetadot0_rad_s,
        theta_end=plan.theta_end_rad,
        stop_at_rest=plan.stop_at_rest,
        q_weights=list(plan.q_weights),
        r_weights=c.R,
        torque_limit_nm=c.torque_limit_nm,
        table_points=c.n_grid,
        riccati_tol=c.riccati_tol,
        generator_weights=None if vhc.is_joint_generator else vhc.weights_by_joint(),
    )
    doc, reduced = art.doc, art.controller.system.orbit.reduced
    doc["phase"] = c.phase
    if held:
        doc["held_joints"] = held_joints_json(held)
    doc.update(constraint=plan.constraint, constraint_reason=plan.reason, Q_source=plan.q_source)
    if plan.feasible_block is not None:
        doc["feasible_constraint"] = plan.feasible_block
    on_feasible = plan.constraint == "feasible"
    doc["validity"] = orbit_validity(
        art.controller.system,
        fitted.theta_range,
        theta0_given=plan.theta0_given,
        fitted=vhc if on_feasible else None,
    )
    doc["recorded"] = recorded_check(reduced, model, vhc, angles, phases, c.phase, c.recorded_max_phases)
    n_kind = sum(p.kind == c.phase for p in phases)
    doc["recorded_phases"] = recorded_selection(len(doc["recorded"]), n_kind, c.recorded_max_phases)
    return art  # its doc, completed in place


def headline(doc: Mapping[str, Any]) -> dict[str, Any]:
    """The control stage's headline from ``control.json``: generator, orbit kind, period [s], Riccati residual
    and the largest closed-loop Floquet multiplier's modulus (when any)."""
    mags = [abs(complex(*m)) for m in doc.get("closed_loop_multipliers", [])]
    out = {
        "generator": doc["generator"],
        "kind": doc["kind"],
        "period_s": doc["period_s"],
        "residual": doc["riccati_residual"],
    }
    if mags:
        out["max_closed_loop_multiplier"] = max(mags)
    return out


def closed_loop(
    artifact: ControlArtifact,
    *,
    periods: int,
    perturbation_rad: float,
    mass_mismatch: float,
    seed: int,
    control_rate_hz: float,
    mode: str,
    body_mass_kg: float | None = None,
    **noise: Any,
) -> Any:
    """The closed loop of the full nonlinear model (:func:`~imupipe.simulation.simulate_perturbed`): from the
    orbit's start offset by ``perturbation_rad`` on every joint [rad or m], the plant's masses scaled by
    ``1 + mass_mismatch``, ``periods`` periods (or horizons), the controller at ``control_rate_hz`` [Hz] in
    ``"sampled"`` mode; torques judged against the human capacity for ``body_mass_kg`` [kg] (None: the torque
    limits only). ``noise``: ``noise_q``, ``noise_qd``, ``hold_compensation`` of
    :class:`~imupipe.simulation.SimulationOptions` (a spec's; the run uses their defaults).

    Raises:
        ClosedLoopDiverged: the loop leaves the orbit. SimulationError, ConfigError: from the library.
    """
    from imupipe.simulation import simulate_perturbed

    return simulate_perturbed(
        artifact.controller,
        perturbation_rad=perturbation_rad,
        mass_mismatch=mass_mismatch,
        body_mass_kg=body_mass_kg,
        mode=mode,
        periods=periods,
        control_rate_hz=control_rate_hz,
        seed=seed,
        **noise,
    )


def simulate(
    artifact: ControlArtifact,
    *,
    periods: int,
    perturbation_rad: float,
    mass_mismatch: float,
    seed: int,
    control_rate_hz: float,
    mode: str = "sampled",
    body_mass_kg: float | None = None,
    allow_divergence: bool = False,
    hold_compensation: bool = False,
    mass_estimate_time_constant_s: float = 0.0,
) -> tuple[Any, dict[str, Any]]:
    """Closed loop of the full nonlinear model from the orbit's start offset by ``perturbation_rad`` on every
    joint, the plant's masses scaled by ``1 + mass_mismatch``; returns the result and ``simulation.json``.
    Torques are compared with the human capacity for ``body_mass_kg`` (None: the torque limits only).
    ``allow_divergence``: a closed loop that leaves the orbit is recorded (``"status": "diverged"``, the reason,
    the time, the distance; the result is the samples up to then, or None) instead of raised.
    ``hold_compensation``: the sampled loop's half-sample prediction; ``mass_estimate_time_constant_s``: the
    sampled loop's estimate of the body's mass scale (both :class:`~imupipe.simulation.SimulationOptions`)."""
    from imupipe.simulation import ClosedLoopDiverged
    from imupipe.simulation.verdict import closed_loop_verdict

    controller = artifact.controller
    loop: dict[str, Any] = {  # the loop of both runs: the perturbed start and, when it fails, the exact one
        "periods": periods,
        "mass_mismatch": mass_mismatch,
        "seed": seed,
        "control_rate_hz": control_rate_hz,
        "mode": mode,
        "body_mass_kg": body_mass_kg,
        "mass_estimate_time_constant_s": mass_estimate_time_constant_s,
    }
    try:
        result = closed_loop(
            artifact, perturbation_rad=perturbation_rad, hold_compensation=hold_compensation, **loop
        )
    except ClosedLoopDiverged as err:
        if not allow_divergence:
            raise
        doc = diverged_document(
            err,
            period_s=controller.period_s,
            periods=periods,
            perturbation_rad=perturbation_rad,
            mass_mismatch=mass_mismatch,
            seed=seed,
            mode=mode,
        )
        if mass_estimate_time_constant_s:
            doc["mass_estimate_time_constant_s"] = mass_estimate_time_constant_s
        doc.update(closed_loop_verdict(doc, perturbation_rad))
        return err.partial, _with_validity(doc, artifact.doc)
    doc = {"status": "completed", **result.to_json()}
    doc.update({"perturbation_rad": perturbation_rad, "mass_mismatch": mass_mismatch, "seed": seed})
    if mass_estimate_time_constant_s:
        doc["mass_estimate_time_constant_s"] = mass_estimate_time_constant_s
    doc.update(closed_loop_verdict(doc, perturbation_rad))
    if (
        doc.get("converging") is False
        and "transverse_norm_at_arrival" in doc
        and mode == "sampled"
        and not hold_compensation
        and perturbation_rad != 0
    ):
        # which part is the offset's: the same loop from the exact start shows what the hold alone leaves
        try:
            exact = closed_loop(artifact, perturbation_rad=0.0, **loop).to_json()
            doc["exact_start"] = {
                "control_rate_hz": control_rate_hz,
                "arrived": exact.get("arrived", False),
                "transverse_norm_at_arrival": exact.get("transverse_norm_at_arrival"),
                "max_abs_torque_nm": exact.get("max_abs_torque_nm"),
            }
        except ClosedLoopDiverged as err:
            doc["exact_start"] = {"control_rate_hz": control_rate_hz, "arrived": False, "diverged": str(err)}
        doc.update(closed_loop_verdict(doc, perturbation_rad))
    return result, _with_validity(doc, artifact.doc)


def _with_validity(doc: dict[str, Any], control_doc: Mapping[str, Any]) -> dict[str, Any]:
    """Carry the control stage's verdict on the orbit (inside the fitted VHC range or not) into the result."""
    validity = control_doc.get("validity")
    if isinstance(validity, Mapping):
        doc["orbit_within_fitted_range"] = validity.get("orbit_within_fitted_range")
        doc["orbit_diagnosis"] = validity.get("diagnosis")
    return doc


def diverged_document(
    err: Any,
    *,
    period_s: float,
    periods: int,
    perturbation_rad: float,
    mass_mismatch: float,
    seed: int,
    mode: str,
) -> dict[str, Any]:
    """``simulation.json`` of a closed loop that left the orbit: the diagnosis in words and numbers."""
    part = err.partial
    doc: dict[str, Any] = {
        "status": "diverged",
        "reason": err.reason,
        "message": str(err),
        "diverged_at_s": float(err.t_s),
        "diverged_at_periods": float(err.t_s / period_s),
        "distance_at_divergence": float(err.distance) if np.isfinite(err.distance) else None,
        "periods_requested": int(periods),
        "period_s": float(period_s),
        "mode": mode,
    }
    if part is not None and part.t_s.size:
        peak = part.peak_torque_nm()
        doc.update(
            {
                "orbit_distance_initial": float(part.orbit_distance[0]),
                "orbit_distance_max_before_divergence": float(part.orbit_distance.max()),
                "max_abs_torque_nm": float(max(peak.values())),
                "peak_torque_nm": peak,
            }
        )
    doc.update({"perturbation_rad": perturbation_rad, "mass_mismatch": mass_mismatch, "seed": seed})
    return doc


def log_control(rec: Any, artifact: ControlArtifact) -> None:
    """Log the orbit, its phase portrait and the gains along it to the rerun stream ``rec``."""
    from imupipe.viz.log import log_gains, log_orbit, log_phase_portrait

    c = artifact.controller
    orbit = c.system.orbit
    log_orbit(rec, orbit.theta, orbit.thetadot)
    # validity describes the fitted path; with the feasible constraint the portrait is of another path
    on_fitted = artifact.doc.get("constraint", "fitted") == "fitted"
    zeros = (
        ((artifact.doc.get("validity") or {}).get("alpha_zeros_in_fitted_range") or []) if on_fitted else []
    )
    log_phase_portrait(rec, c.integral_of_motion, orbit.theta, orbit.thetadot, list(zeros))
    log_gains(rec, c.gain_table.t_s, c.gain_table.gains)


def log_simulation_result(rec: Any, result: Any) -> None:
    """Log the closed loop's joint angles, torques and orbit distance to ``rec`` (nothing without a result)."""
    from imupipe.viz.log import log_simulation

    if result is None:
        return
    torques = {j: result.u[:, i] for i, j in enumerate(result.actuated_joints)}
    names = result_joint_names(result)
    q = {name: result.q[:, i] for i, name in enumerate(names)}
    log_simulation(rec, result.t_s, result.orbit_distance, torques, q)


def result_joint_names(result: Any) -> tuple[str, ...]:
    """The joint names of a simulation result: the contract's human4 joints, else ``q0``, ``q1``, ..."""
    from imupipe.conventions import JOINTS

    n = result.q.shape[1]
    return JOINTS if n == len(JOINTS) else tuple(f"q{i}" for i in range(n))
