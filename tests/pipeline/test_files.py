"""The stages' shared file helpers (``pipeline/files.py``): orientations.sto leaves out the sample times at which
a sensor has no orientation and refuses a table without one complete row; the column names are OpenSense's."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imupipe.config import Config
from imupipe.errors import CalibrationError
from imupipe.io.opensense import read_orientations_sto
from imupipe.pipeline.files import calibration_paths, read_calibration_recording, write_orientations


@dataclass
class _Sensor:
    world_from_sensor_quat_wxyz: np.ndarray


@dataclass
class _Fusion:
    time_s: np.ndarray
    sensors: dict[str, _Sensor]


@dataclass
class _Trial:
    rate_hz: float = 100.0
    model_frame_of_sensor: dict[str, str] = field(default_factory=dict)


def _quats(n: int, seed: int) -> np.ndarray:
    xyzw = Rotation.random(n, random_state=seed).as_quat()
    return np.c_[xyzw[:, 3], xyzw[:, :3]]


def test_rows_without_an_orientation_are_left_out_and_counted(tmp_path: Path) -> None:
    n = 50
    a, b = _quats(n, 1), _quats(n, 2)
    a[[3, 4]] = np.nan
    b[[4, 20]] = np.nan  # 3 distinct rows, one shared
    fusion = _Fusion(np.arange(n) / 100.0, {"00B1": _Sensor(a), "00B2": _Sensor(b)})
    trial = _Trial(model_frame_of_sensor={"00B1": "tibia_r_imu"})
    left_out = write_orientations(tmp_path / "orientations.sto", trial, fusion)  # type: ignore[arg-type]
    assert left_out == 3
    table = read_orientations_sto(tmp_path / "orientations.sto")
    keep = np.setdiff1d(np.arange(n), [3, 4, 20])
    assert set(table.quats_wxyz_by_name) == {"tibia_r_imu", "00B2_imu"}
    np.testing.assert_allclose(table.time_s, fusion.time_s[keep], atol=1e-9)
    # the same rotation as written (a quaternion and its negative are one rotation)
    got = table.quats_wxyz_by_name["tibia_r_imu"]
    assert np.all(np.abs(np.abs(np.sum(got * a[keep], axis=1)) - 1.0) < 1e-6)


def test_no_complete_row_is_one_line_naming_the_file(tmp_path: Path) -> None:
    n = 10
    a, b = _quats(n, 3), _quats(n, 4)
    a[::2] = np.nan
    b[1::2] = np.nan
    fusion = _Fusion(np.arange(n) / 100.0, {"00B1": _Sensor(a), "00B2": _Sensor(b)})
    with pytest.raises(
        CalibrationError, match=r"no sample time at which every sensor .*\(orientations\.sto\)$"
    ):
        write_orientations(tmp_path / "orientations.sto", _Trial(), fusion)  # type: ignore[arg-type]
    assert not (tmp_path / "orientations.sto").exists()


def test_calibration_recording_paths() -> None:
    assert calibration_paths(Config()) == [] and read_calibration_recording(Config()) is None
    one = Config.model_validate({"calibration": {"trial": "cal"}})
    many = Config.model_validate({"calibration": {"trial": ["a.txt", "b.txt"]}})
    assert calibration_paths(one) == ["cal"] and calibration_paths(many) == ["a.txt", "b.txt"]
