"""The body's mass scale measured from the closed loop itself: the controller's torque scaled by the estimate.

The law's partial feedback linearisation (seed 004 eq. 4.52-4.55) inverts ``ydd = K(q) u + R(q, qd)`` with the
model's masses. A body whose every segment mass (and inertia) is ``s`` times the model's (anthropometric tables
scaled by body mass miss real segments by 10-30 %) answers the torque ``u`` with

    ydd = K u / s + R                                            (1)

(``M``, ``C``, ``G`` all scale by ``s``, so ``M^-1 (C qd + G)`` and ``R`` do not, and the passive joint's row is
homogeneous in ``s``: the reduced dynamics and ``I`` keep their form). The plain law then leaves a fraction
``1 - 1/s`` of every torque it commands unmatched - of the nominal torque of the sit-to-stand, mostly gravity:
40 N m at the knee for +20 % on a 210 N m crouch - which a proportional transverse LQR balances only with a
standing offset ``y`` (``y = K_y^-1 (s - 1) K u*`` quasi-statically), enough to lean the body off its motion.

Eq. (1) gives ``1/s`` wherever ``K u`` is not zero (the sit-to-stand's gravity torque keeps it far from zero).
Over one control sample ``k`` (from state 0 to state 1, ``u_k`` held) the mean of ``ydd`` is the change of the
measured offset rates, ``(yd_1 - yd_0) / dt`` (:meth:`TransverseController.offset_rates
<imupipe.control.law.TransverseController.offset_rates>`), and that of eq. (1) the trapezoid of its two ends
(second order in ``dt``): ``e_k = (yd_1 - yd_0) / dt - (R_0 + R_1) / 2``, ``phi_k = (K_0 + K_1) / 2 u_k``;
exponentially weighted least squares with memory ``T_c``, ``a = dt / T_c``:

    N_k = (1 - a) N_{k-1} + a <e_k, phi_k>,   D_k = (1 - a) D_{k-1} + a |phi_k|^2,   (1/s)^ = N_k / D_k   (2)

weighs each sample by its excitation, so a sample where the torque crosses zero (where the ratio of one sample
is all error) counts for little; there is no prior (``N_0 = D_0 = 0``: a prior weighed against the first sample would hold
the estimate for as long as that sample's excitation exceeds the later ones', e.g. a start on the torque limit),
a sample is forgotten as ``(1 - a)^k``, and the law keeps the model's masses until the data's weight
``1 - (1 - a)^k`` reaches :data:`WARM_UP` (one time constant of samples): from noisy rates a few samples alone
are noise (measured: 0.01 rad/s of rate noise at 1 kHz puts single samples on the bounds of the range).
The law then applies ``u = s^ K^-1 (v - R)``. With every mass
scaled by the same factor the estimate is exact in the limit; with segments off by different factors it is the
least-squares factor of eq. (2), and what is left is the part of the error it cannot match.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imupipe.control.law import TransverseController
from imupipe.errors import ConfigError

#: The estimate is kept within this range of the model's masses [-]: a body more than twice (or less than half)
#: the model's is no mismatch but a wrong model, and a sample beyond it is numerical trouble, not information.
SCALE_RANGE = (0.5, 2.0)

#: The data's weight ``1 - (1 - a)^k`` from which the law uses the estimate (``1 - 1/e``: one time constant) [-].
WARM_UP = 1.0 - float(np.exp(-1.0))

#: Below this ``|K u|`` [rad/s^2] a sample carries no information on the scale (no torque, no answer).
MIN_EXCITATION = 1e-6


@dataclass(frozen=True)
class MassScaleEstimate:
    """The exponentially weighted least-squares estimate of eq. (2): the body's mass scale over the model's.

    Attributes:
        numerator: ``N_k`` of eq. (2) [rad^2/s^4]; denominator: ``D_k`` [rad^2/s^4] (0: no sample yet).
        samples: Samples taken into it (the others had no excitation or were not finite).
        memory: The data's weight ``1 - (1 - a)^k`` [-] (0: none; the law uses the estimate from :data:`WARM_UP`).
    """

    numerator: float = 0.0
    denominator: float = 0.0
    samples: int = 0
    memory: float = 0.0

    @property
    def inverse_scale(self) -> float:
        """``(1/s)^ = N / D`` kept to :data:`SCALE_RANGE`; 1 (the model) before the first sample [-]."""
        if not self.denominator > 0:
            return 1.0
        return float(np.clip(self.numerator / self.denominator, 1.0 / SCALE_RANGE[1], 1.0 / SCALE_RANGE[0]))

    @property
    def scale(self) -> float:
        """``s^``, the body's masses over the model's, as the law uses it: 1 (the model) until the data's weight
        reaches :data:`WARM_UP`, then ``1 / (1/s)^`` [-]."""
        return 1.0 / self.inverse_scale if self.memory >= WARM_UP else 1.0


def check_time_constant(time_constant_s: float) -> float:
    """``time_constant_s`` as a float, or :class:`ConfigError` naming the key (finite, >= 0; 0: off)."""
    tc = float(time_constant_s)
    if not np.isfinite(tc) or tc < 0:
        raise ConfigError(
            f"simulation.mass_estimate_time_constant_s: expected a finite time >= 0 s (0: no estimate), got"
            f" {time_constant_s}"
        )
    return tc


def regression_terms(
    controller: TransverseController,
    start: tuple[np.ndarray, np.ndarray],
    end: tuple[np.ndarray, np.ndarray],
    u: np.ndarray,
    dt_s: float,
) -> tuple[float, float] | None:
    """``(<e, phi>, |phi|^2)`` of eq. (2) over one control sample (module docstring) [rad^2/s^4].

    Args:
        controller: The law (its model's ``K``, ``R``: eq. 4.52-4.54).
        start: Measured ``(q, qd)`` at the sample's start ((n,), (n,)) [rad, rad/s or m, m/s].
        end: Measured ``(q, qd)`` at the sample's end.
        u: Torque held over the sample (n-1,) [N m or N].
        dt_s: The sample's duration [s] (> 0).

    Returns:
        The two terms (their ratio is the sample's ``1/s``); None when ``|K u|`` is below
        :data:`MIN_EXCITATION` or a value is not finite.
    """
    (q0, qd0), (q1, qd1) = start, end
    k0, r0 = controller.pfl_terms(np.asarray(q0, float), np.asarray(qd0, float))
    k1, r1 = controller.pfl_terms(np.asarray(q1, float), np.asarray(qd1, float))
    phi = 0.5 * (k0 + k1) @ np.asarray(u, float)
    excitation = float(phi @ phi)
    if not np.isfinite(excitation) or excitation < MIN_EXCITATION**2:
        return None
    ydd_mean = (controller.offset_rates(q1, qd1) - controller.offset_rates(q0, qd0)) / dt_s
    cross = float((ydd_mean - 0.5 * (r0 + r1)) @ phi)
    return (cross, excitation) if np.isfinite(cross) else None


def update(
    estimate: MassScaleEstimate, terms: tuple[float, float] | None, dt_s: float, time_constant_s: float
) -> MassScaleEstimate:
    """One step of eq. (2): ``N, D <- (1 - a) (N, D) + a (<e, phi>, |phi|^2)``, ``a = min(dt / T_c, 1)``.

    Args:
        estimate: The estimate before the sample (``MassScaleEstimate()`` before the first: ``N = D = 0``).
        terms: :func:`regression_terms` of the sample; None (no information): the estimate is kept.
        dt_s: Control period [s].
        time_constant_s: ``T_c`` [s] (> 0).
    """
    if terms is None:
        return estimate
    cross, excitation = terms
    a = min(dt_s / time_constant_s, 1.0)
    return MassScaleEstimate(
        (1 - a) * estimate.numerator + a * cross,
        (1 - a) * estimate.denominator + a * excitation,
        estimate.samples + 1,
        (1 - a) * estimate.memory + a,
    )
