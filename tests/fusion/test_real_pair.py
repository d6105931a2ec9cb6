"""The real shank/thigh pair (MTw Awinda, 100 Hz, 33.7 s): agreement with the sensors' own XKF3hm orientation.

Metric of ``shared/notes/fusion-anchors.md``: geodesic angle to the file's orientation (``Mat`` columns,
sensor -> NWU) after removing one constant heading offset (closed form), over t >= 3 s, RMS. Best open filters
measured there: 0.52 deg (shank) and 2.33 deg (thigh); the issue asks for <= 0.5 and <= 2.0 with the same,
physically motivated parameters for both sensors (the defaults).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from imupipe.fusion import FusionParams, fuse_trial
from imupipe.fusion.metrics import agreement
from imupipe.fusion.noise import tilt_noise
from imupipe.io.trial import read_trial

PAIR = Path(__file__).resolve().parents[1] / "fixtures" / "xsens" / "opensim_fixtures" / "MT_012005D6_031-000"
SHANK, THIGH = "00B421AF", "00B4227B"


@pytest.fixture(scope="module")
def pair():  # type: ignore[no-untyped-def]
    trial = read_trial(PAIR)
    return trial, fuse_trial(trial, FusionParams())


@pytest.mark.parametrize(("device", "limit_deg"), [(SHANK, 0.5), (THIGH, 2.0)])
def test_agreement_with_xkf3hm(pair, device: str, limit_deg: float) -> None:  # type: ignore[no-untyped-def]
    trial, result = pair
    assert trial.global_frame == "NWU" and result.global_frame == "NWU"
    est = result.sensors[device].world_from_sensor_quat_wxyz
    ag = agreement(est, trial.sensors[device].global_from_sensor_quat_wxyz, trial.time_s >= 3.0)
    assert ag.n_samples == int(np.sum(trial.time_s >= 3.0))
    assert np.degrees(ag.rms_rad) <= limit_deg
    # the heading of the magnetometer-referenced world agrees with Xsens' NWU to a few degrees
    assert abs(np.degrees(ag.heading_offset_rad)) < 5.0


def test_statistics_are_reported(pair) -> None:  # type: ignore[no-untyped-def]
    _, result = pair
    for stats in result.stats().values():
        assert stats["static_start"] is True
        assert stats["smoother_failures"] == 0 and stats["mode"] == "9axis"
        assert 0.2 < stats["acc_nis_mean"] < 3.0  # 2 degrees of freedom: consistent to a factor ~2
        assert 0.0 <= stats["acc_gated_fraction"] < 0.2
        assert 0.0 <= stats["mag_gated_fraction"] < 0.1
        assert np.all(
            np.abs(stats["final_gyro_bias_rad_s"]) < np.radians(2.0)
        )  # MTw biases are below 1 deg/s
    thigh = result.sensors[THIGH]
    # the thigh swings hard during sit-to-stand: its accelerometer weighs less than the shank's (a larger
    # body-acceleration variance over the movements), none is gated (the window's mean |a| stays near g)
    trial, _ = pair
    var = {
        dev: tilt_noise(s.valid, s.acc_in_sensor_mps2, 1.0 / trial.rate_hz, FusionParams()).var_mps2_sq
        for dev, s in trial.sensors.items()
    }
    assert np.median(var[THIGH]) > 1.5 * np.median(var[SHANK])
    assert result.stats()[THIGH]["acc_gated_fraction"] == 0.0
    assert np.all(np.isfinite(thigh.attitude_std_rad)) and np.all(thigh.attitude_std_rad < np.radians(1.0))


def test_a_half_second_dropout_is_bridged(pair) -> None:  # type: ignore[no-untyped-def]
    """0.5 s of both streams missing (rows kept, valid False, NaN) while the thigh turns at up to 108 deg/s.

    After the gap the filter re-anchors on the magnetometer heading, weighed as a disturbance of correlation time
    ``mag_correlation_s`` (fusion.noise): the thigh, whose tilt a white heading model let the disturbed field pull,
    agrees within 1.13 deg (1.65 with white heading noise), the shank's heading re-anchors more slowly (0.70 deg,
    0.52 white).
    """
    trial, _ = pair
    gap = slice(2800, 2850)
    sensors = {}
    for dev, s in trial.sensors.items():
        valid = s.valid.copy()
        valid[gap] = False

        def drop(x: np.ndarray, valid: np.ndarray = valid) -> np.ndarray:
            return np.where(valid[:, None], x, np.nan)

        sensors[dev] = dataclasses.replace(
            s, valid=valid, acc_in_sensor_mps2=drop(s.acc_in_sensor_mps2), gyr_in_sensor_rad_s=drop(s.gyr_in_sensor_rad_s),
            mag_in_sensor_au=drop(s.mag_in_sensor_au),
        )  # fmt: skip
    result = fuse_trial(dataclasses.replace(trial, sensors=sensors), FusionParams(), workers=2)
    late = trial.time_s >= 3.0
    for dev, limit_deg in ((SHANK, 0.8), (THIGH, 1.3)):
        so = result.sensors[dev]
        assert np.all(so.acc_flag[gap] == 0) and np.all(np.isfinite(so.world_from_sensor_quat_wxyz))
        ag = agreement(so.world_from_sensor_quat_wxyz, trial.sensors[dev].global_from_sensor_quat_wxyz, late)
        assert np.degrees(ag.rms_rad) <= limit_deg


def test_parallel_equals_sequential(pair) -> None:  # type: ignore[no-untyped-def]
    trial, result = pair
    parallel = fuse_trial(trial, FusionParams(), workers=2)
    for dev, so in result.sensors.items():
        assert np.array_equal(
            parallel.sensors[dev].world_from_sensor_quat_wxyz, so.world_from_sensor_quat_wxyz
        )
        assert parallel.sensors[dev].stats == so.stats
