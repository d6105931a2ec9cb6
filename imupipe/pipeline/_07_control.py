"""Stage 7, control: orbit of the reduced dynamics along the fitted VHC, transverse LQR -> control.json."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from imupipe.config import Config
from imupipe.io.atomic import write_json
from imupipe.pipeline import control_chain
from imupipe.pipeline.artifacts import MotionArtifact, VhcArtifact
from imupipe.pipeline.base import Stage, StageResult
from imupipe.pipeline.params import select_params
from imupipe.report.summaries import ControlSummary

if TYPE_CHECKING:
    from imupipe.dynamics.model import PlanarModel
    from imupipe.kinematics import AnglesResult

OUTPUT = "control.json"


@dataclass(frozen=True)
class ControlInputs:
    """The recorded angles and phases, the fitted constraints and the model."""

    angles: AnglesResult
    motion: MotionArtifact
    vhc: VhcArtifact
    model: PlanarModel


def run(inputs: ControlInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Drive the model along the fitted (or the nearest feasible) constraint; write control.json."""
    from imupipe.control.constraint_choice import FeasibleSettings, OrbitStart, plan_control
    from imupipe.control.validity import orbit_validity
    from imupipe.dynamics.driven_angles import held_joints_json, model_angles
    from imupipe.dynamics.fitted_constraint import joint_constraint
    from imupipe.dynamics.recorded_phases import recorded_check, recorded_selection

    c, model, phases = cfg.control, inputs.model, inputs.motion.choice.phases
    angles, held = model_angles(inputs.angles, model.joint_names, c.shoulder_if_unmeasured_rad)
    fitted = joint_constraint(inputs.vhc.result, model.joint_names, c.phase, held)
    start = select_params(c, OrbitStart)
    feasible = select_params(c, FeasibleSettings, "feasible_")
    plan = plan_control(c.constraint, start, feasible, model, fitted, angles, phases, c.phase)
    vhc = fitted.constraint
    art = control_chain.synthesise(
        model,
        vhc.generator,
        plan.polynomials,
        theta0=plan.theta0_rad,
        thetadot0=plan.thetadot0_rad_s,
        theta_end=plan.theta_end_rad,
        stop_at_rest=plan.stop_at_rest,
        q_weights=c.Q,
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
    doc.update(constraint=plan.constraint, constraint_reason=plan.reason)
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
    write_json(out_dir / OUTPUT, doc)
    summary = ControlSummary.from_control_json(doc, art.solve_time_s)
    return StageResult(artifact=art, summary=summary, outputs=(OUTPUT,))


def log(rec: Any, art: Any, cfg: Config) -> None:
    """The orbit, its phase portrait and the gains."""
    control_chain.log_control(rec, art)


STAGE = Stage(
    name="control",
    description="Reduced dynamics along the VHC, its orbit, the transverse linearisation and the Riccati LQR",
    version=9,
    sections=("control", "vhc"),
    needs=("angles", "motion", "vhc", "model"),
    inputs=ControlInputs,
    summary_type=ControlSummary,
    run=run,
    log=log,
    enabled=lambda cfg: None if cfg.control.enabled else "control.enabled = false",
)
