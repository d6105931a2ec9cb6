"""Error sources: noise levels, gyro bias, dropped packets, counters, edges, mounts, on-board orientation."""

import numpy as np
import pytest

from imupipe.rotations import geodesic_angle_rad, rotation_from_wxyz
from imupipe.synth import CLEAN, SensorSpec, SynthConfig, generate_trial


@pytest.fixture(scope="module")
def realistic():
    return generate_trial(SynthConfig(seed=11))


def test_white_noise_has_the_configured_density(realistic):
    cfg = realistic.config
    sq = np.sqrt(cfg.rate_hz)
    for s in realistic.sensors.values():
        acc_err = s.acc_in_sensor_mps2 - s.acc_true_in_sensor_mps2 - s.acc_bias_mps2
        gyr_err = s.gyr_in_sensor_rad_s - s.gyr_true_in_sensor_rad_s - s.gyr_bias_rad_s
        mag_err = s.mag_in_sensor_au - s.mag_true_in_sensor_au
        for err, density in (
            (acc_err, cfg.acc_noise_density_mps2_rthz),
            (gyr_err, cfg.gyr_noise_density_rad_s_rthz),
            (mag_err, cfg.mag_noise_density_au_rthz),
        ):
            np.testing.assert_allclose(err.std(axis=0), density * sq, rtol=0.06)
            assert np.abs(err.mean(axis=0)).max() < 4 * density * sq / np.sqrt(err.shape[0])


def test_gyro_bias_is_constant_plus_slow_walk():
    trial = generate_trial(SynthConfig(seed=2, gyr_bias_std_rad_s=0.01, gyr_bias_random_walk_rad_s_rts=1e-4))
    biases = np.array([s.gyr_bias_rad_s[0] for s in trial.sensors.values()])
    assert np.abs(biases).max() > 0.003  # drawn with std 0.01 rad/s
    for s in trial.sensors.values():
        drift = s.gyr_bias_rad_s[-1] - s.gyr_bias_rad_s[0]
        duration = trial.time_s[-1] - trial.time_s[0]
        assert np.abs(drift).max() < 5 * 1e-4 * np.sqrt(duration)
        steps = np.diff(s.gyr_bias_rad_s, axis=0)
        np.testing.assert_allclose(steps.std(), 1e-4 * np.sqrt(1 / trial.rate_hz), rtol=0.1)
    at_rest = trial.time_s < 4.0
    s = next(iter(trial.sensors.values()))
    np.testing.assert_allclose(
        s.gyr_in_sensor_rad_s[at_rest].mean(axis=0), s.gyr_bias_rad_s[at_rest].mean(axis=0), atol=5e-4
    )


def test_dropped_packets_come_in_bursts_and_keep_file_edges(realistic):
    cfg = realistic.config
    total = 0
    for s in realistic.sensors.values():
        rows = np.flatnonzero(s.kept)
        inside = np.zeros_like(s.kept)
        inside[rows[0] : rows[-1] + 1] = True
        dropped = inside & ~s.kept
        total += dropped.sum()
        # Gaps in the kept counters are exactly the dropped samples.
        gaps = np.diff(realistic.counter[s.kept]) - 1
        assert gaps.sum() == dropped.sum()
        assert gaps.max() >= 2  # at least one burst longer than one packet
    duration = realistic.time_s[-1] - realistic.time_s[0]
    expected = cfg.drop_bursts_per_s * cfg.drop_burst_mean_samples * duration * len(realistic.sensors)
    assert 0.3 * expected < total < 2.0 * expected


def test_sensors_start_and_end_at_different_counters(realistic):
    firsts = {int(realistic.counter[s.kept][0]) for s in realistic.sensors.values()}
    lasts = {int(realistic.counter[s.kept][-1]) for s in realistic.sensors.values()}
    assert len(firsts) > 1 and len(lasts) > 1
    common = np.flatnonzero(realistic.common)
    assert realistic.time_s[common[0]] == 0.0
    assert max(firsts) == realistic.counter[common[0]]
    assert min(lasts) == realistic.counter[common[-1]]


def test_counter_starts_where_configured_and_wraps_at_65535():
    trial = generate_trial(CLEAN.with_(counter_start=65000, n_repetitions=1))
    raw = trial.counter % 65536
    assert raw[0] == 65000
    wraps = np.flatnonzero(np.diff(raw) < 0)
    assert wraps.size == 1 and raw[wraps[0]] == 65535 and raw[wraps[0] + 1] == 0
    no_wrap = generate_trial(CLEAN.with_(counter_start=0, n_repetitions=1))
    assert np.all(np.diff(no_wrap.counter % 65536) == 1)


def test_clean_preset_has_no_error_at_all():
    trial = generate_trial(CLEAN.with_(n_repetitions=1))
    for s in trial.sensors.values():
        assert s.kept.all()
        np.testing.assert_array_equal(s.acc_in_sensor_mps2, s.acc_true_in_sensor_mps2)
        np.testing.assert_array_equal(s.gyr_in_sensor_rad_s, s.gyr_true_in_sensor_rad_s)
        np.testing.assert_allclose(s.onboard_quat_wxyz, s.world_from_sensor_quat_wxyz, atol=1e-12)
    assert trial.common.all()


def test_onboard_orientation_is_truth_plus_configured_noise(realistic):
    cfg = realistic.config
    for s in realistic.sensors.values():
        err = geodesic_angle_rad(
            rotation_from_wxyz(s.world_from_sensor_quat_wxyz), rotation_from_wxyz(s.onboard_quat_wxyz)
        )
        # |3-D Gaussian of per-axis std sigma| has RMS sqrt(3) sigma.
        np.testing.assert_allclose(
            np.sqrt(np.mean(err**2)), np.sqrt(3) * cfg.onboard_orientation_noise_rad, rtol=0.05
        )
    assert (
        generate_trial(CLEAN.with_(onboard_orientation=False, n_repetitions=1))
        .sensors["00B4A1C2"]
        .onboard_quat_wxyz
        is None
    )


def test_explicit_mount_subset_and_heading_are_honoured():
    mount = (np.cos(0.4), 0.0, 0.0, np.sin(0.4))
    cfg = CLEAN.with_(
        sensors=(SensorSpec("thigh", "00B40001", mount, (0.0, -0.1, 0.5)), SensorSpec("arm", "00B40002")),
        heading_rad=1.0,
        n_repetitions=1,
    )
    trial = generate_trial(cfg)
    assert list(trial.sensors) == ["00B40001", "00B40002"]
    thigh = trial.sensors["00B40001"]
    np.testing.assert_allclose(thigh.sensor_from_segment_quat_wxyz, mount, atol=1e-12)
    # world_from_sensor = world_from_segment * segment_from_sensor, at every sample.
    seg = rotation_from_wxyz(trial.world_from_segment_quat_wxyz["thigh"])
    predicted = seg * rotation_from_wxyz(np.array(mount)).inv()
    assert geodesic_angle_rad(predicted, rotation_from_wxyz(thigh.world_from_sensor_quat_wxyz)).max() < 1e-12
    # Standing, the segment frame is the sagittal frame turned by the heading: its x axis points that way.
    x_world = seg[0].apply([1.0, 0.0, 0.0])
    np.testing.assert_allclose(x_world, [np.cos(1.0), np.sin(1.0), 0.0], atol=1e-12)


def test_same_seed_same_trial_other_seed_other_trial():
    a, b = generate_trial(SynthConfig(seed=5)), generate_trial(SynthConfig(seed=5))
    c = generate_trial(SynthConfig(seed=6))
    for dev in a.sensors:
        np.testing.assert_array_equal(a.sensors[dev].acc_in_sensor_mps2, b.sensors[dev].acc_in_sensor_mps2)
        np.testing.assert_array_equal(a.sensors[dev].kept, b.sensors[dev].kept)
    assert a.body.heading_rad != c.body.heading_rad


@pytest.mark.parametrize(
    "changes",
    [
        {"rate_hz": 0.0},
        {"counter_start": 70000},
        {"sensors": ()},
        {"duration_jitter": 0.7},
        {"initial_standing_s": 0},
        {"initial_posture": "sitting"},
    ],
)
def test_invalid_config_is_refused(changes):
    with pytest.raises(ValueError, match="invalid SynthConfig") as err:
        SynthConfig(**changes)
    assert next(iter(changes)) in str(err.value)  # the message names the field
