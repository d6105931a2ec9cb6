"""Phase detection on kinematic truth cases (several seeds, profiles, coordinate subsets, NaN gaps) and on the
real tibia sit-to-stand recording."""

from __future__ import annotations

import json

import numpy as np
import pytest
from motion_truth import make_case
from real_tibia import tibia_inclination

from imupipe.errors import MotionGeneratorError
from imupipe.motion.phases import detect_phases
from imupipe.motion.posture import classify_rests, posture_score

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


def test_all_motion_raises():
    t = np.arange(0, 5, 0.01)
    with pytest.raises(MotionGeneratorError, match="no rest"):
        detect_phases(t, {"thigh": -t}, {"thigh": np.full(t.size, -1.0)})
    with pytest.raises(MotionGeneratorError, match="finite samples"):
        detect_phases(t, {"thigh": np.full(t.size, np.nan)}, {})


def test_posture_score_and_clusters():
    assert posture_score({"thigh": 0.0, "knee": 0.0}) == pytest.approx(0.0)
    assert posture_score({"thigh": -1.45, "knee": -1.75, "hip": 1.6}) == pytest.approx(1.0)
    assert posture_score({"trunk": 0.3, "thigh": -1.4}) == pytest.approx(1.4 / 1.45)  # trunk ignored
    seated, margin, thr = classify_rests(np.array([0.35, 0.55, 1.8, 2.0]), 0.5, 0.4)
    assert seated.tolist() == [False, False, True, True] and 0.55 < thr < 1.8
    seated, _, thr = classify_rests(np.array([0.1, 0.2]), 0.5, 0.4)
    assert not seated.any() and thr == 0.5


def downward_crossings_s(t, incl_rad, level_deg=20.0):
    """Times [s] where the inclination falls through ``level_deg`` (independent of the detector)."""
    x = np.degrees(incl_rad)
    ok = np.isfinite(x[:-1]) & np.isfinite(x[1:])
    idx = np.flatnonzero(ok & (x[:-1] >= level_deg) & (x[1:] < level_deg))
    return t[idx]


def test_real_tibia_trial_seven_rises():
    """What the recording shows (tibia inclination 4-10 deg standing, 28-39 deg seated): 3-9 s stepping-like
    movements, a 9-11.5 s excursion to 32 deg without any still period (not a seated rest), then 7 cycles each
    with a still seated rest. Every rise is where the tibia falls through 20 deg after a still seated rest."""
    t, incl, rec = tibia_inclination()
    assert rec.n_rows == 1459 and t.size == 1527 and np.isnan(incl).sum() == 68
    result = detect_phases(t, {"shank": incl}, None)
    rises = result.of_kind("sit_to_stand")
    sits = result.of_kind("stand_to_sit")
    assert len(rises) == 7 and len(sits) == 7
    crossings = downward_crossings_s(t, incl)
    crossings = crossings[crossings > 9.0]  # after the stepping
    assert crossings.size == 8 and 10.5 < crossings[0] < 11.5  # the excursion, then one per rise
    for p, c in zip(rises, crossings[1:], strict=True):
        assert p.start_s < c < p.end_s
        assert 0.4 < p.end_s - p.start_s < 1.4
        before = np.nanmedian(incl[max(0, p.start_index - 20) : p.start_index])
        after = np.nanmedian(incl[p.end_index + 1 : p.end_index + 21])
        assert np.degrees(before) > 25 and np.degrees(after) < 15  # seated -> standing
    for p in result.of_kind("seated"):
        assert np.degrees(np.nanmedian(incl[p.start_index : p.end_index + 1])) > 25
    assert sits[0].start_s > 12.5  # the stepping and the excursion are not cycles


def test_velocity_noise_ignores_the_motion_share():
    from imupipe.motion.activity import velocity_noise

    rng = np.random.default_rng(1)
    noise = rng.standard_normal(4000) * 0.02
    moving = np.where(np.arange(4000) < 2000, 0.0, 1.0 * np.sin(np.arange(4000) / 50.0) ** 2)
    assert velocity_noise(noise + moving) == pytest.approx(0.02, rel=0.15)
    assert velocity_noise(noise + moving, max_rad_s=0.01) == 0.01
