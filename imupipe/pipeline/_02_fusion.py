"""Stage 2, fusion: each sensor's orientation (error-state Kalman filter + RTS smoother, or the files' on-board
orientation in ``onboard`` mode) -> orientations.sto."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from imupipe.config import Config
from imupipe.errors import CalibrationError
from imupipe.jsonsafe import json_ready
from imupipe.pipeline.base import Stage, StageResult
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
    from imupipe.io.opensense import sto_column_names, write_orientations_sto
    from imupipe.quality import QualityParams, check_trial

    trial = inputs.ingest
    fusion = fuse_trial(trial, params_from(cfg.fusion, FusionParams))
    quality = check_trial(trial, fusion, params_from(cfg.quality, QualityParams))
    quality.raise_if_refused()
    column = sto_column_names(
        list(fusion.sensors), trial.model_frame_of_sensor
    )  # name_in_model, else <ID>_imu
    quats = {column[dev]: s.world_from_sensor_quat_wxyz for dev, s in fusion.sensors.items()}
    # OpenSim cannot read a NaN quaternion; rows without an orientation (dropped packets in "onboard" mode,
    # where nothing bridges them) are left out of the table rather than invented.
    rows = np.logical_and.reduce([np.all(np.isfinite(q), axis=1) for q in quats.values()])
    if not rows.any():
        raise CalibrationError(f"fusion: no sample time at which every sensor has an orientation ({OUTPUT})")
    if rows.all():  # the usual case: no copy of an hour of quaternions
        write_orientations_sto(out_dir / OUTPUT, fusion.time_s, quats, trial.rate_hz)
    else:
        write_orientations_sto(
            out_dir / OUTPUT, fusion.time_s[rows], {k: q[rows] for k, q in quats.items()}, trial.rate_hz
        )
    stats = {dev: json_ready(getattr(s, "stats", {})) for dev, s in fusion.sensors.items()}
    acc = [
        s.get("acc_gated_fraction") for s in stats.values() if isinstance(s.get("acc_gated_fraction"), float)
    ]
    mag = [
        s.get("mag_gated_fraction") for s in stats.values() if isinstance(s.get("mag_gated_fraction"), float)
    ]
    summary = FusionSummary(
        sensor_stats=stats,
        mode=cfg.fusion.mode,
        quality=quality.summary(),
        quality_warnings=tuple(quality.warnings),
        rows_without_orientation=int((~rows).sum()),
        max_acc_gated_fraction=max(acc) if acc else None,
        max_mag_gated_fraction=max(mag) if mag else None,
    )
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
