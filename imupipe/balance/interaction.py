"""balance.json, admittance.json and transparency.json: the seed-003 checks of the interaction stage (the
documents; the stage writes them).

Balance: CoM and both ZMPs (multibody, cart-table) of the human4 model along the recorded joint angles and, when
a closed loop was simulated, along the simulated ones (``simulated``); the support polygon from ``[balance]``
with the seat as support while the hip joint centre is within ``seat_clearance_m`` of its seated height
(:mod:`imupipe.balance.seat`), the minimum margin and the falling-risk intervals. Admittance: the passivity
conditions of the ``[admittance]`` loop, the positive-real check, and (``loop``) the assist-as-needed loop
simulated along the first recorded ``control.phase`` repetition. Transparency: the beta sweep on it (both from
:mod:`imupipe.balance.assisted`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from imupipe.balance.admittance import AdmittanceParams, admittance_report
from imupipe.balance.assist import AssistParams
from imupipe.balance.assisted import AssistTrack, TransparencySettings, assisted_documents
from imupipe.balance.physical import describe_nonphysical, nonphysical_intervals, nonphysical_mask
from imupipe.balance.seat import SeatContact, joint_height_m, seat_contact, seat_contact_free
from imupipe.balance.transparency import WearerModel
from imupipe.balance.zmp import SupportGeometry, balance_series, risk_intervals, support_margin
from imupipe.conventions import JOINTS
from imupipe.dynamics.driven_angles import held_joints_json, hold_unmeasured_shoulder
from imupipe.jsonsafe import finite_or_none, finite_range
from imupipe.kinematics.result import AnglesResult
from imupipe.kinematics.seatedness import PostureClass
from imupipe.motion.phases import PhasesResult

HIP = "hip"
#: Non-physical intervals listed per motion in balance.json (the count is always given).
_MAX_LISTED = 20


@dataclass(frozen=True)
class BalanceTrack:
    """One motion's balance for the recording: arrays (N,) on ``time_s`` [s], positions [m]."""

    time_s: np.ndarray
    com_x_m: np.ndarray
    zmp_x_m: np.ndarray
    zmp_cart_table_x_m: np.ndarray
    support_lo_m: np.ndarray
    support_hi_m: np.ndarray
    margin_m: np.ndarray
    seat: np.ndarray
    threshold_m: float
    nonphysical: np.ndarray | None = None

    @property
    def risk(self) -> np.ndarray:
        """Samples of falling risk: margin below the threshold, the non-physical ones excluded."""
        risk = ~(self.margin_m >= self.threshold_m)
        return risk if self.nonphysical is None else risk & ~self.nonphysical


@dataclass(frozen=True)
class InteractionArtifact:
    """What the interaction stage hands on (and logs): the three documents and the series behind them."""

    balance: dict[str, Any]
    admittance: dict[str, Any]
    transparency: dict[str, Any]
    recorded: BalanceTrack | None = None
    simulated: BalanceTrack | None = None
    sweep: tuple[dict[str, Any], ...] = ()
    assist: AssistTrack | None = None


def _track(
    model: Any, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, seat: np.ndarray, geometry: Any
) -> tuple[BalanceTrack, dict[str, Any]]:
    """Balance along one motion; NaN samples stay NaN (never in the JSON). A ZMP outside any physical range
    (:mod:`imupipe.balance.physical`) is reported with its cause under ``non_physical`` and counts neither as
    falling risk nor in the minimum margins."""
    ok = np.all(np.isfinite(q) & np.isfinite(qd) & np.isfinite(qdd), axis=1)
    n = t.size
    zmp, zmp_ct, com = np.full(n, np.nan), np.full(n, np.nan), np.full((n, 3), np.nan)
    nonphys = np.zeros(n, dtype=bool)
    intervals: list[dict[str, Any]] = []
    if ok.any():
        s = balance_series(model.pin_model, t[ok], q[ok], qd[ok], qdd[ok])
        zmp[ok], zmp_ct[ok], com[ok] = s.zmp_x_m, s.zmp_cart_table_x_m, s.com_m
        m_ok = support_margin(s.zmp_x_m, seat[ok], geometry)
        nonphys[ok] = nonphysical_mask(m_ok, s.vertical_force_fraction, geometry)
        intervals = nonphysical_intervals(t[ok], nonphys[ok], m_ok, s, geometry)
    margin = support_margin(zmp, seat, geometry)
    (lo_f, hi_f), (lo_s, hi_s) = geometry.interval(False), geometry.interval(True)
    track = BalanceTrack(
        t,
        com[:, 0],
        zmp,
        zmp_ct,
        np.where(seat, lo_s, lo_f),
        np.where(seat, hi_s, hi_f),
        margin,
        seat,
        geometry.margin_threshold_m,
        nonphys,
    )
    fin = np.isfinite(margin) & ~nonphys
    doc = {
        "samples": int(ok.sum()),
        "zmp_margin_min_m": finite_or_none(np.nanmin(margin[fin])) if fin.any() else None,
        "zmp_margin_min_off_seat_m": finite_or_none(np.nanmin(margin[~seat & fin]))
        if (~seat & fin).any()
        else None,
        "falling_risk_intervals": risk_intervals(
            t[ok], margin[ok], geometry.margin_threshold_m, exclude=nonphys[ok]
        ),
        "non_physical": {
            "samples": int(nonphys.sum()),
            "criterion": f"ZMP more than zmp_physical_limit_m = {geometry.zmp_physical_limit_m:g} m outside the"
            f" support, or a vertical ground force below min_vertical_force_fraction ="
            f" {geometry.min_vertical_force_fraction:g} of body weight",
            "intervals": intervals[:_MAX_LISTED],
            "intervals_total": len(intervals),
            "diagnosis": describe_nonphysical(intervals, int(ok.sum()), "this motion"),
        },
        "com_x_range_m": finite_range(com[:, 0]),
        "com_z_range_m": finite_range(com[:, 2]),
        "zmp_x_range_m": finite_range(zmp),
        "zmp_multibody_vs_cart_table_rms_m": finite_or_none(np.sqrt(np.nanmean((zmp - zmp_ct) ** 2)))
        if ok.any()
        else None,
        "seat_support_fraction": float(seat.mean()) if n else 0.0,
    }
    return track, doc


def _recorded(
    model: Any, angles: AnglesResult, phases: PhasesResult, geometry: SupportGeometry
) -> tuple[BalanceTrack, dict[str, Any], SeatContact]:
    """Balance along the recorded motion, the seat as support from the seated rests to their seat-off/on."""
    t = np.asarray(angles.time_s, dtype=float)
    q, qd, qdd = angles.stacked(JOINTS)
    rests = [(p.start_index, p.end_index) for p in phases.of_kind(PostureClass.SEATED)]
    hip = joint_height_m(model.pin_model, np.where(np.isfinite(q), q, 0.0), HIP)
    hip[~np.all(np.isfinite(q), axis=1)] = np.nan
    seat = seat_contact(t, hip, rests, geometry.seat_clearance_m)
    rested = np.zeros(t.size, dtype=bool)
    for a, b in rests:
        rested[a : b + 1] = True
    track, doc = _track(model, t, q, qd, qdd, seat.contact, geometry)
    doc["seated_fraction"] = float(rested.mean())
    doc["seat"] = {
        "criterion": f"{HIP} joint centre within seat_clearance_m of its seated-rest height (forward kinematics)",
        "clearance_m": geometry.seat_clearance_m,
        "rest_hip_height_m": [finite_or_none(r) for r in seat.reference_m],
        "seat_off_s": list(seat.seat_off_s),
        "seat_on_s": list(seat.seat_on_s),
    }
    return track, doc, seat


def _simulated(
    model: Any, sim: Any, status: tuple[str, str], seat_ref: float | None, geometry: SupportGeometry
) -> tuple[BalanceTrack | None, dict[str, Any]]:
    """The closed loop's balance; a reason instead when there is no usable simulation."""
    state, why = status
    if sim is None:
        reason = "no closed-loop simulation ran (control or simulation disabled, skipped or failed)"
        if state == "diverged":
            reason = f"the closed loop diverged before its first sample ({why})"
        return None, {"status": "none" if state != "diverged" else "diverged", "reason": reason}
    t = np.asarray(sim.t_s, dtype=float)
    q, qd = np.asarray(sim.q, dtype=float), np.asarray(sim.qd, dtype=float)
    if q.shape[1] != len(JOINTS) or t.size < 3:
        return None, {
            "status": state,
            "reason": f"needs >= 3 samples of the {len(JOINTS)} human4 joints (got {t.size} x {q.shape[1]})",
        }
    qdd = np.asarray(np.gradient(qd, t, axis=0))  # the plant's accelerations, by central differences
    if seat_ref is None:
        seat = np.zeros(t.size, dtype=bool)
    else:
        seat = seat_contact_free(
            joint_height_m(model.pin_model, np.nan_to_num(q), HIP), seat_ref, geometry.seat_clearance_m
        )
    track, doc = _track(model, t, q, qd, qdd, seat, geometry)
    doc = {
        "status": state,
        "duration_s": float(t[-1] - t[0]),
        "accelerations": "central differences of qd",
        **doc,
    }
    if state == "diverged":
        doc["reason"] = f"samples up to the divergence at {t[-1]:.3f} s ({why})"
        nonphys = doc["non_physical"]
        if nonphys["diagnosis"]:
            nonphys["diagnosis"] += (
                f"; the simulated closed loop diverged ({why}): these samples are the divergence's, not a balance"
                " finding about the controller's motion"
            )
    return track, doc


def balance_document(
    model: Any,
    angles: AnglesResult,
    phases: PhasesResult,
    sim: Any,
    sim_status: tuple[str, str],
    geometry: SupportGeometry,
) -> tuple[dict[str, Any], BalanceTrack | None, BalanceTrack | None, SeatContact | None]:
    """The contract's balance.json (top-level figures: the recorded motion; ``simulated``: the closed loop).

    Args:
        model: The planar model (balance needs the human4 joints).
        angles: The recorded angles.
        phases: The motion stage's phases (the seated rests).
        sim: The closed loop's result (``t_s``, ``q``, ``qd``), or None.
        sim_status: ``(status, reason)`` of the simulation (``("none", "")`` when none ran).
        geometry: The support polygon and the thresholds.

    Returns:
        balance.json, the recorded and simulated tracks (None where not computed) and the recorded seat contact.
    """
    doc: dict[str, Any] = {
        "support_polygon_m": {
            "standing": list(geometry.interval(False)),
            "seated": list(geometry.interval(True)),
            "axis": "x (anterior)",
        },
        "margin_threshold_m": geometry.margin_threshold_m,
    }
    names = list(model.joint_names)
    if names != list(JOINTS) or any(j not in angles.available for j in JOINTS):
        missing = [j for j in JOINTS if j not in angles.available]
        reason = f"needs the human4 joints {list(JOINTS)} (model {names}, missing {missing})"
        doc.update(
            {
                "zmp_margin_min_m": None,
                "falling_risk_intervals": [],
                "unavailable": reason,
                "simulated": {"status": "none", "reason": reason},
            }
        )
        return doc, None, None, None
    rec_track, rec, seat = _recorded(model, angles, phases, geometry)
    refs = [r for r in seat.reference_m if np.isfinite(r)]
    sim_track, simulated = _simulated(
        model, sim, sim_status, float(np.median(refs)) if refs else None, geometry
    )
    doc.update(
        {
            "zmp_margin_min_m": rec["zmp_margin_min_m"],
            "zmp_margin_min_standing_m": rec["zmp_margin_min_off_seat_m"],
            "falling_risk_intervals": rec.pop("falling_risk_intervals"),
            "seat": rec.pop("seat"),
            "recorded": rec,
            "simulated": simulated,
        }
    )
    return doc, rec_track, sim_track, seat


@dataclass(frozen=True)
class InteractionSettings:
    """Everything the interaction documents depend on besides the data (built from the config sections
    ``balance``, ``admittance``, ``transparency``, ``wearer``, ``assist`` and ``control``).

    Attributes:
        geometry: The support polygon and the thresholds.
        admittance: The admittance loop whose passivity is checked.
        transparency: The beta sweep's settings.
        wearer: The wearer as a torque source.
        assist: The variable admittance (eq. 4.34-4.39).
        kind: The phase kind the assisted loop follows (``control.phase``).
        shoulder_if_unmeasured_rad: The shoulder held without an arm sensor [rad] (as the control stage does).
    """

    geometry: SupportGeometry
    admittance: AdmittanceParams
    transparency: TransparencySettings
    wearer: WearerModel
    assist: AssistParams
    kind: str
    shoulder_if_unmeasured_rad: float


def interaction_documents(
    model: Any,
    angles: AnglesResult,
    phases: PhasesResult,
    settings: InteractionSettings,
    *,
    sim: Any = None,
    sim_status: tuple[str, str] = ("none", ""),
) -> InteractionArtifact:
    """balance.json, admittance.json and transparency.json, with the series behind them.

    Args:
        model: The planar model.
        angles: The recorded angles.
        phases: The motion stage's phases.
        settings: The settings of the three documents.
        sim: The simulation's closed-loop result (None when it diverged before its first sample or did not run).
        sim_status: ``(status, reason)`` of simulation.json (``completed`` or ``diverged``); ``("none", "")``
            when no simulation ran.
    """
    # The same held shoulder as the control stage when no arm sensor measured it (control.json held_joints).
    angles, held = hold_unmeasured_shoulder(angles, JOINTS, settings.shoulder_if_unmeasured_rad)
    bal, rec_track, sim_track, seat = balance_document(
        model, angles, phases, sim, sim_status, settings.geometry
    )
    if held:
        bal["held_joints"] = held_joints_json(held)
    transparency, loop, rows, assist = assisted_documents(
        model,
        angles,
        phases,
        seat,
        settings.kind,
        settings.transparency,
        settings.wearer,
        settings.assist,
        settings.geometry,
    )
    adm = {**admittance_report(settings.admittance), "loop": loop}
    return InteractionArtifact(bal, adm, transparency, rec_track, sim_track, rows, assist)
