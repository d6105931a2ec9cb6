"""Height changes from the upward acceleration: a movement that goes both up and down by the posture threshold holds
several transitions and gives no posture cue (``heights.one_way_height_change_m``), whatever its net drift."""

from __future__ import annotations

import numpy as np
import pytest

from imupipe.kinematics.heights import height_change_m, one_way_height_change_m

RATE_HZ = 100.0


def _smooth_step(t: np.ndarray, t0: float, duration: float, height: float) -> np.ndarray:
    """Height of a minimum-jerk move of ``height`` [m] from ``t0`` over ``duration`` [s] (rest at both ends)."""
    s = np.clip((t - t0) / duration, 0.0, 1.0)
    return height * (10 * s**3 - 15 * s**4 + 6 * s**5)


def _acc(height: np.ndarray) -> np.ndarray:
    return np.gradient(np.gradient(height, 1.0 / RATE_HZ), 1.0 / RATE_HZ)


def test_one_rise_gives_its_height_and_a_small_dip_does_not_hide_it():
    t = np.arange(0.0, 4.0, 1.0 / RATE_HZ)
    rise = _smooth_step(t, 1.0, 1.5, 0.40)
    got = one_way_height_change_m(t, _acc(rise), 0, t.size, 0.1)
    assert got == pytest.approx(0.40, abs=5e-3)
    assert got == height_change_m(t, _acc(rise), 0, t.size)
    dipped = rise - _smooth_step(t, 0.2, 0.4, 0.05) + _smooth_step(t, 0.6, 0.3, 0.05)  # a 5-cm dip first
    assert one_way_height_change_m(t, _acc(dipped), 0, t.size, 0.1) == pytest.approx(0.40, abs=5e-3)


@pytest.mark.parametrize("cycles", [1, 5])
def test_rises_and_sit_downs_between_two_seated_rests_give_no_cue(cycles):
    """Seated -> (up, down) x cycles -> seated with a drift that leaves the net at -12 cm (the 5xSTS measured):
    the net says 'came down', the path says up and down."""
    t = np.arange(0.0, 1.0 + 1.8 * cycles + 1.0, 1.0 / RATE_HZ)
    height = np.zeros_like(t)
    for k in range(cycles):
        start = 1.0 + 1.8 * k
        height += _smooth_step(t, start, 0.7, 0.40) - _smooth_step(t, start + 0.9, 0.8, 0.40)
    height += _smooth_step(t, 0.5, t[-1] - 1.0, -0.12)  # the drift, as a slow descent
    acc = _acc(height)
    assert height_change_m(t, acc, 0, t.size) == pytest.approx(-0.12, abs=0.01)
    assert np.isnan(one_way_height_change_m(t, acc, 0, t.size, 0.1))
    assert one_way_height_change_m(t, acc, 0, t.size, 0.5) == pytest.approx(
        -0.12, abs=0.01
    )  # below threshold


def test_too_few_samples_is_nan():
    t = np.arange(0.0, 1.0, 1.0 / RATE_HZ)
    acc = np.full(t.size, np.nan)
    acc[:10] = 0.0
    assert np.isnan(one_way_height_change_m(t, acc, 0, t.size, 0.1))
