"""Seated or standing, from physics, without a still standing window: the thigh's turn and the body's heights.

Assumption about the motion: the trial holds chair rises and sit-downs (or squats), each of which turns the thigh
by 70-100 deg about its mediolateral axis, between seated (thigh near horizontal) and standing (near vertical),
and lifts the thigh, trunk and arm sensors by 0.15-0.45 m. Nothing is assumed about pauses (a 5xSTS test turns
round standing without one), the arms, the pace or how the sensors are mounted. When the assumption is false (a
walking trial, a recording without a rise), the posture is *not established* and :attr:`Posture.reason` says why;
the caller then falls back to what the still windows tell, or refuses.

1. The thigh's sagittal angle in its own sensor frame, ``phi(t)``: the angle of the world vertical ``u = R^T e_z``
   (fused orientation: gravity is there on average even in fast movement) about the thigh's functional axis
   ``a`` (:func:`imupipe.kinematics.calibration.functional_axis` on the heading-free rate). Its sign and zero are
   arbitrary: they are what the calibration is to find.
2. Its range (1st to 99th percentile) must reach :data:`MIN_THIGH_TURN_RAD`. Samples within
   :data:`END_FRACTION` of the range from either end are *dwells* at that end (consecutive dwells at the same end
   merge: a movement that did not reach the other end); in each dwell the *key instant* is the extreme of
   ``phi``: full extension in a standing dwell, the deepest point of a sit. There the thigh's rate is zero and
   the body nearly at rest (in a 5xSTS turn-round every joint turns at < 0.1 rad/s).
3. Which end is standing: each movement between consecutive dwells (from the last quiet sample of one to the
   first of the next, :data:`QUIET_RATE_RAD_S`; at a turn-round, the key instant) lifts or lowers the body;
   :func:`imupipe.kinematics.heights.height_change_m` (acceleration in the world integrated twice, zero velocity at
   both ends) gives each sensor's height change, averaged over the sensors that move most (thigh, trunk, arm; not
   the shank, which rises ~2 cm). The end the body rises towards is standing when the median signed change is at
   least ``static_min_rise_m`` and :data:`MIN_AGREEMENT` of the movements agree.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import CalibrationError
from ..fusion.still import moving_average
from .calibration import functional_axis
from .heights import height_change_m
from .params import AnglesParams
from .rates import heading_free_rate, up_in_sensor
from .seatedness import PostureClass

#: Least turn of the thigh (1st to 99th percentile of its sagittal angle) that shows seated and standing [rad]:
#: a chair rise turns it by 70-100 deg (seated thigh ~ -1.45 rad, standing 0); 0.9 rad ~ 52 deg.
MIN_THIGH_TURN_RAD = 0.9
#: A sample dwells at an end of the thigh's range when it is within this fraction of the range from it [-].
END_FRACTION = 0.3
#: Fraction of the movements whose height change must agree with the decision [-].
MIN_AGREEMENT = 0.75
#: Longest movement between two key instants whose height change is trusted [s] (the double integration's error
#: grows with the square of the duration).
MAX_MOVEMENT_S = 10.0
#: The thigh is quiet where its sagittal rate (moving average over 0.1 s) is below this [rad/s]: the movement
#: between two dwells is integrated from the last quiet sample of the first to the first quiet sample of the
#: second (in a long rest, next to the movement; at a turn-round, the key instant itself).
QUIET_RATE_RAD_S = 0.1


@dataclass(frozen=True)
class Dwell:
    """A stay of the thigh at one end of its range.

    Attributes:
        start_index: First sample.
        stop_index: One past the last sample.
        key_index: The sample where the thigh's angle is most extreme (full extension / deepest sit).
        high: At the high end of ``phi`` (see :class:`Posture`).
    """

    start_index: int
    stop_index: int
    key_index: int
    high: bool


@dataclass(frozen=True)
class Movement:
    """The motion between the key instants of two consecutive dwells (one rise or one sit).

    Attributes:
        start_index: Last quiet sample (at rest) of the dwell it leaves, after its key instant.
        stop_index: First quiet sample of the dwell it reaches, before its key instant.
        towards_high: It ends at the high end of ``phi``.
        height_change_m: Sensor name -> its height change [m] (NaN when untrusted).
        combined_m: Mean height change of the deciding sensors [m] (NaN when none is finite).
    """

    start_index: int
    stop_index: int
    towards_high: bool
    height_change_m: dict[str, float]
    combined_m: float


@dataclass(frozen=True)
class Posture:
    """The posture of a trial from the thigh's turn and the body's heights (module docstring).

    Attributes:
        established: Whether seated and standing were told apart.
        reason: One line: how they were told apart, or why not.
        thigh_turn_rad: The thigh's range of sagittal angle [rad] (NaN without a thigh axis).
        high_is_standing: True when the high end of ``phi`` is standing, None when not established.
        dwells: The dwells in time order, alternating ends.
        movements: The movements between consecutive dwells.
        sensors: The sensors whose height changes decided.
        phi_rad: (N,) the thigh's sagittal angle in its sensor frame [rad] (arbitrary sign and zero; NaN where
            the orientation is invalid).
    """

    established: bool
    reason: str
    thigh_turn_rad: float = float("nan")
    high_is_standing: bool | None = None
    dwells: tuple[Dwell, ...] = ()
    movements: tuple[Movement, ...] = ()
    sensors: tuple[str, ...] = ()
    phi_rad: np.ndarray = field(default_factory=lambda: np.zeros(0), compare=False, repr=False)

    def standing(self, dwell: Dwell) -> bool:
        """Whether ``dwell`` is standing (only meaningful when established)."""
        return dwell.high == bool(self.high_is_standing)

    def standing_instants(self) -> tuple[int, ...]:
        """Key instants (full extension) of the standing dwells; empty when not established."""
        if not self.established:
            return ()
        return tuple(d.key_index for d in self.dwells if self.standing(d))

    def posture_of(self, start_index: int, stop_index: int) -> PostureClass:
        """``STANDING``, ``SEATED`` or ``UNKNOWN`` for the samples ``[start_index, stop_index)``: the end at
        which more than half of them dwell."""
        if not self.established:
            return PostureClass.UNKNOWN
        n = max(1, stop_index - start_index)
        for d in self.dwells:
            inside = min(stop_index, d.stop_index) - max(start_index, d.start_index)
            if inside > 0.5 * n:
                return PostureClass.STANDING if self.standing(d) else PostureClass.SEATED
        return PostureClass.UNKNOWN

    def transitions(self) -> tuple[tuple[str, int, int], ...]:
        """``(kind, start_index, stop_index)`` of every movement, kind ``sit_to_stand`` or ``stand_to_sit``;
        empty when not established."""
        if not self.established:
            return ()
        return tuple(
            (
                "sit_to_stand" if m.towards_high == self.high_is_standing else "stand_to_sit",
                m.start_index,
                m.stop_index,
            )
            for m in self.movements
        )

    def evidence(self, time_s: np.ndarray) -> dict[str, Any]:
        """JSON-ready summary (NaN where untrusted: pass it through :func:`imupipe.jsonsafe.json_ready`)."""
        t = np.asarray(time_s, dtype=float)
        out: dict[str, Any] = {
            "established": self.established,
            "reason": self.reason,
            "thigh_turn_deg": float(np.degrees(self.thigh_turn_rad)),
        }
        if self.established:
            out["standing_instants_s"] = [float(t[i]) for i in self.standing_instants()]
            out["movements"] = [
                {"kind": kind, "start_s": float(t[a]), "end_s": float(t[b]), "combined_m": m.combined_m}
                for (kind, a, b), m in zip(self.transitions(), self.movements, strict=True)
            ]
            out["sensors"] = list(self.sensors)
        return out


def thigh_sagittal_angle(
    world_from_sensor: Rotation,
    omega_in_sensor: np.ndarray,
    valid: np.ndarray,
    dt_s: float,
    params: AnglesParams,
) -> tuple[np.ndarray, np.ndarray]:
    """The thigh's sagittal angle ``phi`` (N,) [rad] in its own sensor frame and its functional axis (3,).

    Raises:
        CalibrationError: The thigh has no functional axis (no rotation, ambiguous).
    """
    rate = heading_free_rate(omega_in_sensor, world_from_sensor, valid)
    axis = functional_axis(rate, dt_s, "thigh", params).axis_in_sensor
    up = up_in_sensor(world_from_sensor, valid)
    mean = np.nanmean(up, axis=0)
    e1 = mean - (mean @ axis) * axis
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    return np.arctan2(up @ e2, up @ e1), axis


def _dwells(phi: np.ndarray, lo: float, hi: float) -> list[Dwell]:
    span = hi - lo
    label = np.zeros(phi.size, dtype=np.int8)  # +1 high end, -1 low end, 0 between (or invalid)
    label[phi >= hi - END_FRACTION * span] = 1
    label[phi <= lo + END_FRACTION * span] = -1
    edges = np.flatnonzero(np.diff(label)) + 1
    bounds = np.concatenate([[0], edges, [phi.size]])
    runs = [(int(a), int(b), int(label[a])) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if label[a]]
    merged: list[list[int]] = []
    for a, b, lab in runs:
        if merged and merged[-1][2] == lab:
            merged[-1][1] = b
        else:
            merged.append([a, b, lab])
    out = []
    for a, b, lab in merged:
        seg = phi[a:b]
        key = a + int(np.nanargmax(seg) if lab > 0 else np.nanargmin(seg))
        out.append(Dwell(a, b, key, lab > 0))
    return out


def _quiet(t: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """(N,) True where the thigh's smoothed sagittal rate is below :data:`QUIET_RATE_RAD_S`."""
    rate = np.abs(np.gradient(np.where(np.isfinite(phi), phi, np.nan), t))
    width = max(1, int(round(0.1 / float(np.median(np.diff(t))))))
    return moving_average(rate, width) < QUIET_RATE_RAD_S


def _movement_span(quiet: np.ndarray, d0: Dwell, d1: Dwell) -> tuple[int, int]:
    """From the last quiet sample of ``d0`` after its key instant to the first quiet sample of ``d1`` before its
    key instant (the key instants themselves where none is quiet)."""
    after = np.flatnonzero(quiet[d0.key_index : d0.stop_index])
    before = np.flatnonzero(quiet[d1.start_index : d1.key_index + 1])
    a = d0.key_index + int(after[-1]) if after.size else d0.key_index
    b = d1.start_index + int(before[0]) if before.size else d1.key_index
    return a, max(b, a + 2)


def establish_posture(
    time_s: np.ndarray,
    world_from_thigh_sensor: Rotation,
    omega_in_thigh_sensor: np.ndarray,
    thigh_valid: np.ndarray,
    vertical_acc_by_sensor: dict[str, np.ndarray],
    params: AnglesParams,
) -> Posture:
    """The trial's posture (module docstring).

    Args:
        time_s: (N,) common time base [s].
        world_from_thigh_sensor: (N,) fused orientation of the thigh sensor (identity where invalid).
        omega_in_thigh_sensor: (N, 3) its angular rate in its own frame [rad/s].
        thigh_valid: (N,) validity of its orientation.
        vertical_acc_by_sensor: Sensor name -> (N,) upward acceleration in the world [m/s^2]
            (:func:`imupipe.kinematics.heights.vertical_acceleration_in_world`).
        params: ``static_min_rise_m`` (least height change that counts) and the functional-axis thresholds.

    Returns:
        The posture; ``established`` False with the reason when the assumption does not hold.
    """
    t = np.asarray(time_s, dtype=float)
    dt_s = float(np.median(np.diff(t)))
    try:
        phi, _axis = thigh_sagittal_angle(
            world_from_thigh_sensor, omega_in_thigh_sensor, thigh_valid, dt_s, params
        )
    except CalibrationError as err:
        return Posture(False, f"no thigh axis to follow ({err})")
    lo, hi = (float(v) for v in np.nanpercentile(phi, [1.0, 99.0]))
    turn = hi - lo
    if turn < MIN_THIGH_TURN_RAD:
        return Posture(
            False,
            f"the thigh turns {np.degrees(turn):.0f} deg (a chair rise turns it 70-100 deg; need "
            f"{np.degrees(MIN_THIGH_TURN_RAD):.0f}): no sit-to-stand to tell seated from standing",
            turn,
            phi_rad=phi,
        )
    dwells = _dwells(np.where(np.isfinite(phi), phi, 0.5 * (lo + hi)), lo, hi)
    if len(dwells) < 2 or not vertical_acc_by_sensor:
        why = (
            "no accelerometer"
            if not vertical_acc_by_sensor
            else "the thigh never goes from one end to the other"
        )
        return Posture(
            False, f"{why}: seated and standing not told apart", turn, dwells=tuple(dwells), phi_rad=phi
        )
    quiet = _quiet(t, phi)
    spans = [_movement_span(quiet, d0, d1) for d0, d1 in zip(dwells[:-1], dwells[1:], strict=True)]
    heights: list[dict[str, float]] = []
    for a, b in spans:
        trusted = t[b] - t[a] <= MAX_MOVEMENT_S
        heights.append(
            {
                name: height_change_m(t, acc, a, b + 1) if trusted else float("nan")
                for name, acc in vertical_acc_by_sensor.items()
            }
        )
    mobility = {
        name: max((abs(h[name]) for h in heights if np.isfinite(h[name])), default=0.0)
        for name in vertical_acc_by_sensor
    }
    strongest = max(mobility.values())
    sensors = tuple(
        name for name in vertical_acc_by_sensor if strongest > 0 and mobility[name] >= 0.5 * strongest
    )
    movements = []
    for (a, b), d1, h in zip(spans, dwells[1:], heights, strict=True):
        values = [h[s] for s in sensors if np.isfinite(h[s])]
        combined = float(np.mean(values)) if values else float("nan")
        movements.append(Movement(a, b, d1.high, h, combined))
    signed = np.array([m.combined_m if m.towards_high else -m.combined_m for m in movements])
    signed = signed[np.isfinite(signed)]
    found = Posture(
        False, "", turn, dwells=tuple(dwells), movements=tuple(movements), sensors=sensors, phi_rad=phi
    )
    min_rise = params.static_min_rise_m
    if signed.size == 0 or strongest < min_rise:
        return replace(
            found,
            reason=f"the thigh turns {np.degrees(turn):.0f} deg but no sensor ({', '.join(vertical_acc_by_sensor)}) rises "
            f"by {min_rise:.2f} m between its turns (largest {strongest:.3f} m): seated and standing not told apart",
        )
    median = float(np.median(signed))
    agree = float(np.mean(np.sign(signed) * np.sign(median) * (np.abs(signed) >= min_rise) > 0))
    if abs(median) < min_rise or agree < MIN_AGREEMENT:
        return replace(
            found,
            reason=f"the thigh turns {np.degrees(turn):.0f} deg but the {', '.join(sensors)} sensors' height changes "
            f"between its turns disagree (median {abs(median):.2f} m towards one end, {agree:.0%} of "
            f"{signed.size} movements agree; need {min_rise:.2f} m and {MIN_AGREEMENT:.0%}): seated and standing "
            "not told apart",
        )
    high_standing = median > 0
    n_stand = sum(d.high == high_standing for d in dwells)
    return replace(
        found,
        established=True,
        reason=f"the thigh turns {np.degrees(turn):.0f} deg between {len(dwells) - n_stand} seated and {n_stand} standing "
        f"dwells; the {', '.join(sensors)} sensors rise {abs(median):.2f} m (median) towards standing in "
        f"{agree:.0%} of {signed.size} movements",
        high_is_standing=high_standing,
    )
