"""Stage 3, angles: sensor-to-segment calibration, sagittal segment and joint angles, q/qd/qdd smoother; writes
angles.csv, angles.mot and, with the fused orientations, the Motion-BIDS derivative motion_bids/.

With ``calibration.trial`` the session's calibration recording is read (as the test is) and fused with the test's
fusion settings; its sensor-to-segment rotations calibrate the test's sensors by device ID.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from imupipe.config import Config
from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.jsonsafe import json_ready
from imupipe.pipeline.base import Stage, StageResult, files_of
from imupipe.pipeline.params import params_from
from imupipe.report.summaries import AnglesSummary

if TYPE_CHECKING:
    from imupipe.fusion import FusionResult
    from imupipe.io.streams import SyncedTrial

ANGLES = "angles.csv"
DERIVATIVES = "angle_derivatives.csv"
MOT = "angles.mot"


def _trial_paths(cfg: Config) -> list[str]:
    src = cfg.calibration.trial
    return [] if src is None else [src] if isinstance(src, str) else list(src)


@dataclass(frozen=True)
class AnglesInputs:
    """The synchronised trial and its fused orientations."""

    ingest: SyncedTrial
    fusion: FusionResult


def input_files(cfg: Config) -> list[Path]:
    """The calibration recording's files (hashed into the cache key)."""
    return [f for p in _trial_paths(cfg) for f in files_of(p)]


def run(inputs: AnglesInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Calibrate (from the trial, or the session's calibration recording), compute the angles, write them."""
    from imupipe.fusion.params import FusionParams
    from imupipe.io.angles_csv import write_angle_derivatives_csv, write_angles_csv
    from imupipe.io.bids_write import DERIVATIVE_FOLDER, write_results_derivative
    from imupipe.io.opensense import sto_column_names
    from imupipe.io.opensim_mot import write_mot
    from imupipe.io.recording import read_recording
    from imupipe.io.table_layout import layout_from_mapping
    from imupipe.kinematics import AnglesParams, calibrate_from_recording, compute_angles

    trial, fusion = inputs.ingest, inputs.fusion
    params = params_from(cfg.calibration, AnglesParams)
    session = None
    paths = _trial_paths(cfg)
    if paths:
        source = paths[0] if len(paths) == 1 else f"{len(paths)} files ({Path(paths[0]).parent})"
        recording = read_recording(  # in the test's format; its sensors by device ID, not by segment
            Path(paths[0]) if len(paths) == 1 else [Path(p) for p in paths],
            format=cfg.input.format,
            table=layout_from_mapping(cfg.input.table.model_dump()) if cfg.input.table.sensors else None,
            rate_hz=cfg.input.rate_hz,
            max_interp_gap=cfg.input.max_interp_gap,
        )
        session = calibrate_from_recording(
            recording, trial.segment_of_sensor, params, params_from(cfg.fusion, FusionParams), source
        )
    angles = compute_angles(trial, fusion, params, session=session)
    write_angles_csv(out_dir / ANGLES, angles)
    write_angle_derivatives_csv(out_dir / DERIVATIVES, angles)
    joints = {j: np.asarray(angles.q[j]) for j in JOINTS if j in angles.available}
    write_mot(out_dir / MOT, np.asarray(angles.time_s), joints)
    column = sto_column_names(list(fusion.sensors), trial.model_frame_of_sensor)
    quats = {column[d]: s.world_from_sensor_quat_wxyz for d, s in fusion.sensors.items()}
    segments = {s: np.asarray(angles.q[s]) for s in SEGMENTS if s in angles.available}
    bids = write_results_derivative(
        out_dir / DERIVATIVE_FOLDER, np.asarray(angles.time_s), quats, joints, segments, trial.rate_hz
    )
    summary = AnglesSummary(
        calibration=json_ready(angles.summary()),
        available=tuple(angles.available),
        unavailable=dict(angles.unavailable),
        calibrated_from_trial=len(session.by_device) if session is not None else None,
    )
    outputs = (ANGLES, DERIVATIVES, MOT, *(p.relative_to(out_dir).as_posix() for p in bids))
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
