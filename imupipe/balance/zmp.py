"""Centre of mass, zero-moment point and the support polygon in the sagittal plane (seed 003 §4.1, app. A).

World frame per the contract: x forward, z up, gravity -9.81 m/s^2 along z, the foot fixed with the ankle at
the origin. The multibody ZMP follows from the rate of change of momentum: the ground must supply
``f = m (c'' - g)`` and, about the origin, ``n = L'_G + m c x (c'' - g)`` (L_G: angular momentum about the CoM);
the ZMP is the floor point about which the horizontal moment of the ground wrench vanishes::

    x_zmp = c_x - (c_z c''_x + L'_Gy / m) / (c''_z + 9.81)

The cart-table approximation (eq. 4.3, A19) drops L'_G and c''_z: ``x_zmp = c_x - c_z c''_x / g``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imupipe.constants import GRAVITY_MPS2
from imupipe.errors import ConfigError


def zmp_multibody_x(
    com_m: np.ndarray, com_acc_mps2: np.ndarray, dL_com_nms: np.ndarray, mass_kg: float
) -> np.ndarray:
    """Sagittal ZMP [m] from CoM position (N, 3), CoM acceleration (N, 3) and d/dt of the angular momentum about
    the CoM (N, 3), all in the world frame. NaN where the vertical ground force would vanish (flight)."""
    c, a, dl = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (com_m, com_acc_mps2, dL_com_nms))
    fz = a[:, 2] + GRAVITY_MPS2
    with np.errstate(divide="ignore", invalid="ignore"):
        out = c[:, 0] - (c[:, 2] * a[:, 0] + dl[:, 1] / mass_kg) / fz
    return np.where(fz > 1e-6, out, np.nan)


def zmp_cart_table_x(com_m: np.ndarray, com_acc_mps2: np.ndarray) -> np.ndarray:
    """Sagittal ZMP [m] of the cart-table model (seed 003 eq. 4.3 / A19)."""
    c, a = np.atleast_2d(com_m), np.atleast_2d(com_acc_mps2)
    return c[:, 0] - c[:, 2] * a[:, 0] / GRAVITY_MPS2


@dataclass(frozen=True)
class SupportGeometry:
    """Foot and seat geometry in the sagittal plane, relative to the ankle [m].

    Attributes:
        heel_m: Distance from the ankle back to the heel (> 0).
        toe_m: Distance from the ankle forward to the toe tip (> 0).
        seat_front_m: x of the front edge of the seat (negative: behind the ankle).
        seat_depth_m: Depth of the seat contact behind its front edge (> 0).
        margin_threshold_m: Margins below this are reported as falling risk.
        seat_clearance_m: Rise of the hip joint centre above its seated height at which the seat stops bearing
            load (:mod:`imupipe.balance.seat`).
        zmp_physical_limit_m: A ZMP farther than this outside the support is not a body's on its feet
            (:mod:`imupipe.balance.physical`): flagged non-physical with its cause, not counted as falling risk.
            1 m, about the CoM height: that far out needs a horizontal CoM acceleration of about 1 g.
        min_vertical_force_fraction: Vertical ground force per body weight below which the ZMP (a moment
            divided by that force) is undefined - near flight: non-physical too [-].
    """

    heel_m: float = 0.06
    toe_m: float = 0.20
    seat_front_m: float = -0.25
    seat_depth_m: float = 0.35
    margin_threshold_m: float = 0.02
    seat_clearance_m: float = 0.02
    zmp_physical_limit_m: float = 1.0
    min_vertical_force_fraction: float = 0.1

    def __post_init__(self) -> None:
        if self.heel_m <= 0 or self.toe_m <= 0 or self.seat_depth_m <= 0 or self.seat_clearance_m <= 0:
            raise ConfigError("balance: heel_m, toe_m, seat_depth_m and seat_clearance_m must be > 0")
        if not self.zmp_physical_limit_m > 0 or not 0 <= self.min_vertical_force_fraction < 1:
            raise ConfigError(
                "balance: zmp_physical_limit_m must be > 0 and min_vertical_force_fraction in [0, 1)"
            )

    def interval(self, seated: bool) -> tuple[float, float]:
        """The support interval [x_min, x_max] (the polygon's sagittal extent), with the seat while seated."""
        lo, hi = -self.heel_m, self.toe_m
        if seated:
            lo = min(lo, self.seat_front_m - self.seat_depth_m)
            hi = max(hi, self.seat_front_m)
        return lo, hi


def support_margin(zmp_x_m: np.ndarray, seated: np.ndarray, geometry: SupportGeometry) -> np.ndarray:
    """Signed distance [m] from the ZMP to the nearest edge of the support interval (positive inside)."""
    z = np.asarray(zmp_x_m, dtype=float)
    seated = np.broadcast_to(np.asarray(seated, dtype=bool), z.shape)
    lo_f, hi_f = geometry.interval(False)
    lo_s, hi_s = geometry.interval(True)
    lo = np.where(seated, lo_s, lo_f)
    hi = np.where(seated, hi_s, hi_f)
    return np.minimum(z - lo, hi - z)


def risk_intervals(
    time_s: np.ndarray, margin_m: np.ndarray, threshold_m: float, exclude: np.ndarray | None = None
) -> list[dict[str, object]]:
    """Maximal runs where the margin is below ``threshold_m`` (or undefined): start, end, minimum margin.

    ``exclude`` (N,) bool: samples that are no balance finding (a non-physical ZMP,
    :mod:`imupipe.balance.physical`): never risk, and they end a run."""
    t = np.asarray(time_s, dtype=float)
    m = np.asarray(margin_m, dtype=float)
    bad = ~(m >= threshold_m)
    if exclude is not None:
        bad &= ~np.asarray(exclude, dtype=bool)
    out: list[dict[str, object]] = []
    if not bad.any():
        return out
    edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.astype(np.int8), [0]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        seg = m[start:stop]
        finite = seg[np.isfinite(seg)]
        out.append(
            {
                "start_s": float(t[start]),
                "end_s": float(t[stop - 1]),
                "min_margin_m": float(finite.min()) if finite.size else None,
                "outside_support": bool(np.any(~(seg >= 0.0))),
            }
        )
    return out


@dataclass(frozen=True)
class BalanceSeries:
    """CoM and ZMP along a motion; arrays (N,) or (N, 3), world frame, SI."""

    time_s: np.ndarray
    com_m: np.ndarray
    com_vel_mps: np.ndarray
    com_acc_mps2: np.ndarray
    zmp_x_m: np.ndarray
    zmp_cart_table_x_m: np.ndarray
    mass_kg: float
    dL_com_nms: np.ndarray | None = None

    @property
    def vertical_force_fraction(self) -> np.ndarray:
        """Vertical ground force per body weight, ``(c''_z + g) / g`` (N,) [-] (0: free fall, 1: static)."""
        return (np.asarray(self.com_acc_mps2, dtype=float)[:, 2] + GRAVITY_MPS2) / GRAVITY_MPS2


def balance_series(
    pin_model: object, time_s: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> BalanceSeries:
    """CoM (Pinocchio ``centerOfMass`` with velocity and acceleration) and both ZMPs along (q, q', q'') (N, n)."""
    import pinocchio as pin

    data = pin_model.createData()  # type: ignore[attr-defined]
    n = len(time_s)
    com, vcom, acom, dl = (np.zeros((n, 3)) for _ in range(4))
    for k in range(n):
        pin.centerOfMass(pin_model, data, q[k], qd[k], qdd[k])
        com[k], vcom[k], acom[k] = data.com[0], data.vcom[0], data.acom[0]
        pin.computeCentroidalMomentumTimeVariation(pin_model, data, q[k], qd[k], qdd[k])
        dl[k] = data.dhg.angular
    mass = float(pin.computeTotalMass(pin_model))
    return BalanceSeries(
        np.asarray(time_s, dtype=float),
        com,
        vcom,
        acom,
        zmp_multibody_x(com, acom, dl, mass),
        zmp_cart_table_x(com, acom),
        mass,
        dl,
    )
