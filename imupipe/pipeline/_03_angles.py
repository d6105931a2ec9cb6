"""Stage 3, angles: sensor-to-segment calibration, sagittal segment and joint angles, q/qd/qdd smoother; writes
angles.csv, angles.mot and, with the fused orientations, the Motion-BIDS derivative motion_bids/.

With ``calibration.trial`` the session's calibration recording is read (as the test is) and fused with the test's
fusion settings; its sensor-to-segment rotations calibrate the test's sensors by device ID.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from imupipe.config import Config
from imupipe.jsonsafe import json_ready
from imupipe.pipeline.base import Stage, StageResult, files_of
from imupipe.pipeline.files import calibration_paths, read_calibration_recording, write_angle_files
from imupipe.pipeline.params import params_from
from imupipe.report.summaries import AnglesSummary

if TYPE_CHECKING:
    from imupipe.fusion import FusionResult
    from imupipe.io.streams import SyncedTrial


@dataclass(frozen=True)
class AnglesInputs:
    """The synchronised trial and its fused orientations."""

    ingest: SyncedTrial
    fusion: FusionResult


def input_files(cfg: Config) -> list[Path]:
    """The calibration recording's files (hashed into the cache key)."""
    return [f for p in calibration_paths(cfg) for f in files_of(p)]


def run(inputs: AnglesInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Calibrate (from the trial, or the session's calibration recording), compute the angles, write them."""
    from imupipe.fusion.params import FusionParams
    from imupipe.kinematics import AnglesParams, calibrate_from_recording, compute_angles

    trial, fusion = inputs.ingest, inputs.fusion
    params = params_from(cfg.calibration, AnglesParams)
    session, found = None, read_calibration_recording(cfg)
    if found is not None:
        recording, source = found
        fusion_params = params_from(cfg.fusion, FusionParams)
        session = calibrate_from_recording(recording, trial.segment_of_sensor, params, fusion_params, source)
    angles = compute_angles(trial, fusion, params, session=session)
    outputs = write_angle_files(out_dir, angles, trial, fusion)
    summary = AnglesSummary(
        calibration=json_ready(angles.summary()),
        available=tuple(angles.available),
        unavailable=dict(angles.unavailable),
        calibrated_from_trial=len(session.by_device) if session is not None else None,
    )
    return StageResult(artifact=angles, summary=summary, outputs=outputs)


def log(rec: Any, angles: Any, cfg: Config) -> None:
    """Every available angle and the recorded stick figure."""
    from imupipe.viz.log import log_angles

    log_angles(rec, angles, height_m=cfg.model.human.height_m)


STAGE = Stage(
    name="angles",
    description="Calibrate sensor-to-segment, compute segment and joint angles with a Kalman smoother",
    # 2: the fused orientations and the angles also as a Motion-BIDS derivative (motion_bids/).
    # 3: posture without a standing rest, signs from physics, calibration.trial.
    version=3,
    sections=("calibration", "fusion", "input"),
    needs=("ingest", "fusion"),
    inputs=AnglesInputs,
    summary_type=AnglesSummary,
    run=run,
    log=log,
    input_files=input_files,
)
