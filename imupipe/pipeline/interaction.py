"""balance.json and admittance.json: the seed-003 checks written beside the model (recorded motion).

Balance: CoM and both ZMPs (multibody, cart-table) of the human4 model along the recorded joint angles, the
support polygon from ``[balance]`` (the seat counts as support while seated), the minimum margin and the
falling-risk intervals. Admittance: the passivity conditions of the ``[admittance]`` loop and the independent
positive-real check.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from imupipe.config import Config
from imupipe.conventions import JOINTS
from imupipe.io.atomic import write_json
from imupipe.pipeline.params import params_from

BALANCE = "balance.json"
ADMITTANCE = "admittance.json"


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def balance_document(model: Any, angles: Any, motion: Any, cfg: Config) -> dict[str, Any]:
    """The contract's balance.json for the recorded motion (``simulated`` is reported by the simulation)."""
    from imupipe.balance.zmp import SupportGeometry, balance_series, risk_intervals, support_margin

    geometry = params_from(cfg.balance, SupportGeometry)
    lo_f, hi_f = geometry.interval(False)
    lo_s, hi_s = geometry.interval(True)
    doc: dict[str, Any] = {
        "support_polygon_m": {"standing": [lo_f, hi_f], "seated": [lo_s, hi_s], "axis": "x (anterior)"},
        "margin_threshold_m": geometry.margin_threshold_m,
    }
    names = list(model.joint_names)
    if names != list(JOINTS) or any(j not in angles.available for j in JOINTS):
        missing = [j for j in JOINTS if j not in angles.available]
        doc.update({"zmp_margin_min_m": None, "falling_risk_intervals": [],
                    "unavailable": f"needs the human4 joints {list(JOINTS)} (model {names}, missing {missing})"})
        return doc
    t = np.asarray(angles.time_s, dtype=float)
    q, qd, qdd = angles.stacked(JOINTS)
    ok = np.all(np.isfinite(q) & np.isfinite(qd) & np.isfinite(qdd), axis=1)
    seated = np.zeros(t.size, dtype=bool)
    for p in motion.phases.of_kind("seated"):
        seated[p.start_index : p.end_index + 1] = True
    zmp = np.full(t.size, np.nan)
    zmp_ct = np.full(t.size, np.nan)
    com = np.full((t.size, 3), np.nan)
    if ok.any():
        s = balance_series(model.pin_model, t[ok], q[ok], qd[ok], qdd[ok])
        zmp[ok], zmp_ct[ok], com[ok] = s.zmp_x_m, s.zmp_cart_table_x_m, s.com_m
    margin = support_margin(zmp, seated, geometry)
    standing = ok & ~seated
    risk = risk_intervals(t[ok], margin[ok], geometry.margin_threshold_m)
    doc.update({
        "zmp_margin_min_m": _finite(np.nanmin(margin)) if np.isfinite(margin).any() else None,
        "zmp_margin_min_standing_m": _finite(np.nanmin(margin[standing])) if standing.any() else None,
        "falling_risk_intervals": risk,
        "recorded": {
            "samples": int(ok.sum()),
            "com_x_range_m": [_finite(np.nanmin(com[:, 0])), _finite(np.nanmax(com[:, 0]))],
            "com_z_range_m": [_finite(np.nanmin(com[:, 2])), _finite(np.nanmax(com[:, 2]))],
            "zmp_x_range_m": [_finite(np.nanmin(zmp)), _finite(np.nanmax(zmp))],
            "zmp_multibody_vs_cart_table_rms_m": _finite(float(np.sqrt(np.nanmean((zmp - zmp_ct) ** 2)))),
            "seated_fraction": float(seated.mean()),
        },
    })
    return doc


def admittance_document(cfg: Config) -> dict[str, Any]:
    """The contract's admittance.json: ``parameters``, ``conditions`` with each value, ``passive``."""
    from imupipe.balance.admittance import AdmittanceParams, admittance_report

    return admittance_report(params_from(cfg.admittance, AdmittanceParams))


def write_interaction(model: Any, angles: Any, motion: Any, cfg: Config, out_dir: Path) -> tuple[dict, dict]:
    bal = balance_document(model, angles, motion, cfg)
    adm = admittance_document(cfg)
    write_json(out_dir / BALANCE, bal)
    write_json(out_dir / ADMITTANCE, adm)
    return bal, adm
