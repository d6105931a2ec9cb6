"""Stage 2, fusion: each sensor's orientation (error-state Kalman filter + RTS smoother, or the files' on-board
orientation in ``onboard`` mode) -> orientations.sto."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from imupipe.config import Config
from imupipe.jsonsafe import json_ready
from imupipe.pipeline.base import Stage, StageResult
from imupipe.pipeline.files import write_orientations
from imupipe.pipeline.params import params_from
from imupipe.report.summaries import FusionSummary

if TYPE_CHECKING:
    from imupipe.io.streams import SyncedTrial

OUTPUT = "orientations.sto"


@dataclass(frozen=True)
class FusionInputs:
    """The synchronised trial."""

    ingest: SyncedTrial


def run(inputs: FusionInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Fuse every sensor, check the data quality (refusing what it cannot use), write orientations.sto."""
    from imupipe.fusion import fuse_trial
    from imupipe.fusion.params import FusionParams
    from imupipe.quality import QualityParams, check_trial

    trial = inputs.ingest
    fusion = fuse_trial(trial, params_from(cfg.fusion, FusionParams))
    quality = check_trial(trial, fusion, params_from(cfg.quality, QualityParams))
    quality.raise_if_refused()
    left_out = write_orientations(out_dir / OUTPUT, trial, fusion)
    stats = {dev: json_ready(getattr(s, "stats", {})) for dev, s in fusion.sensors.items()}
    summary = FusionSummary.from_stats(stats, cfg.fusion.mode, quality, left_out)
    return StageResult(artifact=fusion, summary=summary, outputs=(OUTPUT,))


def log(rec: Any, fusion: Any, cfg: Config) -> None:
    """Each sensor's orientation, its uncertainty and its update flags."""
    from imupipe.viz.log import log_fusion

    log_fusion(rec, fusion)


STAGE = Stage(
    name="fusion",
    description="Fuse acc/gyr/mag into each sensor's orientation (Kalman filter + RTS smoother), or take the "
    "files' on-board orientation (mode onboard)",
    # 2: "onboard" mode; orientations.sto leaves out rows without an orientation. 3: data-quality checks.
    # 4: mapped sensors' columns are their OpenSense name_in_model.
    version=4,
    sections=("fusion", "quality"),
    needs=("ingest",),
    inputs=FusionInputs,
    summary_type=FusionSummary,
    run=run,
    log=log,
)
