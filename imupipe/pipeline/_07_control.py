"""Stage 7, control: orbit of the reduced dynamics along the fitted VHC, transverse LQR -> control.json."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from imupipe.config import Config
from imupipe.errors import ModelError
from imupipe.io.atomic import write_json
from imupipe.pipeline import control_chain
from imupipe.pipeline._04_motion import available_angles
from imupipe.pipeline.base import Stage, StageResult

OUTPUT = "control.json"


def joint_constraint(cfg: Config, model: Any, angles: Any, motion: Any, vhc: Any) -> tuple[str, dict, tuple]:
    """(generator joint, polynomials of the other joints, theta range) of the pooled ``cfg.control.phase`` fit.

    The model's coordinates are joints; when the fitted generator is a segment (``thigh``...), the joints are
    refitted against the most monotonic joint over the same phases (same degree, same library fit).
    """
    kind = cfg.control.phase
    pooled = next((p for p in vhc.pooled if p.kind == kind), None)
    if pooled is None:
        raise ModelError(f"control.phase: no {kind} phase was found (phases.json); choose the other kind")
    joints = list(model.joint_names)
    if vhc.generator in joints:
        coef = pooled.coefficients()
        missing = [j for j in joints if j != vhc.generator and j not in coef]
        if missing:
            raise ModelError(f"control: the VHC has no constraint for joint(s) {missing} of the model")
        return vhc.generator, {j: coef[j] for j in joints if j != vhc.generator}, tuple(pooled.theta_range)
    from imupipe.vhc.fit import fit_constraints

    phases = [p for p in motion.choice.phases if p.kind == kind]
    t, q, _, _ = available_angles(angles)
    absent = [j for j in joints if j not in q]
    if absent:
        raise ModelError(
            f"control: joint angle(s) {absent} unavailable (angles stage): the model needs every joint"
        )
    ok = [
        j
        for j in joints
        if all(p.scores[j].monotonic for p in phases if j in p.scores) and all(j in p.scores for p in phases)
    ]
    if not ok:
        raise ModelError(
            f"control: the VHC generator {vhc.generator!r} is not a model joint and no joint is "
            f"monotonic over every {kind} phase; set motion.generator to a joint"
        )
    gen = max(ok, key=lambda j: min(p.scores[j].snr for p in phases))
    sl = [slice(p.start_index, p.end_index + 1) for p in phases]
    theta = np.concatenate([q[gen][s] for s in sl])
    others = {j: np.concatenate([q[j][s] for s in sl]) for j in joints}
    fit = fit_constraints(kind, theta, others, gen, cfg.vhc.degree)
    coef = fit.coefficients()
    return gen, {j: coef[j] for j in joints if j != gen}, tuple(fit.theta_range)


def run(inputs: dict[str, Any], cfg: Config, out_dir: Path) -> StageResult:
    c = cfg.control
    model = inputs["model"]
    vhc = inputs["vhc"]["result"]
    gen, polys, theta_range = joint_constraint(cfg, model, inputs["angles"], inputs["motion"], vhc)
    theta0 = c.theta0_rad if c.theta0_rad is not None else float(theta_range[0])
    art = control_chain.synthesise(
        model,
        gen,
        polys,
        theta0=theta0,
        thetadot0=c.thetadot0_rad_s,
        stop_at_rest=c.stop_at_rest,
        q_weights=c.Q,
        r_weights=c.R,
        torque_limit_nm=c.torque_limit_nm,
        table_points=c.n_grid,
        riccati_tol=c.riccati_tol,
    )
    art.doc["phase"] = c.phase
    write_json(out_dir / OUTPUT, art.doc)
    summary = {"headline": control_chain.headline(art.doc), "riccati_solve_time_s": art.solve_time_s}
    return StageResult(artifact=art, summary=summary, outputs=(OUTPUT,))


def log(rec: Any, art: Any, cfg: Config) -> None:
    control_chain.log_control(rec, art)


STAGE = Stage(
    name="control",
    description="Reduced dynamics along the VHC, its orbit, the transverse linearisation and the Riccati LQR",
    version=1,
    sections=("control", "vhc"),
    needs=("angles", "motion", "vhc", "model"),
    library=(
        ("imupipe.control.controller", "synthesise_controller"),
        ("imupipe.dynamics.transverse", "transverse_linearisation"),
        ("imupipe.dynamics.orbit", "integrate_orbit"),
    ),
    run=run,
    log=log,
    enabled=lambda cfg: None if cfg.control.enabled else "control.enabled = false",
)
