"""Phase detection on kinematic truth cases (several seeds, profiles, coordinate subsets, NaN gaps), the posture
classifier, and the real tibia sit-to-stand recording."""

from __future__ import annotations

import json

import numpy as np
import pytest
from motion_truth import make_case
from real_tibia import tibia_inclination

from imupipe.errors import MotionGeneratorError
from imupipe.kinematics.seatedness import PostureClass, classify_pose
from imupipe.motion.phases import detect_phases
from imupipe.motion.posture import posture_levels, posture_signal, two_class_split

TOL_S = 0.2


def assert_matches_truth(result, truth, tol_s=TOL_S):
    found = result.transitions
    assert [p.kind for p in found] == [k for k, _, _ in truth]
    for p, (_, start, end) in zip(found, truth, strict=True):
        assert abs(p.start_s - start) < tol_s, (p, start)
        assert abs(p.end_s - end) < tol_s, (p, end)
        assert 0.0 < p.confidence <= 1.0


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("shape", ["minjerk", "cosine"])
def test_every_transition_found_within_tolerance(seed, shape):
    case = make_case(seed, shape=shape)
    result = detect_phases(case.time_s, case.q, case.qd)
    assert_matches_truth(result, case.transitions)
    kinds = [p.kind for p in result.phases]
    assert kinds[0] == "standing" and kinds[-1] == "standing"
    assert kinds[1:4] == ["stand_to_sit", "seated", "sit_to_stand"]
    # Phases are contiguous in time and do not overlap.
    for a, b in zip(result.phases, result.phases[1:], strict=False):
        assert a.end_index < b.start_index


@pytest.mark.parametrize("subset", [("shank",), ("thigh",), ("knee",), ("ankle", "knee", "hip", "shoulder")])
def test_any_subset_of_coordinates(subset):
    case = make_case(5, names=subset)
    result = detect_phases(case.time_s, case.q, case.qd)
    assert_matches_truth(result, case.transitions)


def test_velocities_derived_when_not_given():
    case = make_case(6, names=("thigh", "shank"))
    result = detect_phases(case.time_s, case.q, {})
    assert_matches_truth(result, case.transitions)


def test_nan_gaps_short_and_long():
    case = make_case(7)
    q = {k: v.copy() for k, v in case.q.items()}
    qd = {k: v.copy() for k, v in case.qd.items()}
    t = case.time_s
    kind, start, end = case.transitions[0]
    short = [(start + 0.5, start + 0.6), (3.0, 3.1), (end + 0.5, end + 0.55)]  # inside motion and rests
    _, s2, e2 = case.transitions[3]
    long_gap = (s2 - 0.5, s2 + 1.5)  # swallows the start of the 4th transition
    for a, b in [*short, long_gap]:
        sel = (t >= a) & (t < b)
        for d in (q, qd):
            for v in d.values():
                v[sel] = np.nan
    result = detect_phases(t, q, qd)
    found = result.transitions
    truth = [tr for i, tr in enumerate(case.transitions) if i != 3]
    assert_matches_truth(result, truth)
    assert found[0].extra["data_fraction"] < 1.0
    assert (result.labels == -1).any()


def test_to_json_follows_contract():
    case = make_case(8, n_reps=2)
    doc = json.loads(json.dumps(detect_phases(case.time_s, case.q, case.qd).to_json(), allow_nan=False))
    assert len(doc["phases"]) == 4
    for entry in doc["phases"]:
        assert entry["kind"] in ("stand_to_sit", "sit_to_stand")
        assert entry["start_s"] < entry["end_s"]
    assert {s["kind"] for s in doc["segments"]} == {"standing", "stand_to_sit", "seated", "sit_to_stand"}


def test_no_leg_angle_or_no_data_raises():
    t = np.arange(0, 5, 0.01)
    with pytest.raises(MotionGeneratorError, match="needs a thigh, knee or shank angle"):
        detect_phases(t, {"trunk": np.sin(t), "arm": np.cos(t)}, None)
    with pytest.raises(MotionGeneratorError, match="finite samples"):
        detect_phases(t, {"thigh": np.full(t.size, np.nan)}, {})


def test_no_posture_held_or_no_second_posture_is_no_transition_with_a_reason():
    """A thigh turning 5 rad at 1 rad/s holds no posture; walking swings it by 0.6 rad (less than any chair)."""
    t = np.arange(0, 5, 0.01)
    ramp = detect_phases(t, {"thigh": -t}, {"thigh": np.full(t.size, -1.0)})
    assert not ramp.transitions and "never hold a posture" in ramp.reason
    swing = 0.3 * np.sin(2 * np.pi * t) - 0.1
    walk = detect_phases(t, {"thigh": swing}, {"thigh": 0.6 * np.pi * np.cos(2 * np.pi * t)})
    assert (
        not walk.transitions and "no seated and standing postures" in walk.reason and "thigh" in walk.reason
    )
    doc = json.loads(json.dumps(walk.to_json(), allow_nan=False))
    assert doc["phases"] == [] and doc["reason"] == walk.reason


def test_two_class_split_lies_between_separated_clusters():
    rng = np.random.default_rng(3)
    for n_low, n_high in ((900, 100), (100, 900), (500, 500)):
        x = np.concatenate([rng.normal(0.0, 0.05, n_low), rng.normal(1.4, 0.05, n_high)])
        assert 0.2 < two_class_split(rng.permutation(x)) < 1.2
    assert np.isnan(two_class_split(np.ones(5))) and np.isnan(two_class_split(np.array([np.nan, 1.0])))


def test_posture_levels_ignore_a_calibration_offset():
    """The levels come from the record: a 0.3 rad offset of every angle shifts them by 0.3 rad and nothing else."""
    case = make_case(2)
    base = posture_signal(case.q, case.qd, slow_rad_s=0.3)
    shifted = posture_signal({k: v + 0.3 for k, v in case.q.items()}, case.qd, slow_rad_s=0.3)
    np.testing.assert_allclose(base.seatedness, shifted.seatedness, atol=1e-9)
    thigh = posture_levels("thigh", case.q["thigh"], case.qd["thigh"], 0.3)
    assert thigh.ok and thigh.sign == -1.0
    assert abs(thigh.standing_rad) < 0.02 and abs(thigh.seated_rad - 1.45) < 0.02


def test_posture_coordinates_that_disagree_are_reported():
    """A knee with the wrong sign reads seated whenever the thigh reads standing: no phase, and the reason says so."""
    case = make_case(2)
    q = {"thigh": case.q["thigh"], "knee": -case.q["knee"]}
    result = detect_phases(case.time_s, q, {"thigh": case.qd["thigh"], "knee": -case.qd["knee"]})
    assert not result.transitions and "disagree" in result.reason


def test_classify_pose_on_the_physical_levels():
    assert classify_pose({"thigh": -1.45, "knee": -1.75, "trunk": 0.2}) == ("seated", pytest.approx(1.0))
    assert classify_pose({"thigh": -1.45})[0] is PostureClass.SEATED  # the enum, equal to the old string
    assert classify_pose({"thigh": 0.05, "knee": -0.05})[0] == "standing"
    assert classify_pose({"shank": 0.3})[0] == "seated" and classify_pose({"shank": 0.02})[0] == "standing"
    assert (
        classify_pose({"trunk": 0.4})[0] == "unknown"
        and classify_pose({"thigh": float("nan")})[0] == "unknown"
    )
    # a seated rest calibrated as upright: the standing pose then reads thigh +1.45, knee +1.75 (legs bent backwards)
    assert classify_pose({"thigh": 1.45, "knee": 1.75}) == ("implausible", pytest.approx(-1.0))
    assert classify_pose({"thigh": 0.3, "knee": 0.05})[0] == "standing"  # 17 deg of hip extension: a body can


def downward_crossings_s(t, incl_rad, level_deg=20.0):
    """Times [s] where the inclination falls through ``level_deg`` (independent of the detector)."""
    x = np.degrees(incl_rad)
    ok = np.isfinite(x[:-1]) & np.isfinite(x[1:])
    idx = np.flatnonzero(ok & (x[:-1] >= level_deg) & (x[1:] < level_deg))
    return t[idx]


def test_real_tibia_trial_eight_cycles():
    """What the recording shows (tibia inclination 4-10 deg standing, 28-39 deg seated): 3-8 s fidgets (swings to
    41-50 deg that turn round within 0.05 s: not sits), then 8 sit/stand cycles, the first (8.4-11.3 s) without a
    still seated moment. Every rise contains the instant the tibia falls through 20 deg; every sit-down the instant
    it climbs through it; seat-off and seat-on are not determined (no thigh angle for the hip height)."""
    t, incl, rec = tibia_inclination()
    assert rec.n_rows == 1459 and t.size == 1527 and np.isnan(incl).sum() == 68
    result = detect_phases(t, {"shank": incl}, None)
    rises = result.of_kind("sit_to_stand")
    sits = result.of_kind("stand_to_sit")
    assert len(rises) == 8 and len(sits) == 8 and len(result.repetitions) == 8
    down = downward_crossings_s(t, incl)
    down = down[down > 8.0]  # after the fidgets
    up = downward_crossings_s(t, -incl, -20.0)
    up = up[up > 8.0]
    assert down.size == 8 and up.size == 8 and 10.5 < down[0] < 11.5
    for p, c in zip(rises, down, strict=True):
        assert p.start_s < c < p.end_s and 0.4 < p.end_s - p.start_s < 2.2
        assert p.extra["seat_off_s"] is None
        after = np.nanmedian(incl[p.end_index + 1 : p.end_index + 11])
        assert np.degrees(after) < 15  # standing after the rise
    for p, c in zip(sits, up, strict=True):
        assert p.start_s < c < p.end_s and p.extra["seat_on_s"] is None
        before = np.nanmedian(incl[max(0, p.start_index - 10) : p.start_index])
        assert np.degrees(before) < 15  # standing before the sit-down
    for p in result.of_kind("seated"):
        assert np.degrees(np.nanmedian(incl[p.start_index : p.end_index + 1])) > 25
    assert sits[0].start_s > 8.0  # the fidgets are not cycles
    assert result.clinical["first_movement_s"] == pytest.approx(rises[0].start_s, abs=1e-3)


def test_velocity_noise_ignores_the_motion_share():
    from imupipe.motion.activity import velocity_noise

    rng = np.random.default_rng(1)
    noise = rng.standard_normal(4000) * 0.02
    moving = np.where(np.arange(4000) < 2000, 0.0, 1.0 * np.sin(np.arange(4000) / 50.0) ** 2)
    assert velocity_noise(noise + moving) == pytest.approx(0.02, rel=0.15)
    assert velocity_noise(noise + moving, max_rad_s=0.01) == 0.01
