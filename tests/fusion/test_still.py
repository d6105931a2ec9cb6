"""The shared still test (imupipe.fusion.still) against direct computations."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from imupipe.fusion.still import gravity_direction_rate, moving_average, runs_of_true, still_samples


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.one_of(st.floats(-1e3, 1e3), st.just(float("nan"))), min_size=1, max_size=40),
    st.integers(1, 9),
)
def test_moving_average_is_the_mean_of_the_finite_samples_of_each_centred_window(
    values: list[float], width: int
) -> None:
    x = np.array(values)
    out = moving_average(x, width)
    n = x.size
    for k in range(n):
        lo = k - width // 2  # numpy's "same" convolution: samples k - width // 2 .. that + width - 1
        hi = lo + width
        window = x[max(lo, 0) : min(hi, n)]
        finite = window[np.isfinite(window)]
        if finite.size:
            assert np.isclose(out[k], finite.mean())
        else:
            assert np.isnan(out[k])


def test_runs_of_true() -> None:
    mask = np.array([1, 1, 0, 1, 0, 0, 1, 1, 1], bool)
    assert runs_of_true(mask) == [(0, 2), (3, 4), (6, 9)]
    assert runs_of_true(mask, 2) == [(0, 2), (6, 9)]
    assert runs_of_true(np.zeros(4, bool)) == []


def test_gravity_direction_rate_is_the_tilt_rate_at_rest_and_ignores_turns_about_gravity() -> None:
    rate_hz, omega = (
        100.0,
        0.7,
    )  # tilting at 0.7 rad/s about a horizontal axis, then turning about the vertical
    t = np.arange(200) / rate_hz
    tilt = Rotation.from_rotvec(np.outer(np.minimum(t, 1.0) * omega, [1.0, 0.0, 0.0]))
    turn = Rotation.from_rotvec(np.outer(np.maximum(t - 1.0, 0.0) * 2.0, [0.0, 0.0, 1.0]))
    world_from_sensor = turn * tilt
    acc = world_from_sensor.inv().apply([0.0, 0.0, 9.81])
    rate = gravity_direction_rate(acc, 1.0 / rate_hz, half_width=3)
    assert np.allclose(rate[5:95], omega, rtol=1e-3)
    assert np.all(rate[105:] < 1e-9)
    assert np.isnan(gravity_direction_rate(np.full((5, 3), np.nan), 0.01)).all()


def test_still_samples_needs_every_signal_still() -> None:
    n = 100
    quiet, moving = np.full(n, 0.01), np.where(np.arange(n) < 50, 0.01, 1.0)
    g = np.full(n, 9.81)
    mask = still_samples(
        100.0, {"a": quiet, "b": moving}, {"a": g}, smoothing_s=0.05, rate_max_rad_s=0.15, acc_tol_mps2=0.5
    )
    assert mask[:45].all() and not mask[55:].any()
    off_g = still_samples(
        100.0, {"a": quiet}, {"a": g * 1.1}, smoothing_s=0.05, rate_max_rad_s=0.15, acc_tol_mps2=0.5
    )
    assert not off_g.any()


def _convolved_average(x: np.ndarray, width: int) -> np.ndarray:
    """The moving average with both sums convolved (the finite count too): the formulation it replaced."""
    fin = np.isfinite(x)
    if width <= 1:
        return np.where(fin, x, np.nan)
    kernel, first = np.ones(width), (width - 1) // 2
    total = np.convolve(np.where(fin, x, 0.0), kernel, mode="full")[first : first + x.size]
    count = np.convolve(fin.astype(float), kernel, mode="full")[first : first + x.size]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1.0), np.nan)


def _gathered_direction_rate(f: np.ndarray, dt_s: float, h: int) -> np.ndarray:
    """gravity_direction_rate with both ends of every chord gathered by index: the formulation it replaced."""
    n = f.shape[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = f / np.linalg.norm(f, axis=1)[:, None]
    k = np.arange(n)
    lo, hi = np.maximum(k - h, 0), np.minimum(k + h, n - 1)
    chord = np.linalg.norm(unit[hi] - unit[lo], axis=1)
    with np.errstate(invalid="ignore"):
        return 2.0 * np.arcsin(np.clip(0.5 * chord, 0.0, 1.0)) / ((hi - lo) * dt_s)


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 120), width=st.integers(0, 150), h=st.integers(1, 70))
def test_running_counts_and_sliced_chords_give_the_same_bits(seed: int, n: int, width: int, h: int) -> None:
    """The finite count from a running sum and the chords from slices: bit for bit the convolved counts and the
    gathered chords, windows longer than the signal included."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=n)
    x[rng.random(n) < rng.random()] = np.nan
    assert np.array_equal(moving_average(x, width), _convolved_average(x, width), equal_nan=True)
    f = rng.normal([0.0, 0.0, 9.8], 3.0, (n, 3))
    f[rng.random(n) < 0.1] = np.nan
    if n >= 2:
        got = gravity_direction_rate(f, 0.01, h)
        assert np.array_equal(got, _gathered_direction_rate(f, 0.01, h), equal_nan=True)
