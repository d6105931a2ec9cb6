"""The numba kernels of the quality checks against the plain numpy definitions they replace: the mean gravity
direction of an anchor window, the longest run of rows without a sample in a movement (times the movement's median
step), the gyro's path along a movement, and the flat tops of a signal."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from imupipe.fusion.still import runs_of_true
from imupipe.quality.gravity import MAX_GAP_S, _gaps_too_long, _unit_means, _window_means, _window_sums
from imupipe.quality.signals import AXES, flat_tops


def _reference_mean(rows: np.ndarray) -> np.ndarray:
    return rows[np.isfinite(rows).all(axis=1)].mean(axis=0)


def _reference_gap_too_long(has: np.ndarray, time_s: np.ndarray, a: int, b: int) -> bool:
    """The definition: longest run of missing rows in ``a..b`` times the median step of ``t[a..b]``."""
    missing = ~has[a : b + 1]
    if not missing.any():
        return False
    edges = np.diff(np.concatenate([[0], missing.astype(np.int8), [0]]))
    longest = np.max(np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1))
    dt = float(np.median(np.diff(time_s[a : b + 1]))) if b > a else 0.0
    return float(longest) * dt > MAX_GAP_S


def _windows(rng: np.random.Generator, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    lo = rng.integers(0, n - 1, m)
    hi = np.minimum(n, lo + 1 + rng.integers(0, 60, m))
    return lo.astype(np.int64), hi.astype(np.int64)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), nan_fraction=st.sampled_from([0.0, 0.1, 0.9]))
def test_window_means_are_numpys_mean_of_the_finite_rows_bit_for_bit(seed: int, nan_fraction: float) -> None:
    rng = np.random.default_rng(seed)
    acc = rng.normal([0.3, -0.2, 9.8], 2.0, (400, 3))
    acc[rng.random(acc.shape) < nan_fraction / 3] = np.nan
    lo, hi = _windows(rng, acc.shape[0], 30)
    out = np.empty((lo.size, 3))
    _window_means(acc, lo, hi, out)
    unit = _unit_means(acc, lo, hi)
    for m in range(lo.size):
        rows = acc[lo[m] : hi[m]]
        if not np.isfinite(rows).all(axis=1).any():
            assert np.isnan(out[m]).all() and np.isnan(unit[m]).all()
            continue
        ref = _reference_mean(rows)
        assert np.array_equal(out[m], ref)
        np.testing.assert_allclose(unit[m], ref / np.linalg.norm(ref), rtol=0, atol=4e-16)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    jitter=st.sampled_from([0.0, 1e-4, 3e-3]),
    hole_rows=st.sampled_from([0, 24, 25, 26, 40]),
)
def test_gaps_too_long_follow_the_definition(seed: int, jitter: float, hole_rows: int) -> None:
    """Regular and jittered time bases, random dropouts and one hole around MAX_GAP_S (25 rows at 100 Hz: the
    case the trial's step bounds cannot decide, computed from the movement's own median step)."""
    rng = np.random.default_rng(seed)
    n = 3000
    time_s = 12.3 + np.arange(n) / 100.0 + jitter * rng.random(n)
    has = rng.random(n) > 0.05
    if hole_rows:
        at = int(rng.integers(0, n - hole_rows))
        has[at : at + hole_rows] = False
    first = rng.integers(0, n - 2, 50).astype(np.int64)
    last = np.minimum(n - 1, first + 1 + rng.integers(0, 800, 50)).astype(np.int64)
    got = _gaps_too_long(has, time_s, first, last)
    want = [_reference_gap_too_long(has, time_s, int(a), int(b)) for a, b in zip(first, last, strict=True)]
    assert got.tolist() == want


def test_a_hole_of_exactly_max_gap_on_a_regular_base_is_decided_by_the_movements_step() -> None:
    n = 1000
    time_s = np.arange(n) / 100.0
    has = np.ones(n, bool)
    has[400:425] = False  # 25 rows: 25 x the step, on either side of 0.25 s by rounding
    first, last = np.array([300, 0], np.int64), np.array([600, 999], np.int64)
    want = [_reference_gap_too_long(has, time_s, int(a), int(b)) for a, b in zip(first, last, strict=True)]
    assert _gaps_too_long(has, time_s, first, last).tolist() == want
    assert not _gaps_too_long(np.ones(n, bool), time_s, first, last).any()


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_window_sums_are_the_sums_of_the_rows_after_first_to_last(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = rng.random(500)
    first = rng.integers(0, 498, 40).astype(np.int64)
    last = np.minimum(499, first + rng.integers(0, 100, 40)).astype(np.int64)
    out = np.empty(first.size)
    _window_sums(x, first, last, out)
    np.testing.assert_allclose(
        out, [x[a + 1 : b + 1].sum() for a, b in zip(first, last, strict=True)], rtol=1e-13
    )


def _reference_flat_tops(t: np.ndarray, x: np.ndarray, min_samples: int) -> list[tuple]:
    """Flat tops by boolean masks and :func:`runs_of_true`: the formulation the kernel replaced."""
    dt_s = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    out = []
    for i, axis in enumerate(AXES):
        col = x[:, i]
        fin = np.isfinite(col)
        if not fin.any() or fin.sum() < 2 * min_samples:
            continue
        for level in (float(np.max(col[fin])), float(np.min(col[fin]))):
            at = fin & (np.abs(col - level) <= 1e-9 * abs(level) + 1e-12)
            if at.sum() * 2 >= fin.sum():
                continue
            runs = runs_of_true(at, min_samples)
            if runs:
                longest = max(b - a for a, b in runs) * dt_s
                out.append(
                    (axis, level, sum(b - a for a, b in runs), len(runs), float(t[runs[0][0]]), longest)
                )
    return out


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 300),
    min_samples=st.integers(0, 6),
    clip=st.floats(0.3, 3.0),
    dead_axis=st.booleans(),
)
@example(seed=2647, n=2, min_samples=0, clip=1.0, dead_axis=False)  # an axis with no finite sample
def test_flat_tops_follow_the_mask_definition(
    seed: int, n: int, min_samples: int, clip: float, dead_axis: bool
) -> None:
    """Clipped noise (one side or both), NaN holes, a constant axis: the same flat tops as the boolean masks."""
    rng = np.random.default_rng(seed)
    x = np.clip(rng.normal(size=(n, 3)), -clip, clip if rng.random() < 0.7 else 10.0)
    x[rng.random((n, 3)) < 0.05] = np.nan
    if dead_axis:
        x[:, 1] = 1.0
    t = 3.0 + np.arange(n) / 100.0
    got = [(f.axis, f.level, f.samples, f.runs, f.first_s, f.longest_s) for f in flat_tops(t, x, min_samples)]
    assert got == _reference_flat_tops(t, x, min_samples)
