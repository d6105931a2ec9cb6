"""Posture of a recording from the legs' angles: the seatedness of every sample (pure functions on angles).

The seatedness is the one posture classifier's (:mod:`imupipe.kinematics.seatedness`, which also classifies a
single pose on the physical levels, :func:`~imupipe.kinematics.seatedness.classify_pose`), for the posture
coordinates j present (:func:`~imupipe.kinematics.seatedness.posture_coordinates`)::

    x_j = sign_j q_j                        (sign_j = sign of the contract's seated pose: seated x_j > 0)
    n_j = (x_j - L0_j) / (L1_j - L0_j)      (0 at the standing level L0_j, 1 at the seated level L1_j)
    s   = sum_j w_j n_j / sum_j w_j

Here the levels come from the recording itself (:func:`posture_levels`: the two classes of the values that split
their variance best, each class's median over its slow samples), so a constant calibration offset changes
nothing; the physics decides whether the split is a posture change at all (the levels must be at least
:data:`MIN_POSTURE_SPAN_RAD` apart, the thigh's verdict overruling the knee's) and which class is seated (the larger
``x``).

Two entry points serve every stage that needs a posture (issue 16):

* :func:`posture_signal` on a recording's angles (time series: the phases, and with them the seat's rests);
* :func:`~imupipe.kinematics.seatedness.classify_pose` on one pose against the physical levels (is a declared
  static pose seated or standing?).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from imupipe.kinematics.seatedness import SCORE_WEIGHT, SEATED_POSE_RAD, posture_coordinates

#: Smallest distance between a coordinate's standing and seated levels [rad] for them to be two postures: the
#: thigh turns ~1.45 rad from standing to a chair (>= 1.0 on a high stool) but walking swings it by < 0.5; the
#: knee likewise; the shank tilts 0.2-0.6 rad seated against a standing sway of +-0.05 (any other coordinate:
#: the shank's rule).
MIN_POSTURE_SPAN_RAD: dict[str, float] = {"thigh": 0.7, "knee": 0.8, "hip": 0.7, "shank": 0.12, "ankle": 0.12}
_DEFAULT_MIN_SPAN_RAD = 0.12
#: Samples turning slower than ``slow_rad_s`` each posture needs: a posture is held, if only at a turn-round.
MIN_HELD_SAMPLES = 3


@dataclass(frozen=True)
class PostureLevels:
    """One coordinate's two posture levels [rad, sign-aligned: seated > standing] and whether they are two
    postures (``span_rad >= min_span_rad``)."""

    name: str
    sign: float
    standing_rad: float
    seated_rad: float
    min_span_rad: float

    @property
    def span_rad(self) -> float:
        """Seated level minus standing level [rad]."""
        return self.seated_rad - self.standing_rad

    held: bool = True

    @property
    def ok(self) -> bool:
        """True when the levels were held and lie at least ``min_span_rad`` apart."""
        return bool(self.held and np.isfinite(self.span_rad) and self.span_rad >= self.min_span_rad)


@dataclass(frozen=True)
class PostureSignal:
    """Seatedness of every sample of a recording.

    Attributes:
        seatedness: (N,) 0 at the standing level, 1 at the seated level (module docstring); NaN where no posture
            coordinate has a sample.
        rate_per_s: (N,) its time derivative [1/s] from the angular rates.
        speed_rad_s: (N,) the largest |rate| [rad/s] of the posture coordinates (NaN where none).
        levels: The levels of every posture coordinate considered, usable or not.
        coordinates: The coordinates that vote (``levels`` that are ``ok``).
        reason: Why there is no posture signal (empty when there is one).
    """

    seatedness: np.ndarray
    rate_per_s: np.ndarray
    speed_rad_s: np.ndarray
    levels: tuple[PostureLevels, ...]
    coordinates: tuple[str, ...]
    reason: str = ""

    @property
    def ok(self) -> bool:
        """True when the signal was built (no reason against it)."""
        return not self.reason

    def to_json(self) -> dict[str, object]:
        """The signal as in ``phases.json``: its coordinates, their standing and seated levels [rad], the reason."""
        return {
            "coordinates": list(self.coordinates),
            "levels_rad": {
                lv.name: {
                    "standing": round(lv.sign * lv.standing_rad, 4),
                    "seated": round(lv.sign * lv.seated_rad, 4),
                }
                for lv in self.levels
            },
            **({"reason": self.reason} if self.reason else {}),
        }


def two_class_split(x: np.ndarray) -> float:
    """The threshold between the two classes of ``x`` (finite values) with the largest between-class variance
    (Otsu's criterion on the sorted values); NaN with fewer than two distinct values."""
    v = np.sort(np.asarray(x, dtype=float)[np.isfinite(x)])
    if v.size < 2 or v[0] == v[-1]:
        return float("nan")
    n = v.size
    k = np.arange(1, n)
    c = np.cumsum(v)[:-1]
    mu0 = c / k
    mu1 = (v.sum() - c) / (n - k)
    between = k * (n - k) * (mu0 - mu1) ** 2
    between[v[1:] == v[:-1]] = -1.0  # only split between distinct values
    i = int(np.argmax(between))
    return float(0.5 * (v[i] + v[i + 1]))


def posture_levels(name: str, q_rad: np.ndarray, qd_rad_s: np.ndarray, slow_rad_s: float) -> PostureLevels:
    """Standing and seated levels of one coordinate (module docstring).

    Args:
        name: Coordinate name (contract names carry their seated sign and minimum span).
        q_rad: (N,) angle [rad], NaN where missing.
        qd_rad_s: (N,) its rate [rad/s].
        slow_rad_s: Samples turning slower than this [rad/s] set the levels (the postures, not the movements).
    """
    sign = float(np.sign(SEATED_POSE_RAD.get(name, 1.0)))
    x = sign * np.asarray(q_rad, dtype=float)
    split = two_class_split(x)
    min_span = MIN_POSTURE_SPAN_RAD.get(name, _DEFAULT_MIN_SPAN_RAD)
    if not np.isfinite(split):
        return PostureLevels(name, sign, float("nan"), float("nan"), min_span)
    slow = np.abs(np.asarray(qd_rad_s, dtype=float)) < slow_rad_s
    out = []
    held = True
    for cls in (x < split, x >= split):
        cls = cls & np.isfinite(x)
        pick = cls & slow
        held &= bool(pick.sum() >= MIN_HELD_SAMPLES)
        out.append(float(np.median(x[pick] if pick.sum() >= MIN_HELD_SAMPLES else x[cls])))
    return PostureLevels(name, sign, out[0], out[1], min_span, held)


def posture_signal(
    q: Mapping[str, np.ndarray], qd: Mapping[str, np.ndarray], *, slow_rad_s: float
) -> PostureSignal:
    """Seatedness per sample from any subset of coordinates (module docstring).

    Args:
        q: Angles (N,) [rad] by coordinate name (contract names), NaN where missing.
        qd: Their rates (N,) [rad/s], same keys.
        slow_rad_s: Rate [rad/s] below which a sample counts for the levels (:func:`posture_levels`).

    Returns:
        The signal; ``reason`` says why there is none (no leg coordinate, or no two postures in the record).
    """
    names = posture_coordinates(tuple(q))
    n = next(iter(q.values())).size if q else 0
    empty = np.full(n, np.nan)
    if not names:
        return PostureSignal(
            empty, empty, empty, (), (), f"posture needs a thigh, knee or shank angle; got {sorted(q)}"
        )
    levels = tuple(posture_levels(k, q[k], qd[k], slow_rad_s) for k in names)
    usable = [lv for lv in levels if lv.ok]
    if usable and levels[0].name == "thigh" and not levels[0].ok:
        usable = []  # the strongest cue says no: walking flexes the knee by 60-70 deg, the thigh by < 35 deg
    if not usable and not any(lv.held for lv in levels):
        return PostureSignal(
            empty,
            empty,
            empty,
            levels,
            (),
            f"the legs never hold a posture: the {' and the '.join(lv.name for lv in levels)} never turn slower "
            f"than {slow_rad_s:g} rad/s in one of their two most distinct ranges",
        )
    if not usable:
        spans = ", ".join(f"{lv.name} {np.degrees(lv.span_rad):.0f} deg" for lv in levels)
        need = ", ".join(f"{lv.name} {np.degrees(lv.min_span_rad):.0f}" for lv in levels)
        return PostureSignal(
            empty,
            empty,
            empty,
            levels,
            (),
            f"no seated and standing postures in the record: the two most distinct levels differ by {spans} "
            f"(a rise from a chair turns them by at least {need} deg)",
        )
    if len(usable) >= 2:
        agree = _agreement(usable, q)
        if agree < 0.0:
            a, b = usable[0].name, usable[1].name
            return PostureSignal(
                empty,
                empty,
                empty,
                levels,
                (),
                f"the {a} and the {b} disagree about the posture (correlation {agree:.2f} of their seatedness "
                f"over the record; one of them reads seated when the other reads standing): a calibration sign or "
                "a seated pose taken for upright in the angles stage",
            )
    num = np.zeros(n)
    rate = np.zeros(n)
    den = np.zeros(n)
    speed = np.full(n, -np.inf)
    for lv in usable:
        x = lv.sign * np.asarray(q[lv.name], dtype=float)
        xd = lv.sign * np.asarray(qd[lv.name], dtype=float)
        ok = np.isfinite(x) & np.isfinite(xd)
        w = SCORE_WEIGHT.get(lv.name, 1.0)
        num[ok] += w * (x[ok] - lv.standing_rad) / lv.span_rad
        rate[ok] += w * xd[ok] / lv.span_rad
        den[ok] += w
        speed[ok] = np.maximum(speed[ok], np.abs(xd[ok]))
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(den > 0, num / den, np.nan)
        r = np.where(den > 0, rate / den, np.nan)
    return PostureSignal(s, r, np.where(den > 0, speed, np.nan), levels, tuple(lv.name for lv in usable))


def _agreement(levels: list[PostureLevels], q: Mapping[str, np.ndarray]) -> float:
    """Correlation of the first two coordinates' normalised seatedness over their common samples (1: they agree
    on every change of posture)."""
    a, b = levels[0], levels[1]
    xa = a.sign * np.asarray(q[a.name], dtype=float)
    xb = b.sign * np.asarray(q[b.name], dtype=float)
    ok = np.isfinite(xa) & np.isfinite(xb)
    if ok.sum() < 3 or np.std(xa[ok]) == 0 or np.std(xb[ok]) == 0:
        return 1.0
    return float(np.corrcoef(xa[ok], xb[ok])[0, 1])


def velocity_from_angles(time_s: np.ndarray, q_rad: np.ndarray, window_s: float = 0.2) -> np.ndarray:
    """Time derivative [rad/s] of an angle (N,) by a local quadratic (Savitzky-Golay) fit.

    NaN samples are bridged by linear interpolation for the fit and stay NaN in the output.
    """
    t = np.asarray(time_s, dtype=float)
    q = np.asarray(q_rad, dtype=float)
    ok = np.isfinite(q)
    out = np.full(q.shape, np.nan)
    if ok.sum() < 5:
        return out
    dt = float(np.median(np.diff(t)))
    filled = np.interp(t, t[ok], q[ok])
    win = max(5, int(round(window_s / dt)) | 1)
    win = min(win, (q.size - 1) | 1 if q.size % 2 == 0 else q.size)
    d = _savgol_quadratic_derivative(filled, win, dt)
    out[ok] = d[ok]
    return out


def _savgol_quadratic_derivative(x: np.ndarray, window: int, dt: float) -> np.ndarray:
    """``scipy.signal.savgol_filter(x, window, 2, deriv=1, delta=dt)`` (its default ``mode="interp"``).

    Written out because importing scipy.signal costs ~0.35 s in every process (a batch worker's start-up), and
    both parts are short: at the centre of a symmetric window the slope of the least-squares quadratic is that
    of the least-squares line, ``sum k x_k / (dt sum k^2)``; the first and last half-windows take the slope of
    the quadratic fitted to the first and last windows, as scipy's "interp" mode does.
    """
    m = window // 2
    k = np.arange(-m, m + 1, dtype=float)
    out = np.empty_like(x)
    out[m : x.size - m] = np.correlate(x, k / (dt * float(k @ k)), mode="valid")
    u = np.arange(window, dtype=float)
    c2, c1, _ = np.polyfit(u, x[:window], 2)
    out[:m] = (2.0 * c2 * u[:m] + c1) / dt
    c2, c1, _ = np.polyfit(u, x[x.size - window :], 2)
    out[x.size - m :] = (2.0 * c2 * u[window - m :] + c1) / dt
    return out
