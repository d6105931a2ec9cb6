"""The assisted sit-to-stand: the beta sweep (transparency.json) and the admittance loop (admittance.json
``loop``), simulated along the first recorded repetition of the controller's phase kind (``control.phase``).

The wearer is a torque source (``[wearer]``: a share of the inverse-dynamics torque, delayed, noisy); the
exoskeleton supplies the rest of it plus an inner loop of bandwidth ``transparency.bandwidth_rad_s`` on
``q_d + beta dq``, dq from the variable admittance of ``[assist]`` (eq. 4.34-4.39). beta = 1 is the admittance
loop of §4.2; the sweep is the table a physiotherapist chooses beta from (§4.4).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from imupipe.balance.assist import AssistParams
from imupipe.balance.seat import SeatContact
from imupipe.balance.transparency import AssistedSimParams, WearerModel, simulate_betas, sweep_row
from imupipe.balance.zmp import SupportGeometry
from imupipe.conventions import JOINTS
from imupipe.jsonsafe import finite_or_none, finite_range
from imupipe.kinematics.result import AnglesResult
from imupipe.motion.phases import PhasesResult


@dataclass(frozen=True)
class AssistTrack:
    """The admittance loop (beta = 1) for the recording: arrays (N, n) on ``time_s``."""

    time_s: np.ndarray
    joints: tuple[str, ...]
    dq_rad: np.ndarray
    corrective_nm: np.ndarray
    wearer_nm: np.ndarray


@dataclass(frozen=True)
class TransparencySettings:
    """The beta sweep and its inner loop (the ``[transparency]`` settings; no defaults here: the config schema
    holds them).

    Attributes:
        enabled: Whether to simulate at all.
        betas: The transparencies of the sweep [-] (beta = 1, the admittance loop, is always simulated).
        bandwidth_rad_s: The inner loop's bandwidth [rad/s].
        damping_ratio: Its damping ratio [-].
        nominal_share: The wearer's share of the torque the exoskeleton expects [-].
        dt_s: Integration step [s].
    """

    enabled: bool
    betas: tuple[float, ...]
    bandwidth_rad_s: float
    damping_ratio: float
    nominal_share: float
    dt_s: float


def assisted_documents(
    model: Any,
    angles: AnglesResult,
    phases: PhasesResult,
    seat: SeatContact | None,
    kind: str,
    tc: TransparencySettings,
    wearer: WearerModel,
    assist: AssistParams,
    support: SupportGeometry,
) -> tuple[dict[str, Any], dict[str, Any], tuple[dict[str, Any], ...], AssistTrack | None]:
    """(transparency.json, admittance.json ``loop``, sweep rows, the loop's series) along the first repetition.

    Args:
        model: The planar human4 model (its ``pin_model``).
        angles: The recorded angles (the held shoulder included, when held).
        phases: The motion stage's phases (their repetitions of ``kind``).
        seat: The recorded seat contact (None: no human4 balance, nothing simulated).
        kind: The phase kind simulated (``control.phase``).
        tc: The sweep's settings.
        wearer: The wearer as a torque source.
        assist: The variable admittance (eq. 4.34-4.39).
        support: The support polygon (the seat as support while the recorded hip is on it).
    """
    if not tc.enabled:
        return (
            {"status": "disabled", "reason": "transparency.enabled = false"},
            {"status": "disabled", "reason": "transparency.enabled = false"},
            (),
            None,
        )
    reps = phases.of_kind(kind) if seat is not None else ()
    if not reps:
        why = "needs the human4 joints" if seat is None else f"no {kind} phase was found (control.phase)"
        return {"status": "unavailable", "reason": why}, {"status": "unavailable", "reason": why}, (), None
    rep = reps[0]
    s = slice(rep.start_index, rep.end_index + 1)
    t = np.asarray(angles.time_s, dtype=float)[s]
    q, qd, qdd = (np.nan_to_num(a[s]) for a in angles.stacked(JOINTS))
    base = AssistedSimParams(
        nominal_share=tc.nominal_share,
        dt_s=tc.dt_s,
        assist=assist,
        bandwidth_rad_s=tc.bandwidth_rad_s,
        damping_ratio=tc.damping_ratio,
    )
    assert seat is not None  # reps is empty without a seat
    on_seat = seat.contact[s].astype(float)
    results = simulate_betas(
        model.pin_model,
        t,
        q,
        qd,
        qdd,
        wearer=wearer,
        params=base,
        betas=sorted({*tc.betas, 1.0}),
        support=support,
        seated=on_seat,
    )
    rows = tuple(
        {k: (finite_or_none(v) if isinstance(v, float) else v) for k, v in sweep_row(b, results[b]).items()}
        for b in tc.betas
    )
    setting = {
        "phase": {"kind": kind, "repetition": 1, "start_s": rep.start_s, "end_s": rep.end_s},
        "wearer": asdict(wearer),
        "inner_loop": {
            "bandwidth_rad_s": tc.bandwidth_rad_s,
            "damping_ratio": tc.damping_ratio,
            "nominal_share": tc.nominal_share,
            "dt_s": tc.dt_s,
        },
    }
    transparency = {
        "status": "simulated",
        **setting,
        "columns": {
            "beta": "[-] transparency (0: tutoring, the exoskeleton imposes the plan; 1: transparent)",
            "tracking_rms_deg": "[deg] RMS of q - q_plan over all joints",
            "interaction_rms_nm": "[N m] RMS of the exoskeleton torque (feed-forward share + feedback)",
            "interaction_peak_nm": "[N m] peak |exoskeleton torque|",
            "corrective_rms_nm": "[N m] RMS of its feedback part (the torque that overrides the wearer)",
            "corrective_peak_nm": "[N m] peak |feedback torque|",
            "zmp_margin_min_m": "[m] minimum ZMP margin (seat as support while the recorded hip is on it)",
        },
        "rows": list(rows),
    }
    r = results[1.0]
    if (
        r.dq_rad is None
        or r.q_des is None
        or r.tau_corrective_nm is None
        or r.damping_nms is None
        or r.stiffness_nm is None
    ):
        raise TypeError("simulate_assisted returned no series")  # it always fills them: a bug if not
    inner = r.q - (r.q_des + r.dq_rad)
    loop = {
        "status": "simulated",
        "beta": 1.0,
        **setting,
        "law": "M_d dq'' + B_v dq' + K_v dq = T~_h (eq. 4.34, variable B_v, K_v of eq. 4.37-4.39); "
        "the inner loop tracks q_d + dq",
        "assist": {k: (finite_or_none(v) if isinstance(v, float) else v) for k, v in asdict(assist).items()},
        "tracking_rms_deg": finite_or_none(np.degrees(r.tracking_rms_rad)),
        "inner_loop_rms_deg": finite_or_none(np.degrees(np.sqrt(np.mean(inner**2)))),
        "peak_dq_deg": {
            j: finite_or_none(np.degrees(np.max(np.abs(r.dq_rad[:, i])))) for i, j in enumerate(JOINTS)
        },
        "interaction_rms_nm": finite_or_none(r.interaction_rms_nm),
        "interaction_peak_nm": finite_or_none(r.interaction_peak_nm),
        "corrective_rms_nm": finite_or_none(np.sqrt(np.mean(r.tau_corrective_nm**2))),
        "wearer_torque_rms_nm": finite_or_none(np.sqrt(np.mean(r.tau_wearer_nm**2))),
        "damping_range_nms": finite_range(r.damping_nms),
        "stiffness_range_nm": finite_range(r.stiffness_nm),
        "zmp_margin_min_m": finite_or_none(r.zmp_margin_min_m),
    }
    track = AssistTrack(r.time_s, JOINTS, r.dq_rad, r.tau_corrective_nm, r.tau_wearer_nm)
    return transparency, loop, rows, track
