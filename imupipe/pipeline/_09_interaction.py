"""Stage 9, interaction (seed 003): balance over the recorded and simulated motion, the admittance loop and the
transparency sweep -> balance.json, admittance.json, transparency.json.

Runs without a simulation too (control disabled, or the closed loop skipped/failed): ``balance.json`` then says
why its ``simulated`` block is empty.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from imupipe.config import Config
from imupipe.io.atomic import write_json
from imupipe.pipeline.artifacts import MotionArtifact, SimulationArtifact
from imupipe.pipeline.base import Stage, StageResult
from imupipe.pipeline.params import params_from
from imupipe.report.summaries import InteractionSummary

if TYPE_CHECKING:
    from imupipe.balance.interaction import InteractionSettings
    from imupipe.dynamics.model import PlanarModel
    from imupipe.kinematics import AnglesResult

BALANCE = "balance.json"
ADMITTANCE = "admittance.json"
TRANSPARENCY = "transparency.json"


@dataclass(frozen=True)
class InteractionInputs:
    """The recorded angles and phases, the model, and the closed loop when it ran."""

    angles: AnglesResult
    motion: MotionArtifact
    model: PlanarModel
    simulation: SimulationArtifact | None = None


def settings(cfg: Config) -> InteractionSettings:
    """The interaction documents' settings from ``[balance]``, ``[admittance]``, ``[transparency]``,
    ``[wearer]``, ``[assist]`` and ``[control]``."""
    from imupipe.balance.admittance import AdmittanceParams
    from imupipe.balance.assist import AssistParams
    from imupipe.balance.assisted import TransparencySettings
    from imupipe.balance.interaction import InteractionSettings
    from imupipe.balance.transparency import WearerModel
    from imupipe.balance.zmp import SupportGeometry

    t = cfg.transparency
    return InteractionSettings(
        geometry=params_from(cfg.balance, SupportGeometry),
        admittance=params_from(cfg.admittance, AdmittanceParams),
        transparency=TransparencySettings(
            t.enabled, tuple(t.betas), t.bandwidth_rad_s, t.damping_ratio, t.nominal_share, t.dt_s
        ),
        wearer=params_from(cfg.wearer, WearerModel),
        assist=params_from(cfg.assist, AssistParams),
        kind=cfg.control.phase,
        shoulder_if_unmeasured_rad=cfg.control.shoulder_if_unmeasured_rad,
    )


def run(inputs: InteractionInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Balance, admittance and the beta sweep; write their three documents."""
    from imupipe.balance.interaction import interaction_documents

    sim = inputs.simulation
    art = interaction_documents(
        inputs.model,
        inputs.angles,
        inputs.motion.phases,
        settings(cfg),
        sim=None if sim is None else sim.result,
        sim_status=("none", "") if sim is None else (sim.status, sim.reason),
    )
    write_json(out_dir / BALANCE, art.balance)
    write_json(out_dir / ADMITTANCE, art.admittance)
    write_json(out_dir / TRANSPARENCY, art.transparency)
    summary = InteractionSummary.from_documents(art.balance, art.admittance, art.sweep)
    return StageResult(artifact=art, summary=summary, outputs=(BALANCE, ADMITTANCE, TRANSPARENCY))


def log(rec: Any, art: Any, cfg: Config) -> None:
    """The balance series, the beta sweep and the admittance loop."""
    from imupipe.viz.interaction import log_interaction

    log_interaction(rec, art)


STAGE = Stage(
    name="interaction",
    description="Balance (CoM, ZMP, seat) of the recorded and simulated motion; admittance loop; beta sweep",
    version=2,
    sections=("balance", "admittance", "wearer", "assist", "transparency", "control"),
    needs=("angles", "motion", "model"),
    optional=("simulation",),
    inputs=InteractionInputs,
    summary_type=InteractionSummary,
    run=run,
    log=log,
)
