"""Tunable transparency beta (seed 003 §4.4, eq. 4.62-4.69) and the assisted sit-to-stand it is simulated in.

Mixed control (eq. 4.66-4.67): the reference joint velocities blend the automatic cycle's task command u with
the joint velocities the wearer's own torque produces, q'_p::

    q'_ref = J^-1 u_p + beta R_p q'_p,     u_p = (R_u + N_u (1 - beta)) u - beta F R_p q'_p,   F = R_u J

with R_u selecting the tasks kept by the automatic cycle, N_u = I - R_u (eq. 4.65) and R_p the joints the wearer
controls; beta = 0 is tutoring (the exoskeleton imposes the motion), beta = 1 coordination (transparent).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from imupipe.balance.assist import AssistParams, admittance_step, variable_gains
from imupipe.balance.zmp import SupportGeometry, balance_series, support_margin
from imupipe.errors import ConfigError


def mixed_reference(u_task: np.ndarray, qd_patient: np.ndarray, jacobian: np.ndarray, r_u: np.ndarray,
                    r_p: np.ndarray, beta: float) -> np.ndarray:
    """q'_ref of eq. 4.66-4.67 for one instant: u_task (m,), qd_patient (n,), J (m, n) square, R_u, R_p diagonal."""
    if not 0.0 <= beta <= 1.0:
        raise ConfigError(f"transparency.beta must be in [0, 1], got {beta}")
    n_u = np.eye(r_u.shape[0]) - r_u
    f = r_u @ jacobian
    u_p = (r_u + n_u * (1.0 - beta)) @ u_task - beta * f @ r_p @ qd_patient
    return np.linalg.solve(jacobian, u_p) + beta * r_p @ qd_patient


@dataclass(frozen=True)
class WearerModel:
    """The wearer as a torque source: a share of the torque the motion needs, delayed and noisy.

    Attributes:
        share: Fraction of the inverse-dynamics torque the wearer supplies [-] (0: paralysed, 1: healthy).
        delay_s: Neuromuscular delay [s].
        noise_nm: Standard deviation of white torque noise [N m].
        seed: Random seed of the noise.
    """

    share: float = 0.3
    delay_s: float = 0.1
    noise_nm: float = 1.0
    seed: int = 0


@dataclass(frozen=True)
class AssistedSimParams:
    """Inner velocity loop (eq. 4.2, plus a position term against drift) and the interaction layer.

    Attributes:
        kp_vel_nms: Velocity gain k_p [N m s/rad]. kq_pos_nm: position gain [N m/rad].
        beta: Transparency in [0, 1]. assist: admittance law (eq. 4.34-4.39). dt_s: step [s].
        nominal_share: Share of the inverse-dynamics torque the controller expects from the wearer.
    """

    beta: float = 0.0
    kp_vel_nms: float = 60.0
    kq_pos_nm: float = 400.0
    nominal_share: float = 0.3
    dt_s: float = 0.002
    assist: AssistParams = field(default_factory=AssistParams)


@dataclass(frozen=True)
class AssistedSimResult:
    """Simulated assisted motion: arrays (N, n) on ``time_s`` and the summary figures."""

    time_s: np.ndarray
    q: np.ndarray
    tau_exo_nm: np.ndarray
    tau_wearer_nm: np.ndarray
    tracking_rms_rad: float
    interaction_rms_nm: float
    interaction_peak_nm: float
    zmp_margin_min_m: float


def simulate_assisted(pin_model: object, time_s: np.ndarray, q_des: np.ndarray, qd_des: np.ndarray,
                      qdd_des: np.ndarray, wearer: WearerModel, params: AssistedSimParams,
                      support: SupportGeometry | None = None, seated: np.ndarray | None = None) -> AssistedSimResult:
    """Simulate the fully actuated wearer+exoskeleton chain along a planned motion with transparency beta.

    The plant is M q'' + C q' + G = tau_exo + tau_wearer (Pinocchio ABA, semi-implicit Euler at ``dt_s``). The
    exoskeleton supplies the inverse-dynamics torque the wearer is not expected to give plus feedback on the mixed
    reference; the wearer's excess torque T~_h drives the admittance deviation dq (eq. 4.34), which is what the
    wearer "wants" (q'_p = q'_d + dq'); beta blends it in (eq. 4.66-4.67 with J = I, R_u = 0, R_p = I).
    """
    import pinocchio as pin

    data = pin_model.createData()  # type: ignore[attr-defined]
    t_plan = np.asarray(time_s, dtype=float)
    t = np.arange(t_plan[0], t_plan[-1], params.dt_s)
    interp = lambda a: np.column_stack([np.interp(t, t_plan, a[:, j]) for j in range(a.shape[1])])  # noqa: E731
    qd_, vd_, ad_ = interp(q_des), interp(qd_des), interp(qdd_des)
    n = qd_.shape[1]
    tau_id = np.array([pin.rnea(pin_model, data, qd_[k], vd_[k], ad_[k]) for k in range(len(t))])
    rng = np.random.default_rng(wearer.seed)
    lag = int(round(wearer.delay_s / params.dt_s))
    delayed = np.vstack([np.repeat(tau_id[:1], lag, axis=0), tau_id[: len(t) - lag]]) if lag else tau_id
    tau_h = wearer.share * delayed + wearer.noise_nm * rng.standard_normal(tau_id.shape)
    eye = np.eye(n)
    q, v = qd_[0].copy(), vd_[0].copy()
    q_ref = qd_[0].copy()
    dq, ddq = np.zeros(n), np.zeros(n)
    qs, taus = np.zeros((len(t), n)), np.zeros((len(t), n))
    for k in range(len(t)):
        excess = tau_h[k] - params.nominal_share * tau_id[k]
        b, kk = variable_gains(excess, tau_id[k], vd_[k], params.assist)
        dq, ddq = admittance_step(dq, ddq, excess, b, kk, params.dt_s, params.assist.inertia_kg_m2)
        v_ref = mixed_reference(vd_[k], vd_[k] + ddq, eye, np.zeros((n, n)), eye, params.beta)
        q_ref = q_ref + params.dt_s * v_ref
        tau_exo = (1.0 - params.nominal_share) * tau_id[k] + params.kp_vel_nms * (v_ref - v) \
            + params.kq_pos_nm * (q_ref - q)
        a = pin.aba(pin_model, data, q, v, tau_exo + tau_h[k])
        v = v + params.dt_s * a
        q = q + params.dt_s * v
        qs[k], taus[k] = q, tau_exo
    vel = np.asarray(np.gradient(qs, params.dt_s, axis=0))
    acc = np.asarray(np.gradient(vel, params.dt_s, axis=0))
    margin_min = float("nan")
    if support is not None:
        bal = balance_series(pin_model, t, qs, vel, acc)
        seated_t = np.zeros(len(t), dtype=bool) if seated is None else np.interp(t, t_plan, seated) > 0.5
        margin_min = float(np.nanmin(support_margin(bal.zmp_x_m, seated_t, support)))
    return AssistedSimResult(t, qs, taus, tau_h, float(np.sqrt(np.mean((qs - qd_) ** 2))),
                             float(np.sqrt(np.mean(taus**2))), float(np.max(np.abs(taus))), margin_min)


def beta_sweep(pin_model: object, time_s: np.ndarray, q_des: np.ndarray, qd_des: np.ndarray, qdd_des: np.ndarray,
               wearer: WearerModel, params: AssistedSimParams, betas: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0),
               support: SupportGeometry | None = None, seated: np.ndarray | None = None) -> list[dict[str, float]]:
    """The physiotherapist's table: tracking error, interaction torque and balance margin against beta."""
    rows = []
    for beta in betas:
        p = AssistedSimParams(beta=beta, kp_vel_nms=params.kp_vel_nms, kq_pos_nm=params.kq_pos_nm,
                              nominal_share=params.nominal_share, dt_s=params.dt_s, assist=params.assist)
        r = simulate_assisted(pin_model, time_s, q_des, qd_des, qdd_des, wearer, p, support, seated)
        rows.append({"beta": beta, "tracking_rms_deg": float(np.degrees(r.tracking_rms_rad)),
                     "interaction_rms_nm": r.interaction_rms_nm, "interaction_peak_nm": r.interaction_peak_nm,
                     "zmp_margin_min_m": r.zmp_margin_min_m})
    return rows
