"""Stage 3, angles: sensor-to-segment calibration, sagittal segment and joint angles, q/qd/qdd smoother."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from imupipe.config import Config
from imupipe.conventions import JOINTS
from imupipe.jsonsafe import json_ready
from imupipe.pipeline.base import Stage, StageResult
from imupipe.pipeline.params import params_from

ANGLES = "angles.csv"
DERIVATIVES = "angle_derivatives.csv"
MOT = "angles.mot"


def run(inputs: dict[str, Any], cfg: Config, out_dir: Path) -> StageResult:
    from imupipe.io.angles_csv import write_angle_derivatives_csv, write_angles_csv
    from imupipe.io.opensim_mot import write_mot
    from imupipe.kinematics import AnglesParams, compute_angles

    trial, fusion = inputs["ingest"], inputs["fusion"]
    angles = compute_angles(trial, fusion, params_from(cfg.calibration, AnglesParams))
    write_angles_csv(out_dir / ANGLES, angles)
    write_angle_derivatives_csv(out_dir / DERIVATIVES, angles)
    joints = {j: np.asarray(angles.q[j]) for j in JOINTS if j in angles.available}
    write_mot(out_dir / MOT, np.asarray(angles.time_s), joints)
    summary = json_ready(angles.summary())
    summary["headline"] = {"available": len(angles.available), "unavailable": len(angles.unavailable)}
    return StageResult(artifact=angles, summary=summary, outputs=(ANGLES, DERIVATIVES, MOT))


def log(rec: Any, angles: Any, cfg: Config) -> None:
    from imupipe.viz.log import log_angles

    log_angles(rec, angles, height_m=cfg.model.human.height_m)


STAGE = Stage(
    name="angles",
    description="Calibrate sensor-to-segment, compute segment and joint angles with a Kalman smoother",
    version=1,
    sections=("calibration",),
    needs=("ingest", "fusion"),
    library=(("imupipe.kinematics", "compute_angles"), ("imupipe.io.angles_csv", "write_angles_csv")),
    run=run,
    log=log,
)
