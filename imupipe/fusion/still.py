"""Still samples and still runs of a recording: the one still test, shared by the static-pose detection of the
angles stage (:mod:`imupipe.kinematics.static`) and the data-quality checks (:mod:`imupipe.quality`).

A sample is *still* when, for every signal given, the centred moving average (over ``smoothing_s``) of an angular
rate norm is below ``rate_max_rad_s`` and that of the specific force's deviation from g is below
``acc_tol_mps2``. Which rate is compared is the caller's choice: the raw gyro norm, the tilt rate of fused
orientations, or the rate at which the measured gravity direction turns in the sensor frame
(:func:`gravity_direction_rate`, blind to the gyro, so a gyro in the wrong unit or with a reversed axis cannot
hide its own stillness).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from imupipe.conventions import GRAVITY_MPS2


def moving_average(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average of (N,) over the finite samples of each window (NaN where a window has none).

    Args:
        x: (N,) signal, any unit; NaN where missing.
        width: Window length [samples]; 1 or less returns ``x`` (NaN where not finite).
    """
    x = np.asarray(x, dtype=float)
    fin = np.isfinite(x)
    if width <= 1:
        return np.where(fin, x, np.nan)
    kernel = np.ones(width)
    # numpy's "same" mode, also for a signal shorter than the window (where "same" returns width samples)
    first = (width - 1) // 2
    total = np.convolve(np.where(fin, x, 0.0), kernel, mode="full")[first : first + x.size]
    # the finite samples of each window from their running count: integers, the convolution's counts exactly
    cum = np.concatenate([[0], np.cumsum(fin)])
    k = np.arange(first, first + x.size)
    count = (cum[np.minimum(k + 1, x.size)] - cum[np.maximum(k - width + 1, 0)]).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1.0), np.nan)


def still_samples(
    rate_hz: float,
    rate_norm_by_sensor: Mapping[str, np.ndarray],
    acc_norm_by_sensor: Mapping[str, np.ndarray] | None,
    *,
    smoothing_s: float,
    rate_max_rad_s: float,
    acc_tol_mps2: float,
    gravity_mps2: float = GRAVITY_MPS2,
) -> np.ndarray:
    """(N,) True where every signal is still (see the module docstring); NaN counts as not still.

    Args:
        rate_hz: Sample rate [Hz].
        rate_norm_by_sensor: Name -> (N,) angular rate norm [rad/s] (NaN where missing).
        acc_norm_by_sensor: Name -> (N,) specific force norm [m/s^2], or None (no accelerometer test).
        smoothing_s: Moving-average width [s].
        rate_max_rad_s: Still below this smoothed rate [rad/s].
        acc_tol_mps2: Still when the smoothed | |acc| - g | is below this [m/s^2].
        gravity_mps2: The g the specific force norm is compared with [m/s^2].
    """
    width = smoothing_width(smoothing_s, rate_hz)
    masks = [rate_still(norm, width, rate_max_rad_s) for norm in rate_norm_by_sensor.values()]
    masks += [
        acc_still(norm, width, acc_tol_mps2, gravity_mps2) for norm in (acc_norm_by_sensor or {}).values()
    ]
    return np.logical_and.reduce(masks)


def smoothing_width(smoothing_s: float, rate_hz: float) -> int:
    """The still test's moving-average width [samples] for ``smoothing_s`` [s] at ``rate_hz`` [Hz] (at least 1)."""
    return max(1, int(round(smoothing_s * rate_hz)))


def rate_still(rate_norm: np.ndarray, width: int, rate_max_rad_s: float) -> np.ndarray:
    """(N,) the still test's rate half: the ``width``-sample moving average of ``rate_norm`` [rad/s] below
    ``rate_max_rad_s`` (NaN: not still)."""
    return moving_average(np.asarray(rate_norm, dtype=float), width) < rate_max_rad_s


def acc_still(acc_norm: np.ndarray, width: int, acc_tol: float, gravity: float) -> np.ndarray:
    """(N,) the still test's accelerometer half: the ``width``-sample moving average of ``| acc_norm - gravity |``
    below ``acc_tol`` (any unit, the same for the three; NaN: not still)."""
    return moving_average(np.abs(np.asarray(acc_norm, dtype=float) - gravity), width) < acc_tol


def mask_of_runs(n: int, runs: Sequence[tuple[int, int]] | np.ndarray) -> np.ndarray:
    """(n,) True on the rows of the ``(start, stop)`` runs (stop exclusive): the inverse of :func:`runs_of_true`."""
    mask = np.zeros(n, dtype=bool)
    for a, b in runs:
        mask[a:b] = True
    return mask


def runs_of_true(mask: np.ndarray, min_samples: int = 1) -> list[tuple[int, int]]:
    """The runs of True in a (N,) bool mask as ``(start, stop)`` indices (stop exclusive), of at least
    ``min_samples`` samples, in order."""
    edges = np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)
    return [(int(a), int(b)) for a, b in zip(starts, stops, strict=True) if b - a >= min_samples]


def gravity_direction_rate(acc_in_sensor_mps2: np.ndarray, dt_s: float, half_width: int = 1) -> np.ndarray:
    """(N,) rate at which the measured specific-force direction turns in the sensor frame [rad/s].

    The angle between the unit specific forces ``half_width`` samples before and after each sample, over the
    time between them (the ends use the samples available). At rest the specific force is gravity, so the rate is
    the sensor's tilt rate; in motion the body's acceleration makes it large. The gyro is not used. NaN where
    either end is not finite.

    Args:
        acc_in_sensor_mps2: (N, 3) specific force in the sensor frame [m/s^2].
        dt_s: Nominal sample interval [s].
        half_width: Samples on each side [-], at least 1.
    """
    f = np.asarray(acc_in_sensor_mps2, dtype=float)
    n = f.shape[0]
    if n < 2:
        return np.full(n, np.nan)
    norm = np.linalg.norm(f, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = f / norm[:, None]
    h = max(1, int(half_width))
    k = np.arange(n)
    lo = np.maximum(k - h, 0)
    hi = np.minimum(k + h, n - 1)
    diff = np.empty_like(unit)
    if n > 2 * h:  # rows whose both ends are inside: slices, no gather
        diff[h : n - h] = unit[2 * h :] - unit[: n - 2 * h]
    ends = np.r_[0 : min(h, n), max(min(h, n), n - h) : n]
    diff[ends] = unit[hi[ends]] - unit[lo[ends]]
    chord = np.linalg.norm(diff, axis=1)
    with np.errstate(invalid="ignore"):
        angle = 2.0 * np.arcsin(np.clip(0.5 * chord, 0.0, 1.0))
    return angle / ((hi - lo) * dt_s)
