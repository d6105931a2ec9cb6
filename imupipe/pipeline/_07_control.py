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
    art = control_chain.recorded_control(
        inputs.model, inputs.angles, inputs.vhc.result, inputs.motion.choice.phases, cfg.control
    )
    doc = art.doc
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
