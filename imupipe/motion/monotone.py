"""Monotonicity of a candidate motion generator and its monotone version within the uncertainty.

A motion generator theta must be monotonic in time over a phase so that q_i = phi_i(theta) is a function
(seed 004 §6.1). Measured angles are monotonic only up to noise, so:

* every *reversal span* (theta moving against the phase's direction) is reported with its size (the drawdown
  from the running extreme, in [rad]) and classified *noise* when smaller than
  ``k * sqrt(sigma_peak^2 + sigma_trough^2)`` (the uncertainty of the difference of the two angles), *motion*
  otherwise;
* the monotone theta is the weighted isotonic regression of the measured one (weights 1/sigma^2): the closest
  monotone signal in the weighted least-squares sense, changing samples only where they reverse. It is not a
  blur: samples that are already monotone stay as measured. The seed's Gaussian filter (§6.1, Fig. 6.5)
  changed the whole signal and gave stiff reduced dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.optimize import isotonic_regression


class PhaseLike(Protocol):
    """Anything with a phase kind and inclusive sample indices (e.g. :class:`imupipe.motion.phases.Phase`)."""

    @property
    def kind(self) -> str:
        """The phase kind (``"sit_to_stand"``, ``"stand_to_sit"``...)."""

    @property
    def start_index(self) -> int:
        """First sample of the phase."""

    @property
    def end_index(self) -> int:
        """Last sample of the phase (inclusive)."""


@dataclass(frozen=True)
class ReversalSpan:
    """A span where theta moves against the phase direction.

    Attributes:
        start_s: Time of the running extreme where the reversal starts [s].
        end_s: Last time theta is still behind that extreme [s].
        size_rad: Largest drawdown from the extreme within the span [rad].
        noise_rad: 1-sigma of the difference of the two angles, sqrt(sigma_peak^2 + sigma_trough^2) [rad].
        is_noise: True when ``size_rad < k * noise_rad``.
    """

    start_s: float
    end_s: float
    size_rad: float
    noise_rad: float
    is_noise: bool

    def to_json(self) -> dict[str, float | bool | str]:
        """The span as a JSON object (times [s], size [rad], noise or motion)."""
        return {
            "start_s": self.start_s,
            "end_s": self.end_s,
            "size_rad": self.size_rad,
            "noise_rad": self.noise_rad,
            "kind": "noise" if self.is_noise else "motion",
        }


@dataclass(frozen=True)
class MonotoneTheta:
    """The monotone theta (N,) in [rad] and its departure from the measured one: max and RMS in [rad], and the
    largest in units of the sample's own uncertainty (within the uncertainty when below ~3)."""

    theta_rad: np.ndarray
    increasing: bool
    max_departure_rad: float
    rms_departure_rad: float
    max_departure_sigma: float


def reversal_spans(
    time_s: np.ndarray, theta_rad: np.ndarray, sigma_rad: np.ndarray, increasing: bool, k: float
) -> list[ReversalSpan]:
    """Every reversal span of ``theta_rad`` (N,) against the direction, classified noise or motion.

    Args:
        time_s: Sample times (N,) [s].
        theta_rad: Candidate generator (N,) [rad], finite.
        sigma_rad: Its 1-sigma uncertainty (N,) [rad].
        increasing: Direction of the phase.
        k: Noise multiplier (a reversal below k sigma of the difference is noise).
    """
    x = np.asarray(theta_rad, dtype=float) * (1.0 if increasing else -1.0)
    peak_idx = np.zeros(x.size, dtype=int)
    best = 0
    for i in range(x.size):  # running extreme and where it happened
        if x[i] >= x[best]:
            best = i
        peak_idx[i] = best
    draw = x[peak_idx] - x
    spans: list[ReversalSpan] = []
    behind = np.concatenate([[0], (draw > 0).astype(int), [0]])
    starts = np.flatnonzero(np.diff(behind) == 1)
    ends = np.flatnonzero(np.diff(behind) == -1) - 1
    for s, e in zip(starts, ends, strict=True):
        j = s + int(np.argmax(draw[s : e + 1]))
        p = peak_idx[j]
        noise = float(np.hypot(sigma_rad[p], sigma_rad[j]))
        size = float(draw[j])
        spans.append(ReversalSpan(float(time_s[p]), float(time_s[e]), size, noise, size < k * noise))
    return spans


def monotone_theta(theta_rad: np.ndarray, sigma_rad: np.ndarray, increasing: bool) -> MonotoneTheta:
    """Weighted isotonic regression of theta (weights 1/sigma^2): monotone within the uncertainty.

    Minimises sum_i (m_i - theta_i)^2 / sigma_i^2 over monotone m (non-decreasing when ``increasing``).
    """
    y = np.asarray(theta_rad, dtype=float)
    w = 1.0 / np.maximum(np.asarray(sigma_rad, dtype=float), 1e-12) ** 2
    m = isotonic_regression(y, weights=w, increasing=increasing).x
    dev = m - y
    return MonotoneTheta(
        m,
        increasing,
        float(np.max(np.abs(dev))),
        float(np.sqrt(np.mean(dev**2))),
        float(np.max(np.abs(dev) * np.sqrt(w))),
    )
