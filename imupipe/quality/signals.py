"""Checks of the raw signals: saturation (flat tops at a range) and the accelerometer norm at rest.

A saturated axis reads its range, exactly, for as long as the true signal exceeds it: a *flat top* is a run of at
least ``saturation_min_samples`` consecutive samples exactly at the axis's largest (or smallest) value. Natural
peaks of floating-point samples do not repeat their value; an axis that is constant altogether (dead or absent)
is not a flat top (the samples at its extreme must be fewer than half).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class FlatTop:
    """Saturation of one axis on one side.

    Attributes:
        axis: ``"x"``, ``"y"`` or ``"z"`` of the sensor frame.
        level: The value the axis is stuck at, signed, in the stream's unit ([rad/s] or [m/s^2]).
        samples: Samples in the flat tops.
        runs: Flat tops.
        first_s: Time of the first flat top [s].
        longest_s: Duration of the longest flat top [s].
    """

    axis: str
    level: float
    samples: int
    runs: int
    first_s: float
    longest_s: float


@njit(cache=True, nogil=True)
def _flat_top_runs(col, level, min_samples):  # type: ignore[no-untyped-def]
    """Runs of at least ``min_samples`` finite samples of ``col`` at ``level`` (within 1e-9 relative, 1e-12
    absolute): ``(samples at the level, samples in the runs, runs, first run's start, longest run)``."""
    tol = 1e-9 * abs(level) + 1e-12
    at_level, in_runs, runs, first, longest, run = 0, 0, 0, -1, 0, 0
    for k in range(col.shape[0] + 1):
        at = k < col.shape[0] and abs(col[k] - level) <= tol  # NaN: not at the level
        if at:
            at_level += 1
            run += 1
            continue
        if run > 0 and run >= min_samples:
            in_runs += run
            runs += 1
            longest = max(longest, run)
            if first < 0:
                first = k - run
        run = 0
    return at_level, in_runs, runs, first, longest


def flat_tops(
    time_s: np.ndarray, signal: np.ndarray, min_samples: int, *, dt_s: float | None = None
) -> list[FlatTop]:
    """Flat tops of each axis of a (N, 3) signal (NaN where missing), at its maximum and at its minimum.

    Args:
        time_s: (N,) sample times [s].
        signal: (N, 3) the stream in the sensor frame, any unit.
        min_samples: Shortest flat top [samples].
        dt_s: The median step of ``time_s`` [s], when the caller has it (None: computed).
    """
    t = np.asarray(time_s, dtype=float)
    x = np.asarray(signal, dtype=float)
    if dt_s is None:
        dt_s = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    out = []
    for i, axis in enumerate(AXES):
        col = np.ascontiguousarray(x[:, i])
        fin = np.isfinite(col)
        finite = int(fin.sum())
        if finite == 0 or finite < 2 * min_samples:  # an axis without a finite sample has no level
            continue
        for level in (float(np.max(col[fin])), float(np.min(col[fin]))):
            at_level, samples, runs, first, longest = _flat_top_runs(col, level, min_samples)
            if at_level * 2 >= finite:  # constant axis: nothing was clipped
                continue
            if runs:
                out.append(
                    FlatTop(
                        axis=axis,
                        level=level,
                        samples=int(samples),
                        runs=int(runs),
                        first_s=float(t[first]),
                        longest_s=float(longest * dt_s),
                    )
                )
    return out


def looks_like_g_units(rest_norm_mps2: float) -> bool:
    """True when a rest norm of about 1 (within 5 %) says the accelerometer's values are in g, not m/s^2."""
    return bool(np.isfinite(rest_norm_mps2) and abs(rest_norm_mps2 - 1.0) <= 0.05)
