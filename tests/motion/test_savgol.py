"""The quadratic Savitzky-Golay derivative of the posture module against scipy.signal.savgol_filter."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import savgol_filter

from imupipe.motion.posture import _savgol_quadratic_derivative


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 30), st.integers(0, 200), st.floats(0.001, 0.1), st.integers(0, 2**31 - 1))
def test_matches_scipy_savgol_filter_interp_mode(half: int, extra: int, dt: float, seed: int) -> None:
    window = 2 * half + 1
    x = np.cumsum(np.random.default_rng(seed).standard_normal(window + extra))
    ours = _savgol_quadratic_derivative(x, window, dt)
    ref = savgol_filter(x, window, 2, deriv=1, delta=dt)
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-10 * np.max(np.abs(ref)))


def test_exact_on_a_quadratic() -> None:
    t = np.arange(100) * 0.01
    x = 3.0 - 2.0 * t + 5.0 * t**2
    np.testing.assert_allclose(_savgol_quadratic_derivative(x, 21, 0.01), -2.0 + 10.0 * t, atol=1e-9)
