"""Synthetic clinical cases for the calibration tests (issue 12): a preset of imupipe.synth written as MT Manager
files, read and fused as a user's recording would be, with its ground truth; or its true orientations (no fusion
error), to test the calibration alone; and a calibration recording of the same session (same sensors and mounts,
a standing start with two stand-sit-stand cycles: imupipe.synth.calibration_recording_config)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from imupipe.fusion import fuse_trial
from imupipe.io.trial import read_trial
from imupipe.kinematics import AnglesParams, compute_angles_from_orientations
from imupipe.rotations import rotation_from_wxyz, wxyz_from_rotation
from imupipe.synth import SynthConfig, calibration_recording_config, generate_trial, preset, write_trial

SEGMENT_NAMES = ("shank", "thigh", "trunk", "arm")
JOINT_NAMES = ("ankle", "knee", "hip", "shoulder")
SEGMENT_TOL_DEG = 1.0
JOINT_TOL_DEG = 1.5


@dataclass(frozen=True)
class Case:
    """A synthetic trial with what the angles stage needs and its truth."""

    synth: Any
    trial: Any
    fusion: Any
    folder: Path

    def truth(self, name: str) -> np.ndarray:
        c = self.synth.common
        if name in SEGMENT_NAMES:
            return self.synth.segment_angles[c, SEGMENT_NAMES.index(name)]
        return self.synth.q[c, JOINT_NAMES.index(name)]


def rms_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.sqrt(np.nanmean((a - b) ** 2))))


def fused_case(cfg: SynthConfig, out: Path) -> Case:
    """Write, read and fuse the trial of ``cfg`` in ``out`` (every default of read_trial and fuse_trial)."""
    synth = generate_trial(cfg)
    folder = write_trial(synth, out)
    trial = read_trial(folder, sensors={dev: s.segment for dev, s in synth.sensors.items()})
    return Case(synth, trial, fuse_trial(trial), folder)


def true_orientation_angles(cfg: SynthConfig, params: AnglesParams | None = None) -> tuple[Any, Any]:
    """compute_angles_from_orientations on the trial's TRUE sensor orientations (skin artefacts included) with its
    measured gyro and accelerometer (noise, bias, dropped packets as NaN): the calibration's error without the
    fusion's. 9-axis trials share a heading, 6-axis ones do not (random per sensor, as fusion would give)."""
    synth = generate_trial(cfg)
    c = synth.common
    rng = np.random.default_rng(cfg.seed)
    quats, gyr, acc, devices = {}, {}, {}, {}
    for dev, s in synth.sensors.items():
        q = s.world_from_sensor_quat_wxyz[c].copy()
        if not cfg.magnetometer:  # an arbitrary heading per sensor, as 6-axis fusion gives
            turn = Rotation.from_euler("z", [rng.uniform(-np.pi, np.pi)])
            q = wxyz_from_rotation(turn * rotation_from_wxyz(q))
        dropped = ~s.kept[c]
        g, a = s.gyr_in_sensor_rad_s[c].copy(), s.acc_in_sensor_mps2[c].copy()
        for arr in (q, g, a):
            arr[dropped] = np.nan
        quats[s.segment], gyr[s.segment], acc[s.segment], devices[s.segment] = q, g, a, dev
    res = compute_angles_from_orientations(
        synth.time_s[c],
        quats,
        None,
        params,
        gyr_in_sensor_by_segment=gyr,
        acc_in_sensor_by_segment=acc,
        device_id_by_segment=devices,
        shared_heading_segments=list(quats) if cfg.magnetometer else [],
    )
    return synth, res


def mount_error_deg(case_synth: Any, cal: Any) -> float:
    """Angle [deg] between a calibration's sensor_from_segment and the true mounting of its sensor."""
    true = case_synth.sensors[cal.device_id].sensor_from_segment_quat_wxyz
    w = abs(float(np.dot(true, cal.sensor_from_segment_quat_wxyz)))
    return float(np.degrees(2.0 * np.arccos(min(1.0, w))))


__all__ = [
    "JOINT_NAMES",
    "JOINT_TOL_DEG",
    "SEGMENT_NAMES",
    "SEGMENT_TOL_DEG",
    "Case",
    "calibration_recording_config",
    "fused_case",
    "mount_error_deg",
    "preset",
    "rms_deg",
    "true_orientation_angles",
]
