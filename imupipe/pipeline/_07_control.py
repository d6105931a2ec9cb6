"""Stage 7, control: orbit of the reduced dynamics along the fitted VHC, transverse LQR -> control.json."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from imupipe.config import Config
from imupipe.errors import ModelError
from imupipe.io.atomic import write_json
from imupipe.pipeline import control_chain
from imupipe.pipeline.base import Stage, StageResult, held_joints_json, hold_unmeasured_shoulder

OUTPUT = "control.json"


def model_angles(angles: Any, model: Any, shoulder_if_unmeasured_rad: float) -> tuple[Any, dict[str, float]]:
    """The angles the model is driven with, and the joints held constant because no sensor measured them.

    Only the shoulder may be held (no arm sensor: the arms kept still relative to the trunk, as in the usual
    sit-to-stand protocol): every other joint shapes the motion and must be measured.

    Raises:
        ModelError: A model joint other than the shoulder is unavailable, naming why (angles stage).
    """
    joints = list(model.joint_names)
    angles, held = hold_unmeasured_shoulder(angles, joints, shoulder_if_unmeasured_rad)
    absent = [j for j in joints if j not in angles.available]
    if absent:
        why = "; ".join(f"{j}: {angles.unavailable.get(j, 'not measured')}" for j in absent)
        raise ModelError(
            f"control: the model needs joint angle(s) {absent} ({why}); without an arm sensor only the shoulder "
            "is held (control.shoulder_if_unmeasured_rad)"
        )
    return angles, held


def joint_constraint(
    cfg: Config, model: Any, vhc: Any, held: dict[str, float] | None = None
) -> tuple[Any, tuple[float, float]]:
    """The pooled ``cfg.control.phase`` fit over the model's joints as a
    :class:`~imupipe.dynamics.reduced.VirtualConstraint`, and its theta range [rad].

    The controller's theta is the fit's: a model joint, or a combination of the joints (a segment angle such as
    the thigh's, ``vhc.json`` ``generator_weights``), whose joint functions the fit keeps consistent
    (``sum_j w_j Phi_j(theta) = theta``). ``held`` joints (:func:`model_angles`) are constants, not fits.

    Raises:
        ModelError: No phase of that kind, a joint without a constraint, a held joint inside theta, or a
            generator that is neither a joint nor a combination of the model's joints.
    """
    from imupipe.dynamics.reduced import VirtualConstraint
    from imupipe.motion.generator import combination_formula

    held = held or {}
    kind = cfg.control.phase
    pooled = next((p for p in vhc.pooled if p.kind == kind), None)
    if pooled is None:
        raise ModelError(f"control.phase: no {kind} phase was found (phases.json); choose the other kind")
    joints = list(model.joint_names)
    coef = {**pooled.coefficients(), **{j: [v] for j, v in held.items()}}
    weights = {j: w for j, w in vhc.weights.items() if w != 0.0}
    theta_range = (float(pooled.theta_range[0]), float(pooled.theta_range[1]))
    if vhc.generator in joints:
        missing = [j for j in joints if j != vhc.generator and j not in coef]
        if missing:
            raise ModelError(f"control: the VHC has no constraint for joint(s) {missing} of the model")
        polys = {j: coef[j] for j in joints if j != vhc.generator}
        return VirtualConstraint.from_polynomials(joints, vhc.generator, polys), theta_range
    if not weights or not set(weights) <= set(joints):
        raise ModelError(
            f"control: the VHC generator {vhc.generator!r} is neither a joint of the model ({', '.join(joints)})"
            f" nor a combination of them (generator_weights {weights}); set motion.generator to a joint or a"
            " segment of the chain"
        )
    inside = [j for j in held if j in weights]
    if inside:
        raise ModelError(
            f"control: the generator {vhc.generator} = {combination_formula(weights)} moves the held joint(s)"
            f" {inside} (not measured); choose a generator without them"
        )
    missing = [j for j in joints if j not in coef]
    if missing:
        raise ModelError(f"control: the VHC has no constraint for joint(s) {missing} of the model")
    polys = {j: coef[j] for j in joints}
    return VirtualConstraint.from_polynomials(joints, vhc.generator, polys, weights), theta_range


def choose_constraint(
    cfg: Config, model: Any, fitted: Any, theta_range: tuple[float, float]
) -> tuple[str, str]:
    """``(constraint, why)``: ``control.constraint``, or for ``"auto"`` the fitted path when a motion with the
    passive joint follows it over the fitted range and the nearest feasible one otherwise
    (:func:`imupipe.dynamics.singular.path_passability`)."""
    from imupipe.dynamics.singular import path_passability

    setting = cfg.control.constraint
    if setting != "auto":
        return setting, f"control.constraint = {setting!r}"
    passable, why = path_passability(model, fitted, *theta_range)
    return ("fitted" if passable else "feasible"), f"control.constraint = 'auto': {why}"


def orbit_validity(
    controller: Any, theta_range: tuple, *, theta0_given: bool, fitted: Any = None
) -> dict[str, Any]:
    """Where the orbit lies against the fitted VHC: the fitted generator range, the zeros of alpha in it (and
    whether any rate passes them, :mod:`imupipe.dynamics.singular`), the same for every other choice of passive
    joint, the orbit's range and the fraction of it outside the data (a polynomial VHC extrapolated beyond its
    fit is not the recorded motion), with sentences saying what that means. The zeros of alpha are those of the
    fitted path (``fitted``, a VirtualConstraint, when the controller drives another constraint, the nearest
    feasible one)."""
    from imupipe.dynamics.reduced import reduced_dynamics
    from imupipe.dynamics.singular import describe, passive_joint_survey, singular_points

    system = controller.system
    orbit = system.orbit
    lo, hi = float(min(theta_range)), float(max(theta_range))
    path = system.vhc if fitted is None else fitted
    points = singular_points(reduced_dynamics(system.model, path), lo, hi)
    zeros = [p.theta for p in points]
    survey = passive_joint_survey(system.model, path, lo, hi)
    th = np.asarray(orbit.theta, float)
    tol = 1e-9 * max(1.0, hi - lo)  # an end event located to ~1e-12 rad is not "outside"
    outside = float(np.mean((th < lo - tol) | (th > hi + tol)))
    o_lo, o_hi = float(th.min()), float(th.max())
    margin = float(min(abs(z - t) for z in zeros for t in (o_lo, o_hi))) if zeros else None
    within = outside == 0.0
    gen = system.vhc.generator
    passive = system.model.passive_joint
    if within:
        text = f"the orbit stays inside the fitted {gen} range"
    else:
        text = (
            f"the orbit ({gen} in [{o_lo:.4g}, {o_hi:.4g}] rad) lies {100 * outside:.0f} % outside the fitted"
            f" range [{lo:.4g}, {hi:.4g}] rad: there the VHC is the cubic extrapolated, not the recorded motion,"
            " so the orbit, its multipliers and any simulation on it are not the person's motion"
        )
    if points:
        text += "; " + describe(points, gen, passive)
        if not all(p.passable for p in points):
            text += (
                f", so no motion with a passive {passive} follows the fitted path from one end to the other"
                f" (a torque at the {passive} is needed there)"
            )
            if fitted is not None:
                text += "; the controller drives the nearest constraint that allows it (feasible_constraint)"
    feasible = [j for j, pts in survey.items() if all(p.passable for p in pts)]
    others = "; ".join(describe(pts, gen, j) for j, pts in survey.items() if j != passive)
    survey_text = (f"other passive joints: {others}. " if others else "") + (
        f"Passive joints the whole fitted path allows: {', '.join(feasible)}"
        if feasible
        else "No single passive joint allows the whole fitted path (the zeros of alpha are points of the path,"
        " so another generator does not move them)"
    )
    return {
        "theta_range_fitted": [lo, hi],
        "theta0_source": "control.theta0_rad" if theta0_given else "start of the fitted range",
        "alpha_zeros_in_fitted_range": zeros,
        "singular_points": [p.to_json() for p in points],
        "passive_joint_survey": {j: [p.to_json() for p in pts] for j, pts in survey.items()},
        "passive_joints_allowing_the_path": feasible,
        "orbit_theta_range": [o_lo, o_hi],
        "orbit_fraction_outside_fitted_range": outside,
        "orbit_within_fitted_range": within,
        "orbit_distance_to_alpha_zero_rad": margin,
        "integral_series_converged": bool(orbit.integral.is_accurate),
        "integral_series_tail": float(orbit.integral.series_tail),
        "diagnosis": text,
        "passive_joint_diagnosis": survey_text,
    }


def spread_evenly(n: int, k: int | None) -> list[int]:
    """``min(n, k)`` indices of ``range(n)`` spread evenly, the first and the last included (all when ``k`` is
    None or ``k >= n``)."""
    if k is None or k >= n:
        return list(range(n))
    if k == 1:
        return [0]
    return sorted({int(round(i * (n - 1) / (k - 1))) for i in range(k)})


def recorded_check(
    reduced: Any,
    model: Any,
    vhc: Any,
    angles: Any,
    motion: Any,
    kind: str,
    max_phases: int | None = None,
) -> list[dict[str, Any]]:
    """Per recorded phase of ``kind`` (at most ``max_phases`` of them, :func:`spread_evenly`): the reduced
    dynamics from the recorded start against the recorded generator ``theta = w^T q`` of ``vhc``, and the
    passive-joint torque the recorded motion needs (inverse dynamics)."""
    from imupipe.dynamics.recorded import passive_torque, reduced_vs_recorded

    t = np.asarray(angles.time_s, dtype=float)
    joints = list(model.joint_names)
    q, qd, qdd = angles.stacked(joints)
    theta, thetadot = vhc.theta(q), vhc.theta(qd)
    out = []
    of_kind = [p for p in motion.choice.phases if p.kind == kind]
    for p in (of_kind[i] for i in spread_evenly(len(of_kind), max_phases)):
        sl = slice(p.start_index, p.end_index + 1)
        ok = np.all(np.isfinite(q[sl]) & np.isfinite(qd[sl]) & np.isfinite(qdd[sl]), axis=1)
        if ok.sum() < 3:
            continue
        entry: dict[str, Any] = {"start_s": float(t[sl][0]), "end_s": float(t[sl][-1])}
        entry["reduced_dynamics"] = reduced_vs_recorded(reduced, t[sl][ok], theta[sl][ok], thetadot[sl][ok])
        entry["passive_torque"] = passive_torque(model, q[sl][ok], qd[sl][ok], qdd[sl][ok])
        out.append(entry)
    return out


def recorded_motion(
    model: Any, vhc: Any, angles: Any, motion: Any, kind: str, theta_range: tuple
) -> dict[str, Any]:
    """The recorded phases of ``kind`` along the generator ``theta = w^T q`` of ``vhc``: the direction of motion,
    the fitted range's end it starts from, the mean rate there (in the direction of motion, >= 0), the mean rate
    over the phase (net change / duration), the peak rate, the mean duration."""
    t = np.asarray(angles.time_s, dtype=float)
    q, qd, _ = angles.stacked(list(model.joint_names))
    theta, thetadot = np.asarray(vhc.theta(q)), np.asarray(vhc.theta(qd))
    phases = [p for p in motion.choice.phases if p.kind == kind]
    if not phases:
        raise ModelError(f"control.phase: no {kind} phase was found (phases.json); choose the other kind")
    steps = [float(theta[p.end_index] - theta[p.start_index]) for p in phases]
    direction = 1.0 if np.nanmean(steps) >= 0 else -1.0
    lo, hi = float(np.min(theta_range)), float(np.max(theta_range))
    start, end = (lo, hi) if direction > 0 else (hi, lo)
    rates = [direction * float(thetadot[p.start_index]) for p in phases]
    peak = max(float(np.nanmax(np.abs(thetadot[p.start_index : p.end_index + 1]))) for p in phases)
    duration = float(np.mean([t[p.end_index] - t[p.start_index] for p in phases]))
    return {
        "direction": direction,
        "theta_start": start,
        "theta_end": end,
        "start_rate_rad_s": max(0.0, float(np.nanmean(rates))),
        "mean_rate_rad_s": abs(float(np.nanmean(steps))) / duration if duration > 0 else 0.0,
        "peak_rate_rad_s": peak,
        "duration_s": duration,
    }


def feasible_constraint(
    cfg: Config, model: Any, fitted: Any, theta_range: tuple, angles: Any, motion: Any
) -> tuple[Any, dict[str, Any]]:
    """The nearest VHC the passive joint allows over the fitted range (:mod:`imupipe.control.feasible`) and its
    ``control.json`` block (the problem's recorded inputs, the deviation per joint, durations, the check)."""
    from imupipe.control.feasible import FeasibleVhcProblem

    c = cfg.control
    polys = fitted.polynomials()
    rec = recorded_motion(model, fitted, angles, motion, c.phase, theta_range)
    if c.feasible_min_rate_rad_s is not None:
        min_rate, min_rate_source = c.feasible_min_rate_rad_s, "control.feasible_min_rate_rad_s"
    else:
        min_rate = c.feasible_min_rate_fraction * rec["mean_rate_rad_s"]
        min_rate_source = (
            f"control.feasible_min_rate_fraction = {c.feasible_min_rate_fraction:g} x the recorded mean rate"
            f" {rec['mean_rate_rad_s']:.3g} rad/s"
        )
    if not min_rate > 0:
        raise ModelError(
            f"control: the recorded {c.phase} phases do not move the generator {fitted.generator} (mean rate"
            f" {rec['mean_rate_rad_s']:.3g} rad/s); set control.feasible_min_rate_rad_s"
        )
    start_rate = rec["start_rate_rad_s"] if rec["start_rate_rad_s"] >= min_rate else 0.0
    max_rate = c.feasible_max_rate_rad_s if c.feasible_max_rate_rad_s is not None else rec["peak_rate_rad_s"]
    problem = FeasibleVhcProblem(
        model,
        fitted.generator,
        polys,
        rec["theta_start"],
        rec["theta_end"],
        degree=c.feasible_degree,
        start_rate_rad_s=start_rate,
        end_at_rest=c.feasible_end_at_rest,
        alpha_margin=c.feasible_alpha_margin,
        min_rate_rad_s=min_rate,
        max_rate_rad_s=max_rate,
        generator_weights=None if fitted.is_joint_generator else fitted.weights_by_joint(),
    )
    result = problem.solve()
    block = result.to_json()
    block["fitted_vhc_polynomials"] = {j: _trimmed(v) for j, v in polys.items()}
    block["recorded"] = {
        k: rec[k] for k in ("start_rate_rad_s", "mean_rate_rad_s", "peak_rate_rad_s", "duration_s")
    }
    block["min_rate_source"] = min_rate_source
    block["max_rate_source"] = (
        "control.feasible_max_rate_rad_s"
        if c.feasible_max_rate_rad_s is not None
        else "recorded peak rate of the generator"
    )
    block["start_source"] = (
        "recorded rate at the phase start"
        if start_rate
        else f"from rest (recorded start rate {rec['start_rate_rad_s']:.3g} rad/s below"
        f" the minimum rate {min_rate:.3g} rad/s)"
    )
    return result, block


def _trimmed(coefficients: Any) -> list[float]:
    """Polynomial coefficients without trailing zeros (a held joint's constant stays ``[value]``)."""
    c = [float(x) for x in coefficients]
    while len(c) > 1 and c[-1] == 0.0:
        c.pop()
    return c


def run(inputs: dict[str, Any], cfg: Config, out_dir: Path) -> StageResult:
    c = cfg.control
    model = inputs["model"]
    vhc = inputs["vhc"]["result"]
    angles, held = model_angles(inputs["angles"], model, c.shoulder_if_unmeasured_rad)
    fitted, theta_range = joint_constraint(cfg, model, vhc, held)
    constraint, constraint_reason = choose_constraint(cfg, model, fitted, theta_range)
    polys = fitted.polynomials()
    feasible_block: dict[str, Any] | None = None
    if constraint == "feasible":
        result, feasible_block = feasible_constraint(
            cfg, model, fitted, theta_range, angles, inputs["motion"]
        )
        polys = result.polynomials
        p = result.problem
        theta0, thetadot0 = p.theta_start, float(result.thetadot[0])
        theta_end: float | None = p.theta_end
        stop_at_rest = p.end_at_rest
    else:
        theta0 = c.theta0_rad if c.theta0_rad is not None else float(theta_range[0])
        thetadot0, theta_end, stop_at_rest = c.thetadot0_rad_s, None, c.stop_at_rest
    art = control_chain.synthesise(
        model,
        fitted.generator,
        polys,
        theta0=theta0,
        thetadot0=thetadot0,
        theta_end=theta_end,
        stop_at_rest=stop_at_rest,
        q_weights=c.Q,
        r_weights=c.R,
        torque_limit_nm=c.torque_limit_nm,
        table_points=c.n_grid,
        riccati_tol=c.riccati_tol,
        generator_weights=None if fitted.is_joint_generator else fitted.weights_by_joint(),
    )
    art.doc["phase"] = c.phase
    if held:
        art.doc["held_joints"] = held_joints_json(held)
    art.doc["constraint"] = constraint
    art.doc["constraint_reason"] = constraint_reason
    if feasible_block is not None:
        art.doc["feasible_constraint"] = feasible_block
    art.doc["validity"] = orbit_validity(
        art.controller,
        theta_range,
        theta0_given=c.theta0_rad is not None and constraint == "fitted",
        fitted=fitted if constraint == "feasible" else None,
    )
    art.doc["recorded"] = recorded_check(
        art.controller.system.orbit.reduced,
        model,
        fitted,
        angles,
        inputs["motion"],
        c.phase,
        c.recorded_max_phases,
    )
    n_kind = sum(p.kind == c.phase for p in inputs["motion"].choice.phases)
    art.doc["recorded_phases"] = {
        "checked": len(art.doc["recorded"]),  # phases with fewer than 3 finite samples are left out
        "of": n_kind,
        "selection": "every phase"
        if c.recorded_max_phases is None or n_kind <= c.recorded_max_phases
        else "spread evenly over the recording, first and last included (control.recorded_max_phases)",
    }
    write_json(out_dir / OUTPUT, art.doc)
    headline = control_chain.headline(art.doc)
    headline["constraint"] = constraint
    headline["orbit_within_fitted_range"] = art.doc["validity"]["orbit_within_fitted_range"]
    headline["path_passable_with_passive"] = (
        ",".join(art.doc["validity"]["passive_joints_allowing_the_path"]) or "none"
    )
    if feasible_block is not None:
        headline["feasible_rms_deg"] = ",".join(
            f"{j} {v:.2f}" for j, v in feasible_block["rms_deviation_deg"].items()
        )
    summary = {"headline": headline, "riccati_solve_time_s": art.solve_time_s}
    return StageResult(artifact=art, summary=summary, outputs=(OUTPUT,))


def log(rec: Any, art: Any, cfg: Config) -> None:
    control_chain.log_control(rec, art)


STAGE = Stage(
    name="control",
    description="Reduced dynamics along the VHC, its orbit, the transverse linearisation and the Riccati LQR",
    version=9,
    sections=("control", "vhc"),
    needs=("angles", "motion", "vhc", "model"),
    library=(
        ("imupipe.control.synthesis", "synthesise_controller"),
        ("imupipe.dynamics.transverse", "transverse_linearisation"),
        ("imupipe.dynamics.orbit", "integrate_orbit"),
        ("imupipe.control.feasible", "FeasibleVhcProblem"),
    ),
    run=run,
    log=log,
    enabled=lambda cfg: None if cfg.control.enabled else "control.enabled = false",
)
