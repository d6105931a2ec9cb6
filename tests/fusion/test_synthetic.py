"""fuse_sensor / fuse_trial on synthetic recordings with a known trajectory: accuracy, bias, gating, gaps, frames."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imupipe.errors import CalibrationError, ConfigError, ImupipeError
from imupipe.fusion import FusionParams, fuse_sensor, fuse_trial
from imupipe.fusion.metrics import agreement
from imupipe.fusion.noise import tilt_noise
from imupipe.io.streams import SyncedSensor, SyncedTrial

from .synthetic import error_deg, make_recording

PARAMS = FusionParams()


def _fuse(rec, params=PARAMS, valid=None, mag=None):  # type: ignore[no-untyped-def]
    valid = np.ones(rec.time_s.shape[0], bool) if valid is None else valid
    return fuse_sensor(rec.time_s, valid, rec.acc, rec.gyr, rec.mag if mag is None else mag, params)


def test_orientation_and_bias_recovered() -> None:
    rec = make_recording(30.0)
    so = _fuse(rec)
    err = error_deg(so.world_from_sensor_quat_wxyz, rec.world_from_sensor)
    late = rec.time_s >= 3.0
    assert np.sqrt(np.mean(err[late] ** 2)) < 0.2
    assert err.max() < 0.6
    # the causal filter starts with the static-window heading (mean of noisy field samples) and converges; the
    # smoother carries the converged estimate back to the first sample. This recording's field noise is white, so
    # the model that matches it (no heading correlation time) converges fastest; the default weighs the heading
    # as a disturbance of 0.5 s: its causal heading barely moves in 2 s, and the smoothed early error stays small
    early = rec.time_s < 2.0
    assert err[early].max() < 0.15
    white = _fuse(rec, dataclasses.replace(PARAMS, mag_correlation_s=0.0))
    err_white = error_deg(white.world_from_sensor_quat_wxyz, rec.world_from_sensor)
    assert (
        err_white[early].max() < 0.3 * error_deg(white.filtered_quat_wxyz, rec.world_from_sensor)[early].max()
    )
    assert np.allclose(so.gyro_bias_rad_s[-1], rec.bias_rad_s, atol=np.radians(0.03))
    assert np.allclose(so.stats["final_gyro_bias_rad_s"], so.gyro_bias_rad_s[-1])
    # the reported 1-sigma is of the right size: the error is within 4 sigma nearly everywhere
    sigma_deg = np.degrees(np.linalg.norm(so.attitude_std_rad, axis=1))
    assert np.mean(err <= 4.0 * sigma_deg) > 0.95
    st = so.stats
    assert st["acc_gated_fraction"] == 0.0 and st["mag_gated_fraction"] == 0.0
    assert 0.0 < st["acc_nis_mean"] < 4.0 and 0.0 < st["mag_nis_mean"] < 4.0
    assert st["static_start"] is True


def test_magnetic_disturbance_is_gated_and_heading_holds() -> None:
    rec = make_recording(20.0, seed=1)
    disturbed = (rec.time_s >= 8.0) & (rec.time_s < 12.0)
    field_extra_in_world = np.array([0.0, 0.35, 0.1])  # e.g. a steel chair: norm and direction change
    mag = rec.mag.copy()
    mag[disturbed] += rec.world_from_sensor[disturbed].inv().apply(field_extra_in_world)
    so = _fuse(rec, mag=mag)
    assert np.mean(so.mag_flag[disturbed] == 2) > 0.95
    assert np.mean(so.mag_flag[~disturbed] == 2) < 0.01
    assert so.stats["mag_gated_fraction"] == pytest.approx(np.mean(so.mag_flag == 2))
    err = error_deg(so.world_from_sensor_quat_wxyz, rec.world_from_sensor)
    assert err.max() < 1.0
    # without the gate the same disturbance pulls the heading away
    open_gate = dataclasses.replace(PARAMS, mag_norm_gate=10.0, mag_dip_gate_rad=np.pi)
    err_open = error_deg(_fuse(rec, open_gate, mag=mag).world_from_sensor_quat_wxyz, rec.world_from_sensor)
    assert err_open[disturbed].max() > 5.0 * err[disturbed].max()


def test_a_short_push_is_weighed_down_not_gated() -> None:
    """A 0.3-s push of 6.7 m/s^2: its samples are used, with a variance over 100 times the rest's (the window's
    body acceleration, fusion.noise), so the tilt moves by less than 0.1 deg; weighed as at rest it moves 8x more."""
    rec = make_recording(12.0, seed=2)
    bumps = (rec.time_s >= 5.0) & (rec.time_s < 5.3)
    acc = rec.acc.copy()
    acc[bumps] += rec.world_from_sensor[bumps].inv().apply([6.0, 0.0, 3.0])  # a 6.7 m/s^2 push
    valid = np.ones(rec.time_s.shape[0], bool)
    so = fuse_sensor(rec.time_s, valid, acc, rec.gyr, rec.mag, PARAMS)
    assert not np.any(so.acc_flag == 2) and so.stats["acc_gated_fraction"] == 0.0
    noise = tilt_noise(valid, acc, 0.01, PARAMS)
    assert noise.var_mps2_sq[bumps].min() > 100.0 * noise.var_mps2_sq[rec.time_s < 4.0].max()
    err = error_deg(so.world_from_sensor_quat_wxyz, rec.world_from_sensor).max()
    assert err < 0.1
    flat = fuse_sensor(
        rec.time_s, valid, acc, rec.gyr, rec.mag, dataclasses.replace(PARAMS, acc_adaptive_gain=0.0)
    )
    assert error_deg(flat.world_from_sensor_quat_wxyz, rec.world_from_sensor).max() > 8.0 * err


def test_an_accelerometer_off_g_is_gated() -> None:
    """An accelerometer reading 15 % high (a wrong scale): the window's mean |a| - g is 1.5 m/s^2 > acc_gate_mps2
    everywhere, so no sample is used, and the statistics say so."""
    rec = make_recording(12.0, seed=2)
    so = fuse_sensor(rec.time_s, np.ones(rec.time_s.shape[0], bool), 1.15 * rec.acc, rec.gyr, rec.mag, PARAMS)
    assert np.all(so.acc_flag == 2) and so.stats["acc_gated_fraction"] == pytest.approx(1.0)


def test_gap_is_bridged_over_the_elapsed_time() -> None:
    rec = make_recording(15.0, seed=3)
    gap = (rec.time_s > 6.0) & (rec.time_s <= 6.5)
    turned_deg = np.degrees(
        (rec.world_from_sensor[np.argmax(gap) - 1].inv() * rec.world_from_sensor[gap][-1]).magnitude()
    )
    assert turned_deg > 15.0  # the sensor really turns during the dropout
    valid = ~gap
    acc, gyr, mag = rec.acc.copy(), rec.gyr.copy(), rec.mag.copy()
    for x in (acc, gyr, mag):
        x[gap] = np.nan
    so = fuse_sensor(rec.time_s, valid, acc, gyr, mag, PARAMS)
    after = np.argmax(rec.time_s > 6.5)
    err_fw = error_deg(so.filtered_quat_wxyz, rec.world_from_sensor)
    err = error_deg(so.world_from_sensor_quat_wxyz, rec.world_from_sensor)
    # the causal filter integrated the rotation it could not see (what is left is the curvature of the rate
    # across the gap, which the linear interpolation of the rate between its ends cannot know)
    assert err_fw[after] < 0.1 * turned_deg
    assert err.max() < 1.0
    assert np.all(so.acc_flag[gap] == 0) and np.all(so.mag_flag[gap] == 0)
    # uncertainty grows during the gap and shrinks after it
    std = np.linalg.norm(so.attitude_std_rad, axis=1)
    assert std[gap].max() > std[after + 100]
    # the same recording with the gap rows removed altogether: one 0.51 s prediction step
    kept = fuse_sensor(
        rec.time_s[valid], np.ones(valid.sum(), bool), rec.acc[valid], rec.gyr[valid], rec.mag[valid], PARAMS
    )
    err_kept = error_deg(kept.world_from_sensor_quat_wxyz, rec.world_from_sensor[valid])
    assert err_kept.max() < 1.5
    k_after = int(np.sum(valid[:after]))
    assert error_deg(kept.filtered_quat_wxyz, rec.world_from_sensor[valid])[k_after] < 5.0
    assert turned_deg > 3.0 * error_deg(kept.filtered_quat_wxyz, rec.world_from_sensor[valid])[k_after]


def test_six_axis_mode_tilt_exact_heading_up_to_an_offset() -> None:
    rec = make_recording(20.0, seed=4)
    so = _fuse(rec, dataclasses.replace(PARAMS, mode="6axis"))
    truth = rec.world_from_sensor.as_quat()[:, [3, 0, 1, 2]]
    ag = agreement(so.world_from_sensor_quat_wxyz, truth)
    assert np.degrees(ag.rms_rad) < 0.5
    assert np.degrees(ag.tilt_rms_rad) < 0.2
    assert "mag_gated_fraction" not in so.stats
    assert np.all(so.mag_flag == 0)


def _trial(rec, frame: str) -> SyncedTrial:  # type: ignore[no-untyped-def]
    n = rec.time_s.shape[0]
    sensor = SyncedSensor(
        device_id="00B00001", valid=np.ones(n, bool), acc_in_sensor_mps2=rec.acc, gyr_in_sensor_rad_s=rec.gyr,
        mag_in_sensor_au=rec.mag,
    )  # fmt: skip
    return SyncedTrial(
        rate_hz=100.0, rate_source="header", counter=np.arange(n), time_s=rec.time_s,
        sensors={"00B00001": sensor}, global_frame=frame,
    )  # fmt: skip


@pytest.mark.parametrize("frame", ["NWU", "ENU"])
def test_fuse_trial_expresses_orientation_in_the_trial_frame(frame: str) -> None:
    rec = make_recording(10.0, seed=5)  # field synthesised with north on +x (NWU)
    enu_from_nwu = Rotation.from_euler("z", 90.0, degrees=True)
    truth = rec.world_from_sensor if frame == "NWU" else enu_from_nwu * rec.world_from_sensor
    res = fuse_trial(_trial(rec, frame), PARAMS)
    assert res.global_frame == frame
    so = res.sensors["00B00001"]
    assert error_deg(so.world_from_sensor_quat_wxyz, truth).max() < 0.6
    assert set(res.stats()) == {"00B00001"}


def test_without_smoother_the_output_is_the_causal_filter() -> None:
    rec = make_recording(6.0, seed=6)
    so = _fuse(rec, dataclasses.replace(PARAMS, smoother=False))
    assert np.array_equal(so.world_from_sensor_quat_wxyz, so.filtered_quat_wxyz)


def test_moving_start_initialises_bias_at_zero() -> None:
    rec = make_recording(10.0, seed=7)
    shifted = np.argmax(rec.time_s >= 3.0)  # start inside the motion
    so = fuse_sensor(
        rec.time_s[shifted:],
        np.ones(rec.time_s.shape[0] - shifted, bool),
        rec.acc[shifted:],
        rec.gyr[shifted:],
        rec.mag[shifted:],
        PARAMS,
    )
    assert so.stats["static_start"] is False
    assert so.stats["initial_gyro_bias_rad_s"] == [0.0, 0.0, 0.0]


def test_errors() -> None:
    with pytest.raises(ConfigError, match="mode"):
        FusionParams(mode="10axis")
    with pytest.raises(ConfigError, match="acc_gate_mps2"):
        FusionParams(acc_gate_mps2=-1.0)
    rec = make_recording(3.0)
    with pytest.raises(CalibrationError):
        fuse_sensor(rec.time_s, np.zeros(rec.time_s.shape[0], bool), rec.acc, rec.gyr, rec.mag, PARAMS)
    with pytest.raises(ImupipeError, match="increasing"):
        fuse_sensor(rec.time_s[::-1], np.ones(rec.time_s.shape[0], bool), rec.acc, rec.gyr, rec.mag, PARAMS)
    with pytest.raises(ImupipeError, match="expected"):
        fuse_sensor(rec.time_s, np.ones(rec.time_s.shape[0], bool), rec.acc[:-1], rec.gyr, rec.mag, PARAMS)
    trial = _trial(rec, "NWU")
    no_acc = dataclasses.replace(trial.sensors["00B00001"], acc_in_sensor_mps2=None)
    with pytest.raises(CalibrationError, match="00B00001"):
        fuse_trial(dataclasses.replace(trial, sensors={"00B00001": no_acc}))
