"""Issue 12, items 2 and 3: every clinical case calibrates with every default, against the synthetic truth.

Two kinds of test. On the trials' TRUE sensor orientations (skin artefacts, mounting tilt, measured gyro and
accelerometer with noise, bias and dropped packets, but no fusion error) the calibration alone must meet the
targets of issues 3 and 4: segments <= 1.0 deg RMS, joints <= 1.5 deg RMS. The remaining error sources are the
skin artefacts (~0.5 deg) and, without a standing rest, the posture at the 5xSTS turn-round, 0.2-0.5 deg short of
upright per segment (the hip ~0.8 deg), so the joints' margin is thinnest there. Through the fusion (files
written, read and fused as a user's) the signs must be right for every strategy: the fused tilt errs by 1-6 deg
during fast repeated rises (the fusion stage's error, reported, not this stage's), so there the test is the sign.
"""

import numpy as np
import pytest
from clinical_cases import (
    JOINT_NAMES,
    JOINT_TOL_DEG,
    SEGMENT_NAMES,
    SEGMENT_TOL_DEG,
    preset,
    rms_deg,
    true_orientation_angles,
)

from imupipe.errors import CalibrationError
from imupipe.kinematics import AnglesParams, compute_angles
from imupipe.kinematics.reference import UPRIGHT_INSTANTS
from imupipe.rotations import rotation_from_wxyz
from imupipe.synth import scenario
from imupipe.synth.strategies import ARMS_CROSSED_SHOULDER_RAD

#: name -> (seeds, expected static reference): every protocol, start, strategy, device mode, face, side.
CASES = {
    "5xSTS": ((11, 12), UPRIGHT_INSTANTS),
    "5xSTS_arms_crossed_6axis_128hz": ((13, 14), UPRIGHT_INSTANTS),
    "5xSTS_arms_crossed_6axis_128hz_overshoot": ((15, 16), UPRIGHT_INSTANTS),
    "5xSTS_arms_forward": ((17, 18), UPRIGHT_INSTANTS),
    "5xSTS_hands_on_thighs": ((19, 20), UPRIGHT_INSTANTS),
    "5xSTS_armrests": ((21, 22), UPRIGHT_INSTANTS),
    "5xSTS_left_upside_down_6axis": ((23, 24), UPRIGHT_INSTANTS),
    "30s_chair_stand_arms_crossed_6axis_128hz": ((25, 26), UPRIGHT_INSTANTS),
    "continuous": ((27, 28), UPRIGHT_INSTANTS),
    "standard_seated": ((29, 30), "detected_standing_after_seated_start"),
    "overshoot_seated": ((31, 32), "detected_standing_after_seated_start"),
    "arms_forward": ((33, 34), "detected"),
    "quasi_static": ((35, 36), "detected"),
    "momentum": ((37, 38), "detected"),
    "faces_mixed": ((39, 40), "detected"),
    "upside_down": ((41, 42), "detected"),
    "left_side": ((43, 44), "detected"),
}


def _score(synth, res) -> dict[str, float]:
    c = synth.common
    truth = {n: synth.segment_angles[c, i] for i, n in enumerate(SEGMENT_NAMES)}
    truth.update({n: synth.q[c, i] for i, n in enumerate(JOINT_NAMES)})
    return {n: rms_deg(res.q[n], truth[n]) for n in res.available}


def _reference_posture(synth, res) -> dict[str, float]:
    """|true angle| [deg] over the reference samples: how far from upright the body is there. A standing rest is
    upright (0); a 5xSTS turn-round never quite is (the sit-down starts before the rise ends: 0.2-0.5 deg per
    segment, ~1 deg at the hip). The calibration takes it as upright, so that much offset is the method's."""
    if res.static_window.source != UPRIGHT_INSTANTS:
        return dict.fromkeys(res.available, 0.0)
    c = synth.common
    sel = np.asarray(res.static_window.samples)
    seg = {n: float(np.mean(synth.segment_angles[c, i][sel])) for i, n in enumerate(SEGMENT_NAMES)}
    joint = {n: float(np.mean(synth.q[c, i][sel])) for i, n in enumerate(JOINT_NAMES)}
    return {n: abs(np.degrees({**seg, **joint}[n])) for n in res.available}


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "seed", "source"), [(n, s, src) for n, (seeds, src) in CASES.items() for s in seeds]
)
def test_the_calibration_meets_the_targets_on_every_case(name, seed, source):
    """Targets: segments <= 1.0 deg, joints <= 1.5 deg RMS, plus, without a standing rest, the body's own distance
    from upright at the reference instants (measured on the truth: up to ~1.2 deg at the hip, ~1.5 deg at the
    shoulder of arms swinging forward)."""
    synth, res = true_orientation_angles(preset(name, seed=seed))
    assert res.static_window.source == source
    assert res.unavailable == {
        k: v for k, v in res.unavailable.items() if v.startswith(("no sensor", "needs"))
    }
    errors = _score(synth, res)
    off_upright = _reference_posture(synth, res)
    # The legs and trunk are upright to within a degree at the turn-round (the arm may be swinging there).
    assert all(off_upright[n] < 1.0 for n in ("shank", "thigh", "trunk") if n in off_upright), off_upright
    for n, err in errors.items():
        target = SEGMENT_TOL_DEG if n in SEGMENT_NAMES else JOINT_TOL_DEG
        assert err <= target + off_upright[n], (n, round(err, 2), round(off_upright[n], 2), errors)


#: The arm strategies through the whole read-fuse-calibrate path, with an arm sensor, 9- and 6-axis.
ARM_CASES = {
    "5xSTS_arms_forward": preset("5xSTS_arms_forward", seed=51),
    "5xSTS_arms_forward_6axis_128hz": scenario(
        protocol="5xSTS", strategies=("arms_forward",), mode="6axis", rate_hz=128.0, seed=52
    ),
    "5xSTS_hands_on_thighs_6axis": scenario(
        protocol="5xSTS", strategies=("hands_on_thighs",), mode="6axis", seed=53
    ),
    "5xSTS_armrests": preset("5xSTS_armrests", seed=54),
    "arms_forward_6axis": scenario(strategies=("arms_forward",), mode="6axis", seed=55),
    "30s_chair_stand_arms_forward": scenario(
        protocol="30s_chair_stand", strategies=("arms_forward",), seed=56
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("key", list(ARM_CASES))
def test_no_sign_is_flipped_through_the_fusion(fused, key):
    """Issue 12: arms swinging forward flipped the arm (53 deg RMS, a 176 deg heading offset logged and ignored).
    Every segment's calibrated mediolateral axis points the true way (within 25 deg: a flip is 180), and the
    mirror is far off: the arm's error is a few degrees of fused tilt, not tens."""
    case = fused(key, ARM_CASES[key])
    res = compute_angles(case.trial, case.fusion)
    assert res.unavailable == {}
    for seg, cal in res.calibration.items():
        true_mount = rotation_from_wxyz(case.synth.sensors[cal.device_id].sensor_from_segment_quat_wxyz)
        true_ml = true_mount.apply([0.0, 1.0, 0.0])
        assert float(cal.ml_axis_in_sensor @ true_ml) > np.cos(np.radians(25.0)), (seg, cal.sign_rule)
    assert rms_deg(res.q["arm"], case.truth("arm")) < 4.0
    if case.synth.config.magnetometer:  # the arm's axis agrees with the trunk's in the shared heading
        assert abs(res.diagnostics["heading_offset_rad"]["shoulder"]) < np.radians(60.0)
    rule = res.calibration["arm"].sign_rule
    assert rule.startswith("shared heading" if case.synth.config.magnetometer else "forward travel"), rule


def test_arms_crossed_with_an_arm_sensor_needs_its_standing_pose():
    """Arms folded on the chest never leave the trunk: the shoulder is constant and no motion shows its value;
    taken as hanging (the static pose's 0) the arm would be off by the fold (20 deg), so it is refused with the
    reason (:mod:`imupipe.kinematics.arm_pose`), the legs and trunk kept; declaring it in static_pose_rad
    (arm = trunk + shoulder, standing trunk 0) gives the targets. The calibration recording (calibration.trial,
    arms hanging) is the other way: tests/kinematics/test_calibration_trial.py."""
    cfg = preset("arms_crossed", seed=61)
    synth, plain = true_orientation_angles(cfg)
    assert "arm" not in plain.available and "shoulder" not in plain.available
    fold = np.degrees(-ARMS_CROSSED_SHOULDER_RAD)
    assert "held on the trunk" in plain.unavailable["arm"] and fold > 15.0
    assert {"shank", "thigh", "trunk", "ankle", "knee", "hip"} <= set(plain.available)
    with pytest.raises(CalibrationError, match="held on the trunk"):
        true_orientation_angles(cfg, AnglesParams(strict=True))
    pose = (0.0, 0.0, 0.0, ARMS_CROSSED_SHOULDER_RAD)
    synth, declared = true_orientation_angles(cfg, AnglesParams(static_pose_rad=pose))
    errors = _score(synth, declared)
    assert errors["arm"] <= SEGMENT_TOL_DEG and errors["shoulder"] <= JOINT_TOL_DEG, errors
