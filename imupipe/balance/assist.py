"""The assist-as-needed outer loop (seed 003 §4.2): a virtual admittance from the wearer's torque to a deviation.

``T~_h = M_d dq'' + B_d dq' + K_d dq`` (eq. 4.34; M_d = 0 gives eq. 4.35-4.36), ``q_a = q_d + dq`` is what the
inner loop tracks. The damping and stiffness vary with the wearer's intention (eq. 4.37-4.39): when the voluntary
torque pushes along the planned motion (sign T~_h = sign q'_d) the admittance stiffens in proportion to the
wearer's share |T~_h / T_id|; against it, it softens.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from imupipe.errors import ConfigError


@dataclass(frozen=True)
class AssistParams:
    """Per-joint virtual admittance and intention law (eq. 4.34-4.39); SI rotational units.

    Attributes:
        inertia_kg_m2: M_d [kg m^2] (0: the first-order model of eq. 4.35).
        damping_pos_nms, damping_neg_nms: B_p0, B_n0 [N m s/rad].
        stiffness_pos_nm, stiffness_neg_nm: K_p0, K_n0 [N m/rad].
        alpha_pos, alpha_neg: Damping change per unit torque share [N m s/rad] (alpha_p, alpha_n).
        beta_pos, beta_neg: Stiffness change per unit torque share [N m/rad] (beta_p, beta_n).
        min_damping_nms, min_stiffness_nm: Floors that keep the admittance passive when softening.
        max_share: Cap of the torque share |T~_h / T_id| (inf: none). The ratio diverges wherever the required
            torque crosses zero, and with it the gains of eq. 4.38-4.39; the cap bounds them by B0 + alpha max_share.
    """

    inertia_kg_m2: float = 0.0
    damping_pos_nms: float = 20.0
    damping_neg_nms: float = 20.0
    stiffness_pos_nm: float = 200.0
    stiffness_neg_nm: float = 200.0
    alpha_pos: float = 10.0
    alpha_neg: float = 10.0
    beta_pos: float = 100.0
    beta_neg: float = 100.0
    min_damping_nms: float = 1.0
    min_stiffness_nm: float = 1.0
    max_share: float = math.inf

    def __post_init__(self) -> None:
        if (
            self.inertia_kg_m2 < 0
            or self.min_damping_nms <= 0
            or self.min_stiffness_nm < 0
            or self.max_share <= 0
        ):
            raise ConfigError(
                "assist: inertia_kg_m2 >= 0, min_damping_nms > 0, min_stiffness_nm >= 0, max_share > 0"
                " required"
            )


def variable_gains(
    torque_h_nm: np.ndarray, torque_id_nm: np.ndarray, qd_des_rad_s: np.ndarray, p: AssistParams
) -> tuple[np.ndarray, np.ndarray]:
    """B_v and K_v of eq. 4.38-4.39 from the intention of eq. 4.37. Arrays broadcast elementwise."""
    th = np.asarray(torque_h_nm, dtype=float)
    tid = np.asarray(torque_id_nm, dtype=float)
    share = np.minimum(np.abs(th) / np.maximum(np.abs(tid), 1e-6), p.max_share)
    positive = np.sign(th) == np.sign(np.asarray(qd_des_rad_s, dtype=float))
    b = np.where(positive, p.damping_pos_nms + share * p.alpha_pos, p.damping_neg_nms - share * p.alpha_neg)
    k = np.where(positive, p.stiffness_pos_nm + share * p.beta_pos, p.stiffness_neg_nm - share * p.beta_neg)
    return np.maximum(b, p.min_damping_nms), np.maximum(k, p.min_stiffness_nm)


def admittance_step(
    dq: np.ndarray,
    dqd: np.ndarray,
    torque_h_nm: np.ndarray,
    b: np.ndarray,
    k: np.ndarray,
    *,
    dt_s: float,
    inertia_kg_m2: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One step of eq. 4.34 (semi-implicit, unconditionally stable for b, k >= 0): returns (dq, dq')."""
    if inertia_kg_m2 > 0:
        # Implicit in dq' and dq: (M + b dt + k dt^2) dq'_new = M dq' + dt (T - k dq)
        dqd_new = (inertia_kg_m2 * dqd + dt_s * (torque_h_nm - k * dq)) / (
            inertia_kg_m2 + b * dt_s + k * dt_s**2
        )
    else:
        # First-order model (eq. 4.35): b dq' + k dq = T, implicit Euler.
        dq_new = (b * dq + dt_s * torque_h_nm) / (b + k * dt_s)
        return dq_new, (dq_new - dq) / dt_s
    return dq + dt_s * dqd_new, dqd_new
