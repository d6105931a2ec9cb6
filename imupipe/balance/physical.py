"""Where the ZMP leaves any physical range: a finding about the motion's numbers, not a falling risk.

The ZMP of :mod:`imupipe.balance.zmp` is the floor point about which the ground wrench that the motion needs has
no horizontal moment, ``x_zmp = c_x - (c_z c''_x + L'_Gy / m) / (c''_z + g)`` (seed 003 §4.1, app. A). A motion a
body makes on its feet keeps it under the feet or a little outside (a real loss of balance, the falling risk). It
lies metres off the feet only when

* the vertical ground force ``m (c''_z + g)`` nearly vanishes (near flight: the ZMP divides by it), or
* the CoM acceleration or the rate of angular momentum is beyond a body's (``x_zmp - c_x`` of one CoM height
  needs a horizontal CoM acceleration of about 1 g at one body weight) - e.g. a simulated closed loop that
  diverged, or accelerations differentiated from noisy angles.

Such samples (:func:`nonphysical_mask`) are reported in intervals with their cause in words and numbers
(:func:`nonphysical_intervals`) and left out of the falling risk and of the minimum margin.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from imupipe.constants import GRAVITY_MPS2

from .zmp import BalanceSeries, SupportGeometry


def nonphysical_mask(
    margin_m: np.ndarray, vertical_force_fraction: np.ndarray, geometry: SupportGeometry
) -> np.ndarray:
    """(N,) bool: the ZMP lies more than ``geometry.zmp_physical_limit_m`` outside the support (``margin_m`` [m],
    positive inside) or the vertical ground force is below ``min_vertical_force_fraction`` of body weight.
    Samples without a margin or a force (NaN: no data) are not flagged."""
    m = np.asarray(margin_m, dtype=float)
    f = np.asarray(vertical_force_fraction, dtype=float)
    with np.errstate(invalid="ignore"):
        beyond = m < -geometry.zmp_physical_limit_m
        flight = f < geometry.min_vertical_force_fraction
    return beyond | flight


def nonphysical_intervals(
    time_s: np.ndarray,
    mask: np.ndarray,
    margin_m: np.ndarray,
    series: BalanceSeries,
    geometry: SupportGeometry,
) -> list[dict[str, Any]]:
    """Maximal runs of ``mask`` (N,) with their figures and cause.

    Args:
        time_s: Sample times (N,) [s].
        mask: :func:`nonphysical_mask` (N,).
        margin_m: ZMP margin (N,) [m] (positive inside the support).
        series: The balance series on the same samples (CoM acceleration, d/dt of the angular momentum).
        geometry: The limits used.

    Returns:
        One dict per run: ``start_s``, ``end_s``, ``samples``, ``zmp_margin_min_m`` (None where undefined),
        ``min_vertical_force_fraction``, ``max_com_horizontal_acc_mps2``, ``max_abs_dL_nm`` and ``cause``.
    """
    t = np.asarray(time_s, dtype=float)
    bad = np.asarray(mask, dtype=bool)
    if not bad.any():
        return []
    m = np.asarray(margin_m, dtype=float)
    acc = np.asarray(series.com_acc_mps2, dtype=float)
    force = series.vertical_force_fraction
    dl = np.zeros(t.size) if series.dL_com_nms is None else np.asarray(series.dL_com_nms, float)[:, 1]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.astype(np.int8), [0]])))
    out = []
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        sl = slice(start, stop)
        margins = m[sl][np.isfinite(m[sl])]
        f_min = float(np.nanmin(force[sl])) if np.isfinite(force[sl]).any() else float("nan")
        ax = float(np.nanmax(np.abs(acc[sl, 0]))) if np.isfinite(acc[sl, 0]).any() else float("nan")
        dl_max = float(np.nanmax(np.abs(dl[sl]))) if np.isfinite(dl[sl]).any() else float("nan")
        worst = float(margins.min()) if margins.size else None
        out.append(
            {
                "start_s": float(t[start]),
                "end_s": float(t[stop - 1]),
                "samples": int(stop - start),
                "zmp_margin_min_m": worst,
                "min_vertical_force_fraction": _finite(f_min),
                "max_com_horizontal_acc_mps2": _finite(ax),
                "max_abs_dL_nm": _finite(dl_max),
                "cause": _cause(worst, f_min, ax, dl_max, series.mass_kg, geometry),
            }
        )
    return out


def describe_nonphysical(intervals: list[dict[str, Any]], n_samples: int, what: str) -> str | None:
    """One sentence on the non-physical samples of a motion (``what``, e.g. "the simulated motion"); None
    when there are none."""
    if not intervals:
        return None
    count = sum(int(i["samples"]) for i in intervals)
    worst = [i["zmp_margin_min_m"] for i in intervals if i["zmp_margin_min_m"] is not None]
    far = f", the ZMP up to {-min(worst):.3g} m outside the support" if worst and min(worst) < 0 else ""
    return (
        f"{count} of {n_samples} samples of {what} ({100.0 * count / max(n_samples, 1):.1f} %) are non-physical"
        f"{far}: {intervals[0]['cause']} (first at {intervals[0]['start_s']:.3f} s); they are left out of the"
        " falling risk and the minimum margin"
    )


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _cause(
    worst_margin_m: float | None,
    force_fraction_min: float,
    acc_x_max: float,
    dl_max: float,
    mass_kg: float,
    geometry: SupportGeometry,
) -> str:
    if np.isfinite(force_fraction_min) and force_fraction_min < geometry.min_vertical_force_fraction:
        acc = f"CoM vertical acceleration {GRAVITY_MPS2 * (force_fraction_min - 1.0):.3g} m/s^2"
        if force_fraction_min < 0.0:
            return (
                f"the vertical ground force would be {100.0 * force_fraction_min:.0f} % of body weight - the floor"
                f" pulling the body down ({acc}, beyond free fall): no ZMP exists"
            )
        return (
            f"the vertical ground force falls to {100.0 * force_fraction_min:.0f} % of body weight ({acc}, below"
            f" {100.0 * geometry.min_vertical_force_fraction:.0f} %): near flight, where the ZMP - a moment divided"
            " by that force - is undefined"
        )
    off = (
        f"the ZMP lies {-worst_margin_m:.3g} m outside the support"
        if worst_margin_m is not None
        else "the ZMP"
    )
    return (
        f"{off} (beyond {geometry.zmp_physical_limit_m:g} m): the CoM horizontal acceleration reaches"
        f" {acc_x_max:.3g} m/s^2 ({acc_x_max / GRAVITY_MPS2:.2g} g) and the rate of angular momentum"
        f" {dl_max:.3g} N m ({dl_max / (mass_kg * GRAVITY_MPS2):.2g} m x body weight), more than a body on its"
        " feet produces"
    )
