"""A constraint's error against a known true relation q = R(theta), on the same footing as its input's.

A fitted constraint phi is given the PAIRS (theta_meas, q_meas), not q alone. Its error along the true motion,
``phi(theta_true) - q_true``, is a distance between two relations (the fit and the truth, sampled at the true
theta). The error of the measured angle alone, ``q_meas - q_true``, is not: it also holds the generator's own
error carried by the constraint's slope, ``R'(theta) (theta_meas - theta_true)``, which a fit of q against the
measured theta never sees as an error of q (the pair (theta_meas, q_meas) can lie exactly on the true relation
while both are off). The input's distance from the truth on the fit's footing is therefore

    e_rel = q_meas - R(theta_meas)                                               (the measured relation's miss)

with R the true relation of the phase: the samples (theta_true, q_true) of the true motion, theta_true made
monotone (a running extremum) and interpolated linearly. Samples whose measured theta falls outside the true
range are left out (R is not known there). Used by ``benchmarks/bench_accuracy.py`` against synthetic truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrueRelation:
    """q = R(theta) of one coordinate over one phase, piecewise linear through the true samples [rad].

    Attributes:
        theta_rad: Strictly increasing true generator values (K,) [rad].
        q_rad: The coordinate's true values at them (K,) [rad].
    """

    theta_rad: np.ndarray
    q_rad: np.ndarray

    def __call__(self, theta_rad: np.ndarray) -> np.ndarray:
        """R(theta) [rad]; NaN outside [theta_rad[0], theta_rad[-1]] and at NaN theta."""
        th = np.asarray(theta_rad, dtype=float)
        out = np.interp(th, self.theta_rad, self.q_rad)
        out[~((th >= self.theta_rad[0]) & (th <= self.theta_rad[-1]))] = np.nan
        return out


def true_relation(theta_true_rad: np.ndarray, q_true_rad: np.ndarray) -> TrueRelation:
    """The true relation of a phase from its true samples in time order.

    Args:
        theta_true_rad: True generator (M,) [rad], rising or falling over the phase (small reversals allowed:
            the running maximum, or minimum for a falling theta, keeps the first sample of each new extreme).
        q_true_rad: The coordinate's true values (M,) [rad].

    Raises:
        ValueError: Fewer than two finite samples, or a generator that does not move.
    """
    th = np.asarray(theta_true_rad, dtype=float)
    q = np.asarray(q_true_rad, dtype=float)
    ok = np.isfinite(th) & np.isfinite(q)
    th, q = th[ok], q[ok]
    if th.size < 2 or not np.ptp(th) > 0.0:
        span = float(np.ptp(th)) if th.size else 0.0
        raise ValueError(f"true relation: {th.size} finite samples over a theta range of {span:.3g} rad")
    sign = 1.0 if th[-1] >= th[0] else -1.0
    s = sign * th
    keep = np.concatenate([[True], s[1:] > np.maximum.accumulate(s)[:-1]])
    th_k, q_k = th[keep], q[keep]
    order = np.argsort(th_k)  # th_k is strictly monotone: sorting only turns a falling theta round
    return TrueRelation(th_k[order], q_k[order])


def relation_miss_rms(
    relation: TrueRelation, theta_meas_rad: np.ndarray, q_meas_rad: np.ndarray
) -> tuple[float, int]:
    """RMS [rad] of ``q_meas - R(theta_meas)`` (module doc) and the number of samples it is taken over.

    Args:
        relation: The phase's true relation (:func:`true_relation`).
        theta_meas_rad: The fit's generator samples (M,) [rad].
        q_meas_rad: The fit's coordinate samples (M,) [rad].

    Returns:
        (rms_rad, n): NaN and 0 when no sample has a finite pair inside the true theta range.
    """
    r = np.asarray(q_meas_rad, dtype=float) - relation(theta_meas_rad)
    r = r[np.isfinite(r)]
    return (float(np.sqrt(np.mean(r**2))), int(r.size)) if r.size else (float("nan"), 0)
