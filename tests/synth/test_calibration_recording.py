"""imupipe.synth.calibration: the session's calibration recording of a test trial (same sensors, same mounts, a
standing start), written so that calibration.trial can read it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from imupipe.io.trial import read_trial
from imupipe.synth import (
    calibration_recording_config,
    generate_trial,
    preset,
    write_calibration_recording,
)
from imupipe.synth.calibration import CALIBRATION_REPETITIONS


@pytest.mark.parametrize("name", ["5xSTS_left_upside_down_6axis", "30s_chair_stand_arms_crossed_6axis_128hz"])
def test_the_same_sensors_on_the_same_mounts_standing(name: str) -> None:
    cfg = preset(name, seed=5)
    cal = calibration_recording_config(cfg)
    test_trial, cal_trial = generate_trial(cfg), generate_trial(cal)
    assert list(cal_trial.sensors) == list(test_trial.sensors)  # device IDs, in order
    for dev, s in test_trial.sensors.items():
        c = cal_trial.sensors[dev]
        assert c.segment == s.segment
        # the mounting rotation the test was generated with (its random tilt included), not a new draw
        assert np.allclose(c.sensor_from_segment_quat_wxyz, s.sensor_from_segment_quat_wxyz, atol=1e-12)
    assert (cal.magnetometer, cal.rate_hz, cal.side) == (cfg.magnetometer, cfg.rate_hz, cfg.side)
    assert cal.initial_posture == "standing" and cal.protocol == "standard"
    assert cal.n_repetitions == CALIBRATION_REPETITIONS and cal.seed == cfg.seed + 1
    # standing at the start: shank, thigh and trunk within 0.3 rad of upright over the first 2 s
    assert np.max(np.abs(cal_trial.segment_angles[cal_trial.time_s < 2.0, :3])) < 0.3  # near upright, rad
    assert calibration_recording_config(cfg, seed=9).seed == 9


def test_written_folder_reads_with_the_test_devices(tmp_path: Path) -> None:
    cfg = preset("5xSTS_arms_crossed_6axis_128hz", seed=3)
    folder = write_calibration_recording(cfg, tmp_path / "cal")
    truth = json.loads((folder / "truth" / "truth.json").read_text())
    devices = {dev: s.segment for dev, s in generate_trial(cfg).sensors.items()}
    trial = read_trial(folder, sensors=devices)
    assert set(trial.sensors) == set(devices) and trial.rate_hz == pytest.approx(128.0)
    assert truth["scenario"]["initial_posture"] == "standing"
    assert sum(p["kind"] == "sit_to_stand" for p in truth["phases"]) == CALIBRATION_REPETITIONS
