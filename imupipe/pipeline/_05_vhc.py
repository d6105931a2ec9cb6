"""Stage 5, vhc: fit q_j = Phi_j(theta) per phase and pooled per kind -> vhc.json."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from imupipe.config import Config
from imupipe.io.atomic import write_json
from imupipe.pipeline.artifacts import MotionArtifact, VhcArtifact
from imupipe.pipeline.base import Stage, StageResult
from imupipe.pipeline.params import params_from
from imupipe.report.summaries import VhcSummary

if TYPE_CHECKING:
    from imupipe.kinematics import AnglesResult

OUTPUT = "vhc.json"


@dataclass(frozen=True)
class VhcInputs:
    """The angles and the motion generator."""

    angles: AnglesResult
    motion: MotionArtifact


def run(inputs: VhcInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Fit the constraints, write vhc.json; the fitted phases for the recording."""
    from imupipe.vhc.fit import VhcParams, fit_vhc
    from imupipe.viz.log import vhc_phase_series

    t, q, qd, q_std = inputs.angles.available_series()
    choice = inputs.motion.choice
    params = params_from(cfg.vhc, VhcParams)
    result = fit_vhc(t, q, qd, choice, params=params, q_std=q_std)
    doc = result.to_json()
    write_json(out_dir / OUTPUT, doc)
    summary = VhcSummary.from_document(result, doc)
    series = vhc_phase_series(t, q, result, choice)
    return StageResult(artifact=VhcArtifact(result, series), summary=summary, outputs=(OUTPUT,))


def log(rec: Any, artifact: VhcArtifact, cfg: Config) -> None:
    """q_j against theta per phase and the stick figure rebuilt through the constraints."""
    from imupipe.viz.log import log_vhc, log_vhc_fit_body

    log_vhc(rec, artifact.series)
    log_vhc_fit_body(rec, artifact.series, height_m=cfg.model.human.height_m)


STAGE = Stage(
    name="vhc",
    description="Fit the virtual holonomic constraints q_j = Phi_j(theta) per phase and pooled",
    version=3,
    sections=("vhc",),
    needs=("angles", "motion"),
    inputs=VhcInputs,
    summary_type=VhcSummary,
    run=run,
    log=log,
)
