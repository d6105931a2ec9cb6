"""Measurement noise of the filter's accelerometer (tilt) and magnetometer (heading) updates, per sample.

Both disturbances are coloured, not white: the body's own acceleration keeps its direction for a fraction of a
movement, and a magnetic disturbance (a chair frame, a table leg) persists while the segment stays near it. A
Kalman filter (and its smoother) fed every sample of a disturbance that lasts ``tau`` seconds as if it were white
noise of variance ``sigma^2`` counts it ``2 tau / dt`` times over. The variance that carries the same information
per second as a first-order Gauss-Markov disturbance of variance ``sigma^2`` and correlation time ``tau`` sampled
every ``dt`` is

    sigma_eq^2 = sigma^2 (1 + phi) / (1 - phi) ~ sigma^2 * 2 tau / dt,      phi = exp(-dt / tau),

(the white-noise equivalent of its spectral density at low frequency, which is what an estimate averaging over
many samples sees). This module gives each sample that variance.

Accelerometer: the body-acceleration variance at a sample is estimated from the data, as the centred moving mean
(over ``acc_motion_window_s``) of ``(|a| - g)^2``. The window makes the weight of a sample a smooth function of
time, the same for every sample of a movement. An instantaneous weight (or gate) on ``| |a| - g |`` is not: in a
chair rise the samples whose norm happens to be near g are those where the trunk accelerates horizontally, so
keeping or favouring them biases the tilt by the mean of that acceleration, up to 10 deg at the sternum in a
30-s chair-stand test. The gate, too, is on a window: a sample is not used where the moving *mean* of
``|a| - g`` is off by more than ``acc_gate_mps2`` (a wrong scale or unit, an accelerometer off g at rest, a
sustained acceleration no chair rise has); the vertical acceleration of a movement averages out over the window,
since the body's vertical velocity starts and ends near zero.

Magnetometer: the heading error's correlation time ``mag_correlation_s`` turns its std into the same equivalent
variance, so a disturbed field cannot pull the gyro bias (and through it, later, the tilt) with the weight of
hundreds of independent samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imupipe.fusion.params import STANDARD_GRAVITY_MPS2, FusionParams


@dataclass(frozen=True)
class TiltNoise:
    """Per-row variance of the tilt measurement and the rows the gate removes (N rows).

    Attributes:
        var_mps2_sq: (N,) variance of each horizontal component of the tilt measurement used by the filter
            [m^2/s^4]: sensor noise plus ``acc_motion_std_mps2^2`` plus the window's body-acceleration variance
            times ``2 tau / dt`` (module docstring).
        white_var_mps2_sq: (N,) the same without the correlation factor (the sample's own noise level): the
            variance the normalised innovation statistics are computed with, so that they keep their meaning
            (about 1 per degree of freedom when the noise model holds).
        gated: (N,) True where the window's mean ``|a| - g`` is off by more than ``acc_gate_mps2``.
    """

    var_mps2_sq: np.ndarray
    white_var_mps2_sq: np.ndarray
    gated: np.ndarray


def correlation_factor(correlation_s: float, dt_s: float) -> float:
    """``(1 + phi) / (1 - phi)``, ``phi = exp(-dt / tau)``: how many white samples a disturbance of correlation
    time ``correlation_s`` [s] is worth when sampled every ``dt_s`` [s] (about ``2 tau / dt``; 1 for ``tau = 0``).
    """
    if correlation_s <= 0.0 or dt_s <= 0.0:
        return 1.0
    phi = float(np.exp(-dt_s / correlation_s))
    return (1.0 + phi) / (1.0 - phi)


def window_mean(values: np.ndarray, used: np.ndarray, width: int) -> np.ndarray:
    """Centred moving mean of ``values`` over the ``used`` rows of each window of ``width`` rows (0 where a
    window has none), in O(N) with cumulative sums (the recording can be an hour long).

    Args:
        values: (N,) values; rows not ``used`` are ignored (their value may be anything finite).
        used: (N,) bool.
        width: Window length [rows], at least 1; the window of row k is rows ``k - width // 2 .. k + width // 2``.
    """
    n = values.shape[0]
    v = np.where(used, values, 0.0)
    total = np.concatenate([[0.0], np.cumsum(v)])
    count = np.concatenate([[0], np.cumsum(used, dtype=np.int64)])
    half = max(int(width), 1) // 2
    k = np.arange(n)
    lo = np.clip(k - half, 0, n)
    hi = np.clip(k + half + 1, 0, n)
    c = count[hi] - count[lo]
    return np.where(c > 0, (total[hi] - total[lo]) / np.maximum(c, 1), 0.0)


def tilt_noise(
    has_sample: np.ndarray, acc_in_sensor_mps2: np.ndarray, dt_nominal_s: float, params: FusionParams
) -> TiltNoise:
    """The tilt measurement's variance per row and the gate (module docstring).

    Args:
        has_sample: (N,) True where the row holds a sample.
        acc_in_sensor_mps2: (N, 3) specific force in the sensor frame [m/s^2] (NaN where missing).
        dt_nominal_s: Nominal sample interval [s].
        params: ``acc_noise_density_mps2_rthz``, ``acc_motion_std_mps2``, ``acc_adaptive_gain``,
            ``acc_motion_window_s``, ``acc_motion_correlation_s``, ``acc_gate_mps2``.
    """
    dt = max(dt_nominal_s, 1e-6)
    norm = np.linalg.norm(acc_in_sensor_mps2, axis=1)
    used = np.asarray(has_sample, dtype=bool) & np.isfinite(norm)
    dev = np.where(used, norm - STANDARD_GRAVITY_MPS2, 0.0)
    width = max(1, int(round(params.acc_motion_window_s / dt)))
    motion_var = window_mean(dev * dev, used, width)
    # white accelerometer noise over the output bandwidth (rate / 2) plus the body acceleration of slow motion
    base = params.acc_noise_density_mps2_rthz**2 * 0.5 / dt + params.acc_motion_std_mps2**2
    white = base + params.acc_adaptive_gain * motion_var
    factor = correlation_factor(params.acc_motion_correlation_s, dt)
    var = base + params.acc_adaptive_gain * motion_var * factor
    gated = np.abs(window_mean(dev, used, width)) > params.acc_gate_mps2
    return TiltNoise(var_mps2_sq=var, white_var_mps2_sq=white, gated=gated)


def heading_variance(params: FusionParams, dt_nominal_s: float) -> tuple[float, float]:
    """The heading measurement's variance [rad^2]: the one the filter uses (``mag_heading_std_rad^2`` times the
    correlation factor of ``mag_correlation_s``) and the white one the innovation statistics use."""
    white = params.mag_heading_std_rad**2
    return white * correlation_factor(params.mag_correlation_s, max(dt_nominal_s, 1e-6)), white
