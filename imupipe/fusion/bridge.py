"""The gyro rate assumed across dropped packets: a cubic through the samples on both sides of a short gap.

A row without a sample (a dropped packet, an invalid reading) is bridged by prediction with an assumed rate. The
rate of a moving segment is curved across a gap: at the turn-round of a swing it peaks inside the gap, and a
straight line between the gap's end samples cuts that peak off, so the orientation after the gap misses the
area between the two (up to 1.4 deg over one burst of a fast arm swing in the synthetic 5xSTS with arms
forward, seed 107). Rows of a gap get the cubic through the two samples on each side of it (Lagrange interpolation in
time, exact for a rate that is a cubic polynomial of time), which follows that curvature; with one sample on a
side (another gap one sample away, the recording's edge) the quadratic through the three samples there are, and
the straight line when neither side has two.

The cubic extrapolates the rate's slope at both ends into the gap, which holds while the gap is short against the
time over which a movement's angular acceleration changes. Against the measured rates of the same synthetic
trials without drops (5xSTS with arms forward and 30-s chair stand, seeds 101-108, bursts of 8 and 20 samples
mean), the cubic's angle error over a gap is smaller than the line's on average in every gap-length class up to
0.5 s (0.10-0.18 -> 0.03-0.05 deg at 0.05-0.1 s, 1.1-2.9 -> 0.2-0.4 deg at 0.2-0.3 s, 3.5-9 -> 0.4-2.4 deg at
0.3-0.5 s) and not consistently better past 0.5 s (5-30 deg for either: neither knows the motion): gaps longer
than :data:`CUBIC_MAX_GAP_S` keep the straight line. The error the filter assumes for any bridged rate stays
``FusionParams.gap_rate_std_rad_s`` (a smaller one for the cubic's gaps brings every issue-12 trial to its
no-drops angles, but costs the standard trial: benchmarks/ANGLE_BUDGET.md).
"""

from __future__ import annotations

import numpy as np

#: Longest gap bridged with the cubic [s], measured between the samples that bracket it (module docstring).
CUBIC_MAX_GAP_S = 0.5


def interval_rates(
    time_s: np.ndarray, has_sample: np.ndarray, gyr: np.ndarray, dt_nominal_s: float
) -> np.ndarray:
    """The rate used for the step into each row [rad/s] (N, 3).

    A sample's rate stands for the interval ending at it (the MTw outputs the mean rate over the sample interval).
    Rows without a sample get :func:`bridge_rates`; a step longer than 1.5 nominal steps (rows removed altogether)
    uses the mean of the rates at its two ends.

    Args:
        time_s: (N,) strictly increasing row times [s].
        has_sample: (N,) True where the row holds a finite gyro sample (at least one row).
        gyr: (N, 3) angular rate in the sensor frame [rad/s]; read only where ``has_sample``.
        dt_nominal_s: Nominal sample interval [s].

    Returns:
        (N, 3) rates [rad/s]: ``gyr`` itself when no row is missing and no step is long.
    """
    missing = ~has_sample
    long_step = np.flatnonzero(np.diff(time_s) > 1.5 * dt_nominal_s) + 1
    if not missing.any() and not long_step.size:
        return gyr
    out = np.where(has_sample[:, None], gyr, 0.0)
    if missing.any():
        out[missing] = bridge_rates(time_s, has_sample, gyr)
    if long_step.size:
        out[long_step] = 0.5 * (out[long_step] + out[long_step - 1])
    return out


def bridge_rates(time_s: np.ndarray, has_sample: np.ndarray, gyr: np.ndarray) -> np.ndarray:
    """The assumed rate [rad/s] at each row without a sample (M, 3), in row order (module docstring).

    Inside the sampled span a gap's rows get the Lagrange polynomial through the nodes: the last sample before the
    gap and the first after it, each with its neighbour when that is a sample too (cubic through four, quadratic
    through three, line through two), and the line alone when the bracketing samples are more than
    :data:`CUBIC_MAX_GAP_S` apart. Rows before the first sample or after the last take the nearest sample's rate.

    Args:
        time_s: (N,) strictly increasing row times [s].
        has_sample: (N,) True where the row holds a finite gyro sample (at least one row).
        gyr: (N, 3) angular rate [rad/s]; read only where ``has_sample``.
    """
    samples = np.flatnonzero(has_sample)
    rows = np.flatnonzero(~has_sample)
    if samples.size < 2:
        return np.repeat(gyr[samples[:1]], rows.size, axis=0)
    n = has_sample.size
    after = np.searchsorted(samples, rows)  # position in ``samples`` of the first sample after each row
    k = np.clip(after, 1, samples.size - 1)
    left, right = samples[k - 1], samples[k]
    short = time_s[right] - time_s[left] <= CUBIC_MAX_GAP_S
    outer_left, outer_right = np.maximum(left - 1, 0), np.minimum(right + 1, n - 1)
    nodes = np.stack([outer_left, left, right, outer_right], axis=1)  # (M, 4) row indices
    used = np.stack(
        [
            short & (left >= 1) & has_sample[outer_left],
            np.ones_like(short),
            np.ones_like(short),
            short & (right <= n - 2) & has_sample[outer_right],
        ],
        axis=1,
    )
    t_nodes = time_s[nodes]
    t = time_s[rows]
    weights = used.astype(float)
    for j in range(4):
        for m in range(4):
            if m == j:
                continue
            both = used[:, j] & used[:, m]
            denom = np.where(both, t_nodes[:, j] - t_nodes[:, m], 1.0)
            weights[:, j] *= np.where(both, (t - t_nodes[:, m]) / denom, 1.0)
    values = np.where(used[:, :, None], gyr[nodes], 0.0)  # an unused node may be NaN
    out = np.einsum("mj,mjc->mc", weights, values)
    before, beyond = after == 0, after == samples.size
    out[before] = gyr[samples[0]]
    out[beyond] = gyr[samples[-1]]
    return out
