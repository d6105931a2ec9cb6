"""A trial that starts seated: the static window is the first *standing* still window, told from the sitting ones
by the height change of the sensors (accelerometer integrated twice in the world frame) across each movement.

Short synthetic trials (one repetition) through the whole path: synth -> MT Manager files -> read_trial ->
fuse_trial -> compute_angles, scored against the generator's truth.
"""

import numpy as np
import pytest

from imupipe.errors import CalibrationError, ConfigError
from imupipe.fusion import fuse_trial
from imupipe.io.trial import read_trial
from imupipe.kinematics import AnglesParams, compute_angles
from imupipe.kinematics.heights import height_change_m
from imupipe.kinematics.reference import UPRIGHT_INSTANTS
from imupipe.kinematics.static import STANDING_AFTER_SEATED
from imupipe.synth import SynthConfig, generate_trial, write_trial
from imupipe.synth.config import default_sensors

SEGMENT_NAMES = ("shank", "thigh", "trunk", "arm")


def _rms_deg(a, b):
    return float(np.degrees(np.sqrt(np.nanmean((a - b) ** 2))))


def _fused(tmp_path, **changes):
    synth = generate_trial(SynthConfig(seed=1, n_repetitions=1).with_(**changes))
    folder = write_trial(synth, tmp_path / "trial")
    trial = read_trial(folder, sensors={dev: s.segment for dev, s in synth.sensors.items()})
    return synth, trial, fuse_trial(trial)


@pytest.mark.parametrize("posture", ["standing", "seated"])
@pytest.mark.parametrize("segments", [SEGMENT_NAMES, ("shank", "thigh")])
def test_seated_start_meets_the_standing_start_targets(tmp_path, posture, segments):
    synth, trial, fusion = _fused(tmp_path, initial_posture=posture, sensors=default_sensors(segments))
    res = compute_angles(trial, fusion)
    window = res.static_window
    first, second = synth.motion.transitions
    if posture == "seated":
        # Seated rest, rise, standing rest, sit: the window is the standing rest between the two transitions.
        assert window.source == STANDING_AFTER_SEATED
        assert first.end_s - 0.3 < window.start_s and window.end_s < second.start_s + 0.3
        assert res.summary()["static_window_source"] == STANDING_AFTER_SEATED
    else:
        assert window.source == "detected" and window.start_s == 0.0
    common = synth.common
    for i, name in enumerate(SEGMENT_NAMES):
        if name in segments:
            assert _rms_deg(res.q[name], synth.segment_angles[common, i]) <= 1.0, name
    assert _rms_deg(res.q["knee"], synth.q[common, 1]) <= 1.5
    if posture == "seated":
        # The trap is armed: calibrating on the first still window (seated) puts the thigh tens of degrees off.
        naive = compute_angles(trial, fusion, AnglesParams(static_window_s=(0.0, 4.0)))
        assert _rms_deg(naive.q["thigh"], synth.segment_angles[common, 1]) > 45.0


def test_height_changes_follow_the_synthetic_truth(tmp_path):
    synth, trial, fusion = _fused(tmp_path, initial_posture="seated")
    evidence = compute_angles(trial, fusion).diagnostics["static_window"]
    assert evidence["cue"] == "height_change" and "shank" not in evidence["sensors"]
    assert [r["posture"] for r in evidence["still_runs"]] == ["seated", "standing", "seated"]
    z_by_segment = {s.segment: s.position_in_world_m[:, 2] for s in synth.sensors.values()}
    rise_m = {"shank": (-0.05, 0.05), "thigh": (0.1, 0.25), "trunk": (0.25, 0.5), "arm": (0.25, 0.5)}
    rise, sit = evidence["movements"]
    for movement, sign in ((rise, 1.0), (sit, -1.0)):
        for seg, measured in movement["height_change_m"].items():
            z = z_by_segment[seg]
            true = float(
                np.interp(movement["end_s"], synth.time_s, z)
                - np.interp(movement["start_s"], synth.time_s, z)
            )
            assert abs(measured - true) < 0.03, (seg, measured, true)
            lo, hi = rise_m[seg]
            assert lo < sign * measured < hi, (seg, measured)
        assert sign * movement["combined_m"] > 0.3


def test_height_change_cancels_a_constant_acceleration_error():
    t = np.arange(0.0, 4.0, 0.01)
    tau = np.clip((t - 1.0) / 2.0, 0.0, 1.0)
    rise_m = 0.4
    acc = rise_m * 60.0 * tau * (1 - tau) * (1 - 2 * tau) / 2.0**2  # d2/dt2 of a minimum-jerk rise
    for bias_mps2 in (0.0, 0.05, -0.3):
        assert height_change_m(t, acc + bias_mps2, 0, t.size) == pytest.approx(rise_m, abs=2e-4)
    # Dropped samples are bridged; too few samples give NaN.
    gappy = acc.copy()
    gappy[150:160] = np.nan
    assert height_change_m(t, gappy, 0, t.size) == pytest.approx(rise_m, abs=2e-3)
    assert np.isnan(height_change_m(t, np.full(t.size, np.nan), 0, t.size))


def test_standing_start_angles_are_those_of_the_first_still_window(tmp_path):
    """The cue confirms a standing start and changes nothing: the angles are bit for bit those of the first still
    window, as taken before the cue existed (a cue too weak to count falls back to exactly that)."""
    _, trial, fusion = _fused(tmp_path)
    res = compute_angles(trial, fusion)
    old = compute_angles(trial, fusion, AnglesParams(static_min_rise_m=1e3))
    assert old.diagnostics["static_window"]["cue"] == "weak"
    assert res.diagnostics["static_window"]["cue"] == "height_change"
    assert res.diagnostics["static_window"]["still_runs"][0]["posture"] == "standing"
    assert res.static_window == old.static_window and res.static_window.start_index == 0
    for name in res.available:
        np.testing.assert_array_equal(res.q[name], old.q[name], err_msg=name)
        np.testing.assert_array_equal(res.q_std[name], old.q_std[name], err_msg=name)


def test_shank_only_seated_start_falls_back_and_says_so(tmp_path):
    """The shank sensor rises ~2 cm in a sit-to-stand: too little to tell the postures apart, so the first still
    window is taken as before, and the evidence says the cue was too weak."""
    _, trial, fusion = _fused(tmp_path, initial_posture="seated", sensors=default_sensors(("shank",)))
    res = compute_angles(trial, fusion)
    evidence = res.summary()["static_window_evidence"]
    assert res.static_window.source == "detected" and res.static_window.start_s == 0.0
    assert evidence["cue"] == "weak" and "too weak" in evidence["note"]
    assert evidence["largest_height_change_m"]["shank"] < 0.05


def test_a_standing_moment_too_short_for_a_window_is_the_upright_reference(tmp_path):
    """Rise, stand 0.3 s, sit down again: standing never lasts static_min_duration_s. The thigh's posture says
    the brief stand is standing, and its instant of full extension is the upright reference (before the posture
    cue this trial was refused)."""
    synth, trial, fusion = _fused(
        tmp_path, initial_posture="seated", standing_rest_s=0.3, duration_jitter=0.0
    )
    res = compute_angles(trial, fusion)
    rise, sit = synth.motion.transitions
    assert res.static_window.source == UPRIGHT_INSTANTS
    assert rise.end_s - 0.05 < res.static_window.start_s and res.static_window.end_s < sit.start_s + 0.35
    common = synth.common
    for i, name in enumerate(SEGMENT_NAMES):
        assert _rms_deg(res.q[name], synth.segment_angles[common, i]) <= 1.0, name
    assert _rms_deg(res.q["knee"], synth.q[common, 1]) <= 1.5


def test_no_standing_window_without_a_thigh_is_refused_in_one_line(tmp_path):
    """Without a thigh sensor the posture cannot follow the thigh: a seated start with a 0.3 s stand is refused,
    naming what was found, rather than calibrated on the seated window."""
    _, trial, fusion = _fused(
        tmp_path,
        initial_posture="seated",
        standing_rest_s=0.3,
        duration_jitter=0.0,
        sensors=default_sensors(("shank", "trunk")),
    )
    with pytest.raises(CalibrationError) as err:
        compute_angles(trial, fusion)
    message = str(err.value)
    assert "\n" not in message and "is seated" in message and "[calibration] static_window_s" in message
    assert "standing only" in message  # names the too-short standing still run
    assert "no thigh sensor" in message
    with pytest.raises(ConfigError, match="angles.static_min_rise_m"):
        AnglesParams(static_min_rise_m=0.0)


def test_a_declared_seated_static_pose_keeps_the_seated_window(tmp_path):
    """static_pose_rad says the static pose is seated: the first (seated) still window is wanted, not moved."""
    synth, trial, fusion = _fused(tmp_path, initial_posture="seated")
    seated_pose = tuple(float(a) for a in synth.segment_angles[synth.common][0])
    res = compute_angles(trial, fusion, AnglesParams(static_pose_rad=seated_pose))
    assert res.static_window.source == "detected" and res.static_window.start_s == 0.0
    assert res.diagnostics["static_window"]["cue"] == "not used"
    assert abs(res.q_measured["thigh"][0] - seated_pose[1]) < np.radians(1.0)


@pytest.mark.parametrize("explicit_window", [False, True])
def test_a_declared_seated_pose_is_not_mirrored(tmp_path, explicit_window):
    """Issue 12 (c): with the seated pose declared, the sign rule judged the excursions from the static pose
    (seated), so the thigh's rise to upright looked like the wrong sign and every angle came out mirrored about
    the seated pose (standing knee ~ -180 deg). The sign is judged from upright (the posture's instants of full
    extension), the offset comes from the declared pose: every target holds."""
    synth, trial, fusion = _fused(tmp_path, initial_posture="seated")
    common = synth.common
    seated_pose = tuple(float(a) for a in synth.segment_angles[common][0])
    window = (0.5, 2.5) if explicit_window else None
    res = compute_angles(trial, fusion, AnglesParams(static_pose_rad=seated_pose, static_window_s=window))
    assert res.static_window.source == ("params" if explicit_window else "detected")
    for i, name in enumerate(SEGMENT_NAMES):
        assert _rms_deg(res.q[name], synth.segment_angles[common, i]) <= 1.0, name
    for i, name in enumerate(("ankle", "knee", "hip", "shoulder")):
        assert _rms_deg(res.q[name], synth.q[common, i]) <= 1.5, name
    standing = synth.segment_angles[common, 1] > -0.05
    assert np.degrees(np.max(np.abs(res.q["knee"][standing]))) < 5.0  # standing knee straight, not -180


def test_a_declared_seated_pose_on_a_standing_window_is_refused(tmp_path):
    """The thigh's posture says the first still window is standing: declaring it seated is a contradiction."""
    synth, trial, fusion = _fused(tmp_path)
    with pytest.raises(CalibrationError, match="declares a seated thigh .* is standing") as err:
        compute_angles(trial, fusion, AnglesParams(static_pose_rad=(0.3, -1.45, 0.15, 0.0)))
    assert "\n" not in str(err.value)


def test_an_untrusted_movement_is_null_in_strict_json():
    """A movement longer than MAX_MOVEMENT_S has no trusted height change: NaN inside, null in summary.json
    (written with allow_nan=False), never a crash at the end of the run."""
    import json

    from imupipe.jsonsafe import json_ready
    from imupipe.kinematics.static import MAX_MOVEMENT_S, choose_static_window

    rate_hz = 50.0
    t = np.arange(0.0, 4.0 + MAX_MOVEMENT_S + 2.0 + 4.0, 1.0 / rate_hz)
    moving = (t > 4.0) & (t < 4.0 + MAX_MOVEMENT_S + 2.0)
    gyro = {"trunk": np.where(moving, 1.0, 0.0)}
    acc_norm = {"trunk": np.full(t.size, 9.81)}
    window, evidence = choose_static_window(t, gyro, acc_norm, AnglesParams(), {"trunk": np.zeros(t.size)})
    assert window.start_s == 0.0
    (movement,) = evidence["movements"]
    assert np.isnan(movement["height_change_m"]["trunk"])
    with pytest.raises(ValueError):
        json.dumps(evidence, allow_nan=False)
    dumped = json.dumps(
        json_ready(evidence), allow_nan=False
    )  # what the angles stage writes into summary.json
    assert json.loads(dumped)["movements"][0]["height_change_m"]["trunk"] is None
