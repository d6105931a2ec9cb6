"""An arm held on the trunk throughout (arms folded) is refused, never calibrated as hanging (issue 12)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from imupipe.kinematics.arm_pose import (
    HELD_MAX_SHOULDER_RANGE_RAD,
    HELD_MIN_TRUNK_RANGE_RAD,
    held_arm_reason_from_angles,
)

T = np.linspace(0.0, 30.0, 3001)


def _trunk(lean_rad: float) -> np.ndarray:
    """Six chair rises: the trunk leans forward (negative) by ``lean_rad`` and back."""
    return -0.5 * lean_rad * (1.0 - np.cos(2.0 * np.pi * T / 5.0))


@settings(max_examples=40, deadline=None)
@given(
    lean=st.floats(np.radians(20.0), np.radians(50.0)),
    fold=st.floats(-0.6, 0.0),
    noise=st.floats(0.0, np.radians(0.5)),
    seed=st.integers(0, 1000),
)
def test_an_arm_that_turns_with_the_trunk_is_refused_with_its_numbers(lean, fold, noise, seed) -> None:
    rng = np.random.default_rng(seed)
    trunk = _trunk(lean)
    arm = trunk + fold + noise * rng.standard_normal(T.size)
    reason = held_arm_reason_from_angles(trunk, arm)
    assert reason is not None and reason.startswith("arm: held on the trunk throughout")
    trunk_range = np.percentile(trunk, 99) - np.percentile(trunk, 1)
    assert f"leans through {np.degrees(trunk_range):.0f} deg" in reason
    assert "calibration.trial" in reason and "static_pose_rad" in reason


@settings(max_examples=40, deadline=None)
@given(lean=st.floats(np.radians(20.0), np.radians(50.0)), hang=st.floats(0.6, 1.0))
def test_a_hanging_arm_is_kept(lean, hang) -> None:
    """A relaxed arm stays near vertical in the world (``hang`` = 1) or lags the trunk by a fraction ``hang`` of its
    lean: the shoulder turns by ``hang`` times the lean (>= 10 deg here, above the threshold), and the arm is kept."""
    trunk = _trunk(lean)
    arm = (1.0 - hang) * trunk
    assert np.ptp(arm - trunk) > HELD_MAX_SHOULDER_RANGE_RAD
    assert held_arm_reason_from_angles(trunk, arm) is None


def test_without_a_trunk_lean_nothing_is_said_and_nan_is_ignored() -> None:
    trunk = _trunk(0.5 * HELD_MIN_TRUNK_RANGE_RAD)
    assert (
        held_arm_reason_from_angles(trunk, trunk - 0.3) is None
    )  # quiet standing tells nothing about the arm
    trunk = _trunk(np.radians(40.0))
    arm = trunk - 0.35
    trunk[::7] = np.nan
    arm[::11] = np.nan
    assert held_arm_reason_from_angles(trunk, arm) is not None
    assert held_arm_reason_from_angles(np.full(10, np.nan), np.full(10, np.nan)) is None
