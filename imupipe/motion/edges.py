"""Edges of movements in sampled signals: level crossings, sign changes of a rate and the onset of a movement.

Pure functions on (N,) arrays and sample indices; times are interpolated linearly between samples.
"""

from __future__ import annotations

import numpy as np

from imupipe.motion.activity import REST


def interp_time(t: np.ndarray, x: np.ndarray, i: int, level: float) -> float:
    """Time [s] at which x crosses ``level`` between sample i and the last finite sample before it (linear, across
    a NaN gap); t[i] when x[i] is not finite or nothing finite precedes it."""
    if i <= 0 or not np.isfinite(x[i]):
        return float(t[i])
    before = np.flatnonzero(np.isfinite(x[:i]))
    if not before.size or x[i] == x[before[-1]]:
        return float(t[i])
    j = int(before[-1])
    f = float(np.clip((level - x[j]) / (x[i] - x[j]), 0.0, 1.0))
    return float(t[j] + f * (t[i] - t[j]))


def crossing(t: np.ndarray, x: np.ndarray, a: int, b: int, level: float, upward: bool) -> tuple[int, float]:
    """First sample i in [a, b] with x above (``upward``) or at/below ``level``, and the interpolated time; (-1,
    NaN) when there is none."""
    seg = x[a : b + 1]
    past = seg > level if upward else seg <= level
    past &= np.isfinite(seg)
    idx = np.flatnonzero(past)
    if not idx.size:
        return -1, float("nan")
    i = a + int(idx[0])
    return i, interp_time(t, x, i, level)


def onset_before(
    u: np.ndarray, labels: np.ndarray, *, floor: int, anchor: int, threshold: float, noise: float, reach: int
) -> int:
    """The start of the movement under way at sample ``anchor`` in ``u`` (a speed >= 0).

    Going back from the anchor: over at most ``reach`` samples at or below ``threshold`` (an anchor at a turning
    point, where the speed vanishes), then up to the movement's peak (while ``u`` does not fall by more than
    ``noise`` below its highest value so far), then down while ``u`` stays above ``threshold`` and keeps falling
    (within ``noise`` of its lowest value so far), never into a rest or before ``floor``. NaN samples are passed
    over. The anchor itself when no movement is under way within ``reach``.
    """
    if not np.isfinite(u[floor : anchor + 1]).any():
        return floor
    i = anchor
    while i > floor and anchor - i < reach and not (np.isfinite(u[i]) and u[i] > threshold):
        i -= 1
    if not (np.isfinite(u[i]) and u[i] > threshold):
        return anchor
    highest = float(u[i])
    climbing = True
    lowest = np.inf
    while i - 1 >= floor and labels[i - 1] != REST:
        v = u[i - 1]
        if np.isfinite(v):
            if climbing and v < highest - noise:
                climbing, lowest = False, highest
            if climbing:
                highest = max(highest, float(v))
            elif v <= threshold or v > lowest + noise:
                break
            else:
                lowest = min(lowest, float(v))
        i -= 1
    return i


def _sign_changes(r: np.ndarray, a: int, b: int, upward: bool) -> np.ndarray:
    """Samples i in (a, b] where r, over its finite samples (NaN gaps bridged), goes from < 0 to >= 0
    (``upward``) or from > 0 to <= 0."""
    idx = a + np.flatnonzero(np.isfinite(r[a : b + 1]))
    if idx.size < 2:
        return np.zeros(0, dtype=int)
    v = r[idx]
    hit = (v[:-1] < 0) & (v[1:] >= 0) if upward else (v[:-1] > 0) & (v[1:] <= 0)
    return idx[1:][hit]


def zero_up(t: np.ndarray, r: np.ndarray, a: int, b: int) -> tuple[int, float]:
    """First sample i in (a, b] where r goes from < 0 to >= 0, and the interpolated time; (-1, NaN) if none."""
    hits = _sign_changes(r, a, b, upward=True)
    if not hits.size:
        return -1, float("nan")
    return int(hits[0]), interp_time(t, r, int(hits[0]), 0.0)


def zero_up_last(t: np.ndarray, r: np.ndarray, a: int, b: int) -> tuple[int, float]:
    """Last sample i in (a, b] where r goes from < 0 to >= 0, and the interpolated time; (-1, NaN) if none."""
    hits = _sign_changes(r, a, b, upward=True)
    if not hits.size:
        return -1, float("nan")
    return int(hits[-1]), interp_time(t, r, int(hits[-1]), 0.0)


def zero_down_last(r: np.ndarray, a: int, b: int) -> int:
    """Last sample i in (a, b] where r goes from > 0 to <= 0 (a maximum of its integral); -1 if none."""
    hits = _sign_changes(r, a, b, upward=False)
    return int(hits[-1]) if hits.size else -1


def zero_down_first(r: np.ndarray, a: int, b: int) -> int:
    """First sample i in (a, b] where r goes from > 0 to <= 0 (a maximum of its integral); -1 if none."""
    hits = _sign_changes(r, a, b, upward=False)
    return int(hits[0]) if hits.size else -1
