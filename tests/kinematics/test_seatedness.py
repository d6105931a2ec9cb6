"""The one posture classifier (``kinematics/seatedness.py``) and its three users: the labels are one enum, the
pose classifier and the recording's seatedness are the same formula, the height cue and the declared static pose
classify as before."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imupipe.kinematics.params import AnglesParams
from imupipe.kinematics.seatedness import (
    SEATED_POSE_RAD,
    PostureClass,
    classify_pose,
    posture_by_heights,
    posture_coordinates,
)
from imupipe.kinematics.static import UPRIGHT_THIGH_MAX_RAD, declared_posture
from imupipe.motion.episodes import SEATED, STANDING
from imupipe.motion.posture import posture_signal

S, T, U = PostureClass.SEATED, PostureClass.STANDING, PostureClass.UNKNOWN


def test_labels_are_the_words_the_result_files_always_had():
    assert [c.value for c in PostureClass] == ["standing", "seated", "unknown", "implausible"]
    assert json.dumps({"kind": PostureClass.SEATED}) == '{"kind": "seated"}'
    assert f"{PostureClass.STANDING}" == "standing" and PostureClass("seated") is PostureClass.SEATED
    # the motion episodes use the same members, not look-alike strings
    assert SEATED is PostureClass.SEATED and STANDING is PostureClass.STANDING


def test_posture_coordinates_strongest_cue_first():
    assert posture_coordinates(["trunk", "knee", "thigh"]) == ("thigh", "knee")
    assert posture_coordinates(["trunk", "ankle", "hip"]) == ("ankle",)
    assert posture_coordinates(["arm", "hip"]) == ("hip",)
    assert posture_coordinates(["trunk", "arm", "shoulder"]) == ()
    assert posture_coordinates(["trunk", "tibia_incl"]) == ("tibia_incl",)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(0.05, 0.95), st.floats(0.05, 0.95)),
        min_size=5,
        max_size=40,
    )
)
def test_recording_seatedness_is_the_pose_classifier_on_physical_levels(moving):
    """A recording that rests exactly at upright and at the contract's seated pose has those as its levels, so
    every sample's seatedness from :func:`posture_signal` equals :func:`classify_pose` of that sample's pose."""
    th, kn = SEATED_POSE_RAD["thigh"], SEATED_POSE_RAD["knee"]
    rest = [(0.0, 0.0)] * 6 + [(1.0, 1.0)] * 6
    frac = np.array(rest + list(moving) + rest)
    q = {"thigh": frac[:, 0] * th, "knee": frac[:, 1] * kn}
    qd = {k: np.r_[np.zeros(12), np.full(len(moving), 2.0), np.zeros(12)] for k in q}
    sig = posture_signal(q, qd, slow_rad_s=0.1)
    assert sig.ok and sig.coordinates == ("thigh", "knee")
    for k in range(frac.shape[0]):
        label, s = classify_pose({"thigh": float(q["thigh"][k]), "knee": float(q["knee"][k])})
        assert sig.seatedness[k] == pytest.approx(s, rel=1e-12, abs=1e-15)
        assert s == pytest.approx(frac[k].mean(), rel=1e-12)  # the closed form: the mean of the fractions
        assert label is (S if s >= 0.5 else T)


def test_posture_by_heights_closed_cases():
    # rise of 0.30 m between two windows: seated, then standing; a sit-down of 0.25 m after: standing, seated
    assert posture_by_heights([0.30], 0.1) == [S, T]
    assert posture_by_heights([0.30, -0.25], 0.1) == [S, T, S]
    # too small a change tells nothing; NaN (untrusted) neither
    assert posture_by_heights([0.05], 0.1) == [U, U]
    assert posture_by_heights([float("nan")], 0.1) == [U, U]
    # two rises in a row contradict each other for the middle window (seated by one, standing by the other)
    assert posture_by_heights([0.3, 0.3], 0.1) == [S, U, T]
    assert posture_by_heights([], 0.1) == [U]


def _declared(thigh_rad: float) -> PostureClass:
    return declared_posture(AnglesParams(static_pose_rad=(0.0, thigh_rad, 0.0, 0.0)))


def test_declared_static_pose_as_the_old_thigh_rule_but_in_one_band():
    """The declared pose is not standing exactly where ``|thigh| > pi/4`` (the test before the classifier) held,
    except a thigh declared 0.725-0.785 rad behind vertical (now implausible) and the boundary -pi/4 itself."""
    grid = np.linspace(-2.0, 2.0, 4001)
    new = np.array([_declared(float(x)) is not T for x in grid])
    old = np.abs(grid) > UPRIGHT_THIGH_MAX_RAD
    differ = grid[new != old]
    assert differ.size > 0
    assert np.all((differ > 0.5 * abs(SEATED_POSE_RAD["thigh"]) - 1e-12) & (differ <= UPRIGHT_THIGH_MAX_RAD))
    assert _declared(0.0) is T and _declared(-1.45) is S and _declared(1.0) is PostureClass.IMPLAUSIBLE
    assert _declared(-math.pi / 4) is S  # the boundary: seated from pi/4 forward
    assert _declared(-0.78) is T and _declared(0.7) is T
