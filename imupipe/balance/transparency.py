"""Tunable transparency beta (seed 003 §4.4, eq. 4.62-4.69) and the assisted sit-to-stand it is simulated in.

Mixed control (eq. 4.66-4.67): the reference joint velocities blend the automatic cycle's task command u with
the joint velocities the wearer's own torque produces, q'_p::

    q'_ref = J^-1 u_p + beta R_p q'_p,     u_p = (R_u + N_u (1 - beta)) u - beta F R_p q'_p,   F = R_u J

with R_u selecting the tasks kept by the automatic cycle, N_u = I - R_u (eq. 4.65) and R_p the joints the wearer
controls; beta = 0 is tutoring (the exoskeleton imposes the motion), beta = 1 coordination (transparent).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from imupipe.balance.assist import AssistParams, admittance_step, variable_gains
from imupipe.balance.zmp import SupportGeometry, balance_series, support_margin
from imupipe.errors import ConfigError


def mixed_reference(
    u_task: np.ndarray,
    qd_patient: np.ndarray,
    jacobian: np.ndarray,
    r_u: np.ndarray,
    r_p: np.ndarray,
    beta: float,
) -> np.ndarray:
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
        kp_vel_nms: Velocity gain k_p [N m s/rad]. kq_pos_nm: position gain [N m/rad] (both used when
            ``bandwidth_rad_s`` is 0).
        bandwidth_rad_s: > 0: the inner loop's gains scale with the joint-space inertia instead,
            ``M(q) (w^2 e_q + 2 zeta w e_v)`` (computed-torque style, the same closed-loop bandwidth ``w`` on every
            joint of a chain whose inertias differ by two orders of magnitude); 0: the fixed gains above.
        damping_ratio: zeta of the inertia-scaled inner loop [-].
        beta: Transparency in [0, 1]. assist: admittance law (eq. 4.34-4.39). dt_s: step [s].
        nominal_share: Share of the inverse-dynamics torque the controller expects from the wearer.
    """

    beta: float = 0.0
    kp_vel_nms: float = 60.0
    kq_pos_nm: float = 400.0
    nominal_share: float = 0.3
    dt_s: float = 0.002
    assist: AssistParams = field(default_factory=AssistParams)
    bandwidth_rad_s: float = 0.0
    damping_ratio: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.beta <= 1.0:
            raise ConfigError(f"transparency.beta must be in [0, 1], got {self.beta}")
        if self.dt_s <= 0 or self.bandwidth_rad_s < 0 or self.damping_ratio <= 0:
            raise ConfigError(
                f"transparency: dt_s ({self.dt_s}) and damping_ratio ({self.damping_ratio}) must be"
                f" > 0, bandwidth_rad_s ({self.bandwidth_rad_s}) >= 0"
            )
        if self.bandwidth_rad_s * self.dt_s > 0.5:
            raise ConfigError(
                f"transparency.dt_s: {self.dt_s} s is too coarse for bandwidth_rad_s "
                f"{self.bandwidth_rad_s} (needs bandwidth * dt <= 0.5)"
            )


@dataclass(frozen=True)
class AssistedSimResult:
    """Simulated assisted motion: arrays (N, n) on ``time_s`` and the summary figures.

    ``tau_exo_nm`` is the whole exoskeleton torque (feed-forward share of the inverse dynamics plus feedback):
    ``interaction_*`` summarise it. ``tau_corrective_nm`` is its feedback part alone, the torque by which the
    exoskeleton overrides the wearer (what transparency drives down). ``dq_rad`` is the admittance deviation
    (eq. 4.34) and ``q_des`` the plan on ``time_s``; ``damping_nms`` / ``stiffness_nm`` the variable gains.
    """

    time_s: np.ndarray
    q: np.ndarray
    tau_exo_nm: np.ndarray
    tau_wearer_nm: np.ndarray
    tracking_rms_rad: float
    interaction_rms_nm: float
    interaction_peak_nm: float
    zmp_margin_min_m: float
    q_des: np.ndarray | None = None
    dq_rad: np.ndarray | None = None
    tau_corrective_nm: np.ndarray | None = None
    damping_nms: np.ndarray | None = None
    stiffness_nm: np.ndarray | None = None
    zmp_margin_m: np.ndarray | None = None


def simulate_assisted(
    pin_model: object,
    time_s: np.ndarray,
    q_des: np.ndarray,
    qd_des: np.ndarray,
    qdd_des: np.ndarray,
    *,
    wearer: WearerModel,
    params: AssistedSimParams,
    support: SupportGeometry | None = None,
    seated: np.ndarray | None = None,
) -> AssistedSimResult:
    """Simulate the fully actuated wearer+exoskeleton chain along a planned motion with transparency beta.

    The plant is M q'' + C q' + G = tau_exo + tau_wearer (Pinocchio ABA, semi-implicit Euler at ``dt_s``). The
    exoskeleton supplies the inverse-dynamics torque the wearer is not expected to give plus feedback on the mixed
    reference; the wearer's excess torque T~_h drives the admittance deviation dq (eq. 4.34), which is what the
    wearer "wants" (q'_p = q'_d + dq'); beta blends it in (eq. 4.66-4.67 with J = I, R_u = 0, R_p = I), so beta = 1
    is the assist-as-needed loop of §4.2: the inner loop tracks q_d + dq.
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
    w = params.bandwidth_rad_s
    q, v = qd_[0].copy(), vd_[0].copy()
    q_ref = qd_[0].copy()
    dq, ddq = np.zeros(n), np.zeros(n)
    qs, taus, fbs, dqs, bs, ks = (np.zeros((len(t), n)) for _ in range(6))
    for k in range(len(t)):
        excess = tau_h[k] - params.nominal_share * tau_id[k]
        b, kk = variable_gains(excess, tau_id[k], vd_[k], params.assist)
        dq, ddq = admittance_step(
            dq, ddq, excess, b, kk, dt_s=params.dt_s, inertia_kg_m2=params.assist.inertia_kg_m2
        )
        v_ref = mixed_reference(vd_[k], vd_[k] + ddq, eye, np.zeros((n, n)), eye, params.beta)
        q_ref = q_ref + params.dt_s * v_ref
        if w > 0:
            m = pin.crba(pin_model, data, q)
            fb = m @ (w * w * (q_ref - q) + 2.0 * params.damping_ratio * w * (v_ref - v))
        else:
            fb = params.kp_vel_nms * (v_ref - v) + params.kq_pos_nm * (q_ref - q)
        tau_exo = (1.0 - params.nominal_share) * tau_id[k] + fb
        a = pin.aba(pin_model, data, q, v, tau_exo + tau_h[k])
        v = v + params.dt_s * a
        q = q + params.dt_s * v
        qs[k], taus[k], fbs[k], dqs[k], bs[k], ks[k] = q, tau_exo, fb, dq, b, kk
    vel = np.asarray(np.gradient(qs, params.dt_s, axis=0))
    acc = np.asarray(np.gradient(vel, params.dt_s, axis=0))
    margin_min = float("nan")
    margin = None
    if support is not None:
        bal = balance_series(pin_model, t, qs, vel, acc)
        seated_t = np.zeros(len(t), dtype=bool) if seated is None else np.interp(t, t_plan, seated) > 0.5
        margin = support_margin(bal.zmp_x_m, seated_t, support)
        margin_min = float(np.nanmin(margin))
    return AssistedSimResult(
        t,
        qs,
        taus,
        tau_h,
        float(np.sqrt(np.mean((qs - qd_) ** 2))),
        float(np.sqrt(np.mean(taus**2))),
        float(np.max(np.abs(taus))),
        margin_min,
        q_des=qd_,
        dq_rad=dqs,
        tau_corrective_nm=fbs,
        damping_nms=bs,
        stiffness_nm=ks,
        zmp_margin_m=margin,
    )


def sweep_row(beta: float, r: AssistedSimResult) -> dict[str, float]:
    """One row of the physiotherapist's table for a simulated ``beta``."""
    row = {
        "beta": beta,
        "tracking_rms_deg": float(np.degrees(r.tracking_rms_rad)),
        "interaction_rms_nm": r.interaction_rms_nm,
        "interaction_peak_nm": r.interaction_peak_nm,
        "zmp_margin_min_m": r.zmp_margin_min_m,
    }
    if r.tau_corrective_nm is not None:
        row["corrective_rms_nm"] = float(np.sqrt(np.mean(r.tau_corrective_nm**2)))
        row["corrective_peak_nm"] = float(np.max(np.abs(r.tau_corrective_nm)))
    return row


def simulate_betas(
    pin_model: object,
    time_s: np.ndarray,
    q_des: np.ndarray,
    qd_des: np.ndarray,
    qdd_des: np.ndarray,
    *,
    wearer: WearerModel,
    params: AssistedSimParams,
    betas: Sequence[float],
    support: SupportGeometry | None = None,
    seated: np.ndarray | None = None,
) -> dict[float, AssistedSimResult]:
    """:func:`simulate_assisted` of the planned motion at each transparency beta [-] of ``betas`` (each once),
    every other setting ``params``'."""
    return {
        beta: simulate_assisted(
            pin_model,
            time_s,
            q_des,
            qd_des,
            qdd_des,
            wearer=wearer,
            params=replace(params, beta=beta),
            support=support,
            seated=seated,
        )
        for beta in dict.fromkeys(betas)
    }


def beta_sweep(
    pin_model: object,
    time_s: np.ndarray,
    q_des: np.ndarray,
    qd_des: np.ndarray,
    qdd_des: np.ndarray,
    *,
    wearer: WearerModel,
    params: AssistedSimParams,
    betas: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0),
    support: SupportGeometry | None = None,
    seated: np.ndarray | None = None,
) -> list[dict[str, float]]:
    """The physiotherapist's table: tracking error, interaction torque and balance margin against beta."""
    results = simulate_betas(
        pin_model,
        time_s,
        q_des,
        qd_des,
        qdd_des,
        wearer=wearer,
        params=params,
        betas=betas,
        support=support,
        seated=seated,
    )
    return [sweep_row(beta, results[beta]) for beta in betas]
