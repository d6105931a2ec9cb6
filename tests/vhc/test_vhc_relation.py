"""The VHC's input error on the fit's footing (imupipe.vhc.relation) against closed forms.

A fit is given the pairs (theta_meas, q_meas). With the generator's error alone (q exact), the old input figure
RMS(q_meas - q_true) is zero while the fit, faithful to its pairs, misses the truth by R'(theta) e_theta: the old
excess shows that slope term, the relation measure RMS(q_meas - R(theta_meas)) carries it and the new excess is
~0. With the coordinate's error alone (theta exact) the two input figures agree.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imupipe.vhc.fit import fit_constraints
from imupipe.vhc.relation import relation_miss_rms, true_relation

# A known cubic relation q = R(theta) over a thigh-like range [rad] and its slope.
COEF = (0.3, -0.8, 0.5, 0.35)  # powers of theta, low to high


def relation(theta: np.ndarray) -> np.ndarray:
    return np.polynomial.polynomial.polyval(theta, COEF)


def slope(theta: np.ndarray) -> np.ndarray:
    return np.polynomial.polynomial.polyval(theta, np.polynomial.polynomial.polyder(COEF))


def motion(n: int = 400) -> np.ndarray:
    """A minimum-jerk rise of theta from -1.5 to 0 rad (monotone, slow at both ends)."""
    s = np.linspace(0.0, 1.0, n)
    return -1.5 + 1.5 * (10 * s**3 - 15 * s**4 + 6 * s**5)


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2)))


def excesses(theta_true: np.ndarray, q_true: np.ndarray, theta_meas: np.ndarray, q_meas: np.ndarray):
    """(old excess, new excess, relation input) [rad] of a cubic fit on the measured pairs."""
    fit = fit_constraints("sit_to_stand", theta_meas, {"q": q_meas}, "theta", 3).functions["q"]
    vhc_err = rms(fit(theta_true) - q_true)
    miss, _ = relation_miss_rms(true_relation(theta_true, q_true), theta_meas, q_meas)
    return vhc_err - rms(q_meas - q_true), vhc_err - miss, miss


def test_generator_error_alone_old_metric_shows_the_slope_term_the_new_one_zero():
    theta = motion()
    q = relation(theta)
    e_theta = np.deg2rad(1.0) + np.deg2rad(0.5) * np.sin(
        np.linspace(0, np.pi, theta.size)
    )  # smooth, no noise
    theta_meas = theta + e_theta
    old, new, miss = excesses(theta, q, theta_meas, q)
    # inside the true range (the relation is unknown beyond it), the slope term R'(theta) e_theta
    inside = theta_meas <= theta.max()
    slope_term = rms(slope(theta[inside]) * e_theta[inside])
    assert old == pytest.approx(slope_term, rel=0.1)
    assert miss == pytest.approx(slope_term, rel=0.1)
    assert abs(new) < 0.1 * old


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.05, 1.0))
def test_coordinate_error_alone_both_input_figures_agree(seed, noise_deg):
    """Theta exact: q_meas - R(theta_meas) is q_meas - q_true sample by sample (the relation is dense)."""
    theta = motion()
    q = relation(theta)
    e_q = np.deg2rad(noise_deg) * np.random.default_rng(seed).standard_normal(theta.size)
    miss, n = relation_miss_rms(true_relation(theta, q), theta, q + e_q)
    assert n == theta.size
    assert miss == pytest.approx(rms(e_q), rel=1e-6, abs=1e-9)


def test_falling_theta_and_small_reversals_keep_a_single_valued_relation():
    theta = motion()[::-1].copy()  # a sit-down: theta falls
    theta[200:205] += np.deg2rad(0.2) * np.array([0.0, 1.0, 2.0, 1.0, 0.0])  # a small reversal
    q = relation(theta)
    rel = true_relation(theta, q)
    assert np.all(np.diff(rel.theta_rad) > 0)
    grid = np.linspace(theta.min(), theta.max(), 97)
    assert np.max(np.abs(rel(grid) - relation(grid))) < 1e-4


def test_outside_the_true_range_and_nan_are_left_out():
    theta = motion()
    rel = true_relation(theta, relation(theta))
    vals = rel(np.array([theta.min() - 0.1, np.nan, -0.7, theta.max() + 0.1]))
    assert np.isnan(vals[[0, 1, 3]]).all() and np.isfinite(vals[2])
    miss, n = relation_miss_rms(rel, np.array([5.0, 6.0]), np.array([0.0, 0.0]))
    assert n == 0 and np.isnan(miss)


@pytest.mark.parametrize(
    ("theta", "q"),
    [(np.array([0.1]), np.array([0.0])), (np.full(5, 0.3), np.zeros(5)), (np.full(3, np.nan), np.zeros(3))],
)
def test_a_relation_needs_two_samples_and_a_moving_generator(theta, q):
    with pytest.raises(ValueError, match="true relation: .* theta range"):
        true_relation(theta, q)
