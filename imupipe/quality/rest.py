"""Each sensor's still windows from its accelerometer alone, and the specific-force norm at rest.

The still test is that of :func:`imupipe.fusion.still.still_samples` (its halves ``rate_still``, ``acc_still``)
on the rate at which the measured gravity direction turns in the sensor frame
(:func:`~imupipe.fusion.still.gravity_direction_rate`) and on the specific-force norm relative to the sensor's
own rest norm: neither uses the gyro (whose unit or axes are what the checks question)
nor g (a mis-scaled accelerometer keeps its still windows, and its rest norm is what is measured). The rest norm
is found in two passes: the median norm over the direction-still samples, then over the samples that are also
within ``still_acc_tol`` of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imupipe.fusion.still import (
    acc_still,
    gravity_direction_rate,
    mask_of_runs,
    rate_still,
    runs_of_true,
    smoothing_width,
)
from imupipe.quality.params import QualityParams


@dataclass(frozen=True)
class RestWindows:
    """One sensor's still windows.

    Attributes:
        runs: Still windows as ``(start, stop)`` row indices (stop exclusive), in time order, each at least
            ``still_min_duration_s`` long.
        rest_norm_mps2: Median specific-force norm over the still samples [m/s^2] (NaN: no still sample).
        still_samples: Samples in the windows.
    """

    runs: tuple[tuple[int, int], ...]
    rest_norm_mps2: float
    still_samples: int


def rest_windows(
    rate_hz: float, acc_in_sensor_mps2: np.ndarray, valid: np.ndarray, params: QualityParams
) -> RestWindows:
    """The still windows of one sensor and its specific-force norm at rest (see the module docstring).

    Args:
        rate_hz: Sample rate [Hz].
        acc_in_sensor_mps2: (N, 3) specific force in the sensor frame [m/s^2], NaN where missing.
        valid: (N,) True where the row holds a sample.
        params: ``still_*`` thresholds.
    """
    acc = np.where(
        np.asarray(valid, dtype=bool)[:, None], np.asarray(acc_in_sensor_mps2, dtype=float), np.nan
    )
    norm = np.linalg.norm(acc, axis=1)
    half_width = max(1, int(round(0.5 * params.still_smoothing_s * rate_hz)))
    rate = gravity_direction_rate(acc, 1.0 / rate_hz, half_width)
    # still_samples' test, its two halves each once: the direction's rate, then the norm relative to the rough
    # rest norm (which the rate half's windows give)
    width = smoothing_width(params.still_smoothing_s, rate_hz)
    slow = rate_still(rate, width, params.still_rate_max_rad_s) & np.isfinite(norm)
    if not slow.any():
        return RestWindows((), float("nan"), 0)
    rough = float(np.median(norm[slow]))
    if not rough > 0:
        return RestWindows((), float("nan"), 0)
    still = slow & acc_still(norm / rough, width, params.still_acc_tol, 1.0)
    need = max(2, int(np.ceil(params.still_min_duration_s * rate_hz)))
    runs = tuple(runs_of_true(still, need))
    rows = norm[mask_of_runs(norm.size, runs)]
    rest = float(np.median(rows)) if rows.size else float("nan")
    return RestWindows(runs, rest, int(rows.size))
