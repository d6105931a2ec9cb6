"""The rate assumed across dropped packets (imupipe.fusion.bridge): exact on polynomial rates, the straight line past
CUBIC_MAX_GAP_S, and the orientation after a dropout in a fast swing against its closed form."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from imupipe.fusion import FusionParams, fuse_sensor
from imupipe.fusion.bridge import CUBIC_MAX_GAP_S, bridge_rates, interval_rates

from .synthetic import error_deg

RATE_HZ = 100.0


def _poly_rates(t: np.ndarray, coeffs: np.ndarray) -> np.ndarray:
    """(N, 3) rates [rad/s], each axis the polynomial sum_p coeffs[p, axis] t^p."""
    return np.stack([np.polynomial.polynomial.polyval(t, coeffs[:, i]) for i in range(3)], axis=1)


def _linear(t: np.ndarray, has: np.ndarray, gyr: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t[~has], t[has], gyr[has, i]) for i in range(3)], axis=1)


@settings(max_examples=60, deadline=None)
@given(
    coeffs=st.lists(st.floats(-2.0, 2.0), min_size=12, max_size=12),
    start=st.integers(2, 40),
    length=st.integers(1, int(CUBIC_MAX_GAP_S * RATE_HZ) - 1),
)
def test_a_cubic_rate_is_bridged_exactly(coeffs: list[float], start: int, length: int) -> None:
    """Two samples on each side of a gap shorter than CUBIC_MAX_GAP_S: a rate that is a cubic of time comes back
    to rounding, NaN in the gap's rows notwithstanding."""
    t = np.arange(start + length + 10) / RATE_HZ
    c = np.asarray(coeffs).reshape(4, 3)
    truth = _poly_rates(t, c)
    has = np.ones(t.size, bool)
    has[start : start + length] = False
    gyr = np.where(has[:, None], truth, np.nan)
    got = bridge_rates(t, has, gyr)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, truth[~has], atol=1e-9 * (1.0 + np.abs(truth).max()))


def test_the_cubic_follows_a_curved_rate_the_line_cuts() -> None:
    """A rate peak inside a 0.1 s gap: the line misses the peak by L^2/8 |w''|, the cubic is close."""
    t = np.arange(200) / RATE_HZ
    truth = np.column_stack(
        [5.0 * np.sin(2 * np.pi * t), np.zeros_like(t), np.zeros_like(t)]
    )  # peak at 0.25 s
    has = np.ones(t.size, bool)
    has[20:30] = False  # 0.20-0.29 s
    gyr = np.where(has[:, None], truth, np.nan)
    err_line = np.abs(_linear(t, has, gyr) - truth[~has])[:, 0].max()
    err_cubic = np.abs(bridge_rates(t, has, gyr) - truth[~has])[:, 0].max()
    assert err_line > 0.2  # the closed form: 0.11^2/8 * 5 (2 pi)^2 = 0.30 rad/s at the middle
    assert err_cubic < 0.02 * err_line


def test_one_sample_between_two_gaps_gives_the_quadratic() -> None:
    """A gap whose left neighbour is a lone sample (another gap before it): the three nodes there are, exact on
    a quadratic rate."""
    t = np.arange(40) / RATE_HZ
    c = np.array([[0.3, -1.0, 0.5], [2.0, 0.7, -1.5], [-4.0, 3.0, 6.0]])
    truth = _poly_rates(t, c)
    has = np.ones(t.size, bool)
    has[10:13] = False
    has[14:20] = False  # row 13 alone between the gaps
    got = bridge_rates(t, has, np.where(has[:, None], truth, np.nan))
    np.testing.assert_allclose(got, truth[~has], atol=1e-10)


def test_a_long_gap_keeps_the_straight_line_and_the_edges_hold() -> None:
    """Past CUBIC_MAX_GAP_S the bridge is np.interp's line; rows outside the sampled span take the nearest
    sample; with one sample, every row takes it."""
    t = np.arange(150) / RATE_HZ
    truth = _poly_rates(t, np.array([[0.1, 0.2, 0.3], [1.0, -2.0, 0.5], [3.0, 1.0, -2.0], [-5.0, 2.0, 4.0]]))
    has = np.ones(t.size, bool)
    has[20 : 20 + int(CUBIC_MAX_GAP_S * RATE_HZ) + 1] = False  # bracketing samples 0.52 s apart
    has[:3] = False
    has[-2:] = False
    gyr = np.where(has[:, None], truth, np.nan)
    got = bridge_rates(t, has, gyr)
    np.testing.assert_allclose(got, _linear(t, has, gyr), atol=1e-12)
    assert not np.allclose(got[3:-2], truth[~has][3:-2], atol=1e-3)  # the line is not the polynomial
    lone = np.zeros(t.size, bool)
    lone[7] = True
    np.testing.assert_array_equal(bridge_rates(t, lone, gyr), np.repeat(gyr[7:8], t.size - 1, axis=0))
    # no missing row and regular steps: the input itself
    assert interval_rates(t, np.ones(t.size, bool), truth, 1.0 / RATE_HZ) is truth


def test_the_heading_after_a_dropout_in_a_fast_swing_matches_the_closed_form() -> None:
    """A yaw swing phi(t) = A (1 - cos 2 pi f (t - 2)) after 2 s still (A = 0.8 rad, f = 1 Hz: 5 rad/s at its peak),
    6-axis, noiseless. Yaw is invisible to the accelerometer, so the heading error after a 0.1 s dropout at the
    rate's peak is the bridge's integral error alone, and stays: the line's is 2/3 * 0.30 rad/s * 0.11 s = 1.2 deg,
    the cubic's a few thousandths."""
    a_rad, f_hz = 0.8, 1.0
    t = np.arange(int(5.0 * RATE_HZ)) / RATE_HZ
    phi = np.where(t > 2.0, a_rad * (1.0 - np.cos(2.0 * np.pi * f_hz * (t - 2.0))), 0.0)
    truth = Rotation.from_rotvec(np.outer(phi, [0.0, 0.0, 1.0]))
    gyr = np.zeros((t.size, 3))
    gyr[1:, 2] = np.diff(phi) * RATE_HZ  # the mean rate over each sample interval, as the MTw outputs
    acc = np.tile([0.0, 0.0, 9.81], (t.size, 1))
    gap = (t > 2.20) & (t < 2.305)  # around the rate's peak at 2.25 s
    valid = ~gap
    gyr_in = np.where(valid[:, None], gyr, np.nan)
    so = fuse_sensor(t, valid, acc, gyr_in, None, FusionParams(mode="6axis"))
    after = t > 2.4
    err = error_deg(so.world_from_sensor_quat_wxyz, truth)
    line = np.zeros_like(gyr)
    line[gap] = _linear(t, valid, gyr)
    line_err_deg = math.degrees(abs(np.sum(line[gap, 2] - gyr[gap, 2]) / RATE_HZ))
    assert line_err_deg > 0.8  # what the linear bridge left after the gap (before this module)
    assert err[after].max() < 0.05 * line_err_deg
