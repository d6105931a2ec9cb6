"""``log_interaction(rec, artifact)``: the balance series, the beta sweep and the admittance loop, in columns.

Entity paths from :mod:`imupipe.viz.paths`; bulk series with ``send_columns`` (see :mod:`imupipe.viz.log`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from imupipe.viz import paths
from imupipe.viz.log import _scalars

_METRICS = ("tracking_rms_deg", "interaction_rms_nm", "corrective_rms_nm", "zmp_margin_min_m")


def log_balance(rec: Any, track: Any, motion: str, timeline: str) -> None:
    """CoM x, both ZMPs, the support interval [m], the margin [m] and the risk flag (1: below the threshold)."""
    t = np.asarray(track.time_s, dtype=float)
    _scalars(rec, paths.balance(motion, "com"), t, track.com_x_m, ["CoM x"], timeline)
    _scalars(
        rec,
        paths.balance(motion, "zmp"),
        t,
        np.column_stack([track.zmp_x_m, track.zmp_cart_table_x_m]),
        ["ZMP multibody", "ZMP cart-table"],
        timeline,
    )
    _scalars(
        rec,
        paths.balance(motion, "support"),
        t,
        np.column_stack([track.support_lo_m, track.support_hi_m]),
        ["support min", "support max"],
        timeline,
    )
    _scalars(rec, paths.balance(motion, "margin"), t, track.margin_m, ["margin"], timeline)
    _scalars(rec, paths.balance(motion, "risk"), t, track.risk.astype(float), ["falling risk"], timeline)


def log_beta_sweep(rec: Any, rows: tuple[dict[str, Any], ...] | list[dict[str, Any]]) -> None:
    """One series per metric against beta (``beta_permille`` sequence timeline); None logs as NaN."""
    import rerun as rr

    if not rows:
        return
    seq = np.array([int(round(1000 * r["beta"])) for r in rows], dtype=np.int64)
    for metric in _METRICS:
        v = np.array([np.nan if r.get(metric) is None else r[metric] for r in rows], dtype=float)
        rec.send_columns(
            paths.beta_metric(metric),
            indexes=[rr.TimeColumn(paths.BETA, sequence=seq)],
            columns=rr.Scalars.columns(scalars=v),
        )
        rec.log(paths.beta_metric(metric), rr.SeriesPoints(names=[metric]), static=True)


def log_assist(rec: Any, track: Any) -> None:
    """The admittance loop: deviation dq [rad], corrective and wearer torque [N m] per joint."""
    for i, joint in enumerate(track.joints):
        for quantity, arr in (
            ("dq", track.dq_rad),
            ("corrective", track.corrective_nm),
            ("wearer", track.wearer_nm),
        ):
            _scalars(
                rec,
                paths.assist(quantity, joint),
                track.time_s,
                arr[:, i],
                [f"{quantity} {joint}"],
                paths.ASSIST_TIME,
            )


def log_interaction(rec: Any, art: Any) -> None:
    """Log the interaction artifact (recorded and simulated balance, admittance, transparency) to rerun."""
    if art.recorded is not None:
        log_balance(rec, art.recorded, "recorded", paths.TIME)
    if art.simulated is not None:
        log_balance(rec, art.simulated, "simulated", paths.SIM_TIME)
    log_beta_sweep(rec, art.sweep)
    if art.assist is not None:
        log_assist(rec, art.assist)
