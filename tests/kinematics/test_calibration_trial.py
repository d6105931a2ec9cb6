"""calibration.trial (issue 12, item 2a): a calibration recording of the same session, applied by device ID.

The recordings are synthetic: the test trial of a preset, and its session's calibration recording (same sensors
and mounts, standing start, two stand-sit-stand cycles, another seed), written, read and fused as a user's.
"""

import json
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from clinical_cases import (
    SEGMENT_TOL_DEG,
    calibration_recording_config,
    mount_error_deg,
    preset,
    rms_deg,
)
from imupipe_cli.main import main
from kinematics_truth import make_truth

from imupipe.errors import CalibrationError, ConfigError
from imupipe.io.trial import read_trial
from imupipe.kinematics import (
    AnglesParams,
    SensorCalibration,
    SessionCalibration,
    calibrate_from_recording,
    compute_angles,
    compute_angles_from_orientations,
)
from imupipe.kinematics.reference import StaticWindow
from imupipe.kinematics.session import CALIBRATION_TRIAL
from imupipe.rotations import wxyz_from_rotation


def _session(fused, key, cfg, seed):
    test = fused(key, cfg)
    recording = fused(f"{key}_calibration", calibration_recording_config(cfg, seed))
    raw = read_trial(recording.folder)  # every sensor, no mapping: the test's mapping applies
    return test, recording, calibrate_from_recording(raw, test.trial.segment_of_sensor, source="cal/")


def test_a_5xsts_without_a_standing_rest_takes_the_recordings_calibration(fused):
    """6-axis, 128 Hz, sternum, arms crossed, no standing rest: every sensor takes the recording's rotation, the
    mountings are recovered (sign included), and the legs meet the targets."""
    test, _recording, session = _session(
        fused, "cal_5xsts", preset("5xSTS_arms_crossed_6axis_128hz", seed=71), 72
    )
    res = compute_angles(test.trial, test.fusion, session=session)
    assert res.static_window.source == "detected" and res.static_window.start_s == 0.0  # the recording's
    assert res.diagnostics["static_window"]["cue"] == CALIBRATION_TRIAL
    summary = res.summary()["calibration_trial"]
    assert summary["calibrated"] == {dev: s.segment for dev, s in sorted(test.synth.sensors.items())}
    assert summary["refused"] == {} and summary["ignored"] == []
    for seg, cal in res.calibration.items():
        assert cal.calibration_trial == "cal/" and cal.to_dict()["calibration_trial"] == "cal/"
        assert mount_error_deg(test.synth, cal) < 3.0, seg
    for name in ("shank", "thigh", "ankle", "knee"):
        assert rms_deg(res.q[name], test.truth(name)) <= (1.0 if name in ("shank", "thigh") else 1.5), name


def test_arms_crossed_are_calibrated_on_the_recordings_hanging_arms(fused):
    """With arms folded on the chest the test cannot show the arm's hanging pose (20 deg off alone); the
    recording, arms hanging, can."""
    cfg = preset("arms_crossed", seed=73)
    test, _recording, session = _session(fused, "cal_crossed", cfg, 74)
    alone = compute_angles(test.trial, test.fusion)
    # the trap (20 deg off, silently, before 0.4.1) is refused: the arm never leaves the trunk
    assert "arm" not in alone.available and "held on the trunk" in alone.unavailable["arm"]
    assert "shoulder" not in alone.available and "calibration.trial" in alone.unavailable["shoulder"]
    res = compute_angles(test.trial, test.fusion, session=session)
    assert rms_deg(res.q["arm"], test.truth("arm")) <= SEGMENT_TOL_DEG
    assert rms_deg(res.q["shoulder"], test.truth("shoulder")) <= 1.5
    assert res.calibration["arm"].sign_rule.startswith("shared heading")


def test_a_test_sensor_missing_from_the_recording_is_refused_in_one_line(fused):
    cfg = preset("5xSTS_arms_crossed_6axis_128hz", seed=71)
    test = fused("cal_5xsts", cfg)
    recording = fused("cal_5xsts_calibration", calibration_recording_config(cfg, 72))
    raw = read_trial(recording.folder)
    shank = next(dev for dev, seg in test.trial.segment_of_sensor.items() if seg == "shank")
    partial = replace(raw, sensors={d: s for d, s in raw.sensors.items() if d != shank})
    with pytest.raises(CalibrationError) as err:
        calibrate_from_recording(partial, test.trial.segment_of_sensor, source="cal/")
    message = str(err.value)
    assert "\n" not in message and message.startswith("calibration.trial cal/: the test's sensor(s)")
    assert f"{shank} (shank) are not in the calibration recording" in message


def _true_session(truth, refused=()):
    cal = {}
    for seg, mount in truth.sensor_from_segment.items():
        if seg in refused:
            continue
        cal[f"DEV{seg.upper()}"] = SensorCalibration(
            seg, f"DEV{seg.upper()}", wxyz_from_rotation(mount), np.zeros(3), mount.apply([0.0, 1.0, 0.0]),
            "functional", 0.0, float("nan"), float("nan"), 1.0, 2, 0.0, "given", "cal/",
        )  # fmt: skip
    window = StaticWindow(0, 100, 0.0, 0.99, "detected")
    reasons = {f"DEV{seg.upper()}": f"{seg}: no rotation to find the mediolateral axis" for seg in refused}
    return SessionCalibration("cal/", cal, reasons, window, {}, {d: 0.001 for d in cal})


def test_a_sensor_the_recording_refused_is_unavailable_with_its_reason():
    """The session's rotations are used as given (the truth's here: the angles are the truth's to the fusion
    noise), and a sensor the recording could not calibrate is unavailable, saying so."""
    truth = make_truth(3)
    devices = {seg: f"DEV{seg.upper()}" for seg in truth.quat_wxyz}
    session = _true_session(truth, refused=("arm",))
    res = compute_angles_from_orientations(
        truth.time_s, truth.quat_wxyz, truth.attitude_std, device_id_by_segment=devices, session=session
    )
    assert res.unavailable["arm"].startswith(
        "calibration refused in the calibration trial cal/: arm: no rotation"
    )
    assert res.unavailable["shoulder"].startswith("needs arm")
    for seg in ("shank", "thigh", "trunk"):
        assert rms_deg(res.q[seg], truth.angles[seg]) < 0.6, seg
    swapped = {**devices, "shank": "DEVTHIGH", "thigh": "DEVSHANK"}
    with pytest.raises(
        CalibrationError, match="device DEVTHIGH is the shank in the test but was calibrated as"
    ):
        compute_angles_from_orientations(
            truth.time_s, truth.quat_wxyz, truth.attitude_std, device_id_by_segment=swapped, session=session
        )


def test_calibration_trial_in_params_without_its_calibration_is_refused():
    truth = make_truth(4, segments=("shank", "thigh"))
    with pytest.raises(CalibrationError, match=r"calibration.trial = 'cal/' is set but its calibration"):
        compute_angles_from_orientations(truth.time_s, truth.quat_wxyz, None, AnglesParams(trial="cal/"))
    with pytest.raises(ConfigError, match="calibration.trial"):
        AnglesParams(trial=())
    assert AnglesParams(trial=["a.txt", "b.txt"]).trial == ("a.txt", "b.txt")  # type: ignore[arg-type]


def _run_config(path: Path, test_folder: Path, recording: str | list[str]) -> Path:
    inp = tomllib.loads((test_folder / "trial.toml").read_text())["input"]
    sensors = "\n".join(f'{k} = "{v}"' for k, v in inp["sensors"].items())
    path.write_text(
        f'[input]\npath = "{test_folder}"\nrate_hz = {inp["rate_hz"]}\n\n[input.sensors]\n{sensors}\n\n'
        f"[calibration]\ntrial = {json.dumps(recording)}\n"
    )
    return path


def test_imupipe_run_with_a_calibration_trial(fused, tmp_path, capsys):
    """`imupipe run` with calibration.trial (relative to the config file): summary.json says which sensors came
    from it; a recording without one of the test's sensors is exit 2 in one line, naming it."""
    cfg = preset("5xSTS_arms_crossed_6axis_128hz", seed=71)
    test = fused("cal_5xsts", cfg)
    recording = fused("cal_5xsts_calibration", calibration_recording_config(cfg, 72))
    run_cfg = _run_config(
        recording.folder.parent / "run_calibration.toml", test.folder, recording.folder.name
    )
    out = tmp_path / "out"
    assert main(["run", str(run_cfg), "-o", str(out), "--stop-after", "angles"]) == 0
    angles = json.loads((out / "summary.json").read_text())["stages"]["angles"]
    assert set(angles["calibration_trial"]["calibrated"]) == set(test.synth.sensors)
    assert angles["static_window_source"] == "detected" and angles["headline"]["calibrated_from_trial"] == 3
    source = str(recording.folder.resolve())
    assert all(c["calibration_trial"] == source for c in angles["calibration"].values())
    capsys.readouterr()
    files = [str(f) for f in sorted(recording.folder.glob("*.txt")) if "00B4A1C2" not in f.name]
    bad_cfg = _run_config(tmp_path / "bad.toml", test.folder, files)
    assert main(["run", str(bad_cfg), "-o", str(tmp_path / "bad"), "--stop-after", "angles"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "00B4A1C2 (shank) are not in the calibration recording" in err[0]
    assert "Traceback" not in err[0]
