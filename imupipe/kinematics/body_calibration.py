"""Calibrate every sensor of a body: the axes, their signs from physics (:mod:`.signs`), borrowed axes.

Order of the signs:

1. shank, thigh, trunk by the anatomy of a chair rise (:func:`.signs.sign_from_anatomy`), judged on the angle from
   upright: from the static reference, or from the posture's upright instants when the declared static pose is
   not upright (:mod:`.posture`).
2. Cross-check in a shared heading (9-axis fusion): the mediolateral axes of these segments must point the same
   way in the world. A segment whose axis is opposite (~180 deg) to two others that agree with each other is
   flipped (the heading evidence outvotes its anatomy rule); with only two segments in contradiction, the one
   with the weaker rule (shank < trunk < thigh) is refused. When no two segments agree, the headings are not
   shared after all (a 6-axis trial declared 9-axis, a disturbed field) and are not used.
3. The arm (no anatomy of its own: it hangs, swings forward, pushes on the thighs or the armrests): the shared
   heading of a calibrated neighbour (trunk, thigh, shank) when the headings passed step 2; else the forward
   travel of the rises and sit-downs (:func:`.signs.sign_from_forward_displacement`, 6-axis included); the two are
   cross-checked when both decide. Only without accelerometers or posture does it fall back to the correlation
   with the trunk's rate (:func:`.signs.sign_from_rate_correlation`, which assumes the arm is carried).
   The trunk's anatomy is cross-checked by its forward travel in the same way.

A segment that barely rotates (the arm of a subject with arms crossed) has no functional axis of its own. Its
mediolateral axis is then *transported* from a functionally calibrated neighbour through the static pose:
``ml_in_B = mean_k(B_from_world_k * world_from_A_k) ml_in_A`` over the static window. This uses the two sensors'
fused headings: with a magnetometer (9-axis) they share magnetic north and disagree by a few degrees
(fusion-anchors.md); an axis error about the vertical changes the sagittal angle only to second order, and a
barely rotating segment's angle hardly depends on its axis at all. Without one (6-axis) the headings differ by
anything (65-141 deg seen on synthetic trials), so the transported axis is wrong by as much, sign included:
the segment is then refused with the reason (``shared_heading_segments``).
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import SEGMENTS
from ..errors import CalibrationError
from ..fusion.still import moving_average
from .calibration import (
    Candidate,
    SensorCalibration,
    anatomy_decision,
    candidate_calibration,
    finish_calibration,
    sagittal_rate,
    with_reference,
)
from .params import AnglesParams
from .posture import Posture
from .rates import heading_free_rate
from .reference import (
    UPRIGHT_INSTANTS,
    StaticWindow,
    instants_window,
    own_instants,
    upright_half_width,
    vertical_in_sensor,
)
from .signs import (
    AGREE_RAD,
    SignDecision,
    heading_offset_rad,
    sign_from_forward_displacement,
    sign_from_rate_correlation,
    sign_from_shared_heading,
)

#: Where to borrow a mediolateral axis from, nearest in the chain first.
BORROW_ORDER: dict[str, tuple[str, ...]] = {
    "shank": ("thigh", "trunk", "arm"),
    "thigh": ("shank", "trunk", "arm"),
    "trunk": ("thigh", "arm", "shank"),
    "arm": ("trunk", "thigh", "shank"),
}
#: Anatomy rules from the most to the least reliable: the thigh turns ~90 deg one way, the trunk leans forward
#: 20-50 deg, the shank leans forward 10-25 deg.
ANATOMY_PRECEDENCE: tuple[str, ...] = ("thigh", "trunk", "shank")
#: Neighbours whose world axis decides the arm's sign, nearest first.
ARM_REFERENCES: tuple[str, ...] = ("trunk", "thigh", "shank")
#: A segment whose declared static pose is within this of upright has its sign judged on the static pose [rad].
UPRIGHT_POSE_RAD = 0.05
#: How far from the thigh's upright instant a segment's own turn at full extension is looked for [s].
OWN_TURN_SEARCH_S = 0.3


@dataclass(frozen=True)
class BodyInputs:
    """Everything :func:`calibrate_body` reads, per segment with a sensor.

    Attributes:
        time_s: (N,) time [s].
        rot: Segment -> (N,) world_from_sensor (identity where invalid).
        ok: Segment -> (N,) validity of the orientation.
        omega: Segment -> (N, 3) angular rate in the sensor frame [rad/s].
        device_ids: Segment -> device ID, for the report.
        shared_heading_segments: Segments whose fused heading refers to the common (magnetic) north; None = all.
        acc_in_world: Segment -> (N, 3) acceleration of the sensor in its world frame [m/s^2] (empty: none).
        posture: The trial's posture (:mod:`.posture`), or None.
    """

    time_s: np.ndarray
    rot: dict[str, Rotation]
    ok: dict[str, np.ndarray]
    omega: dict[str, np.ndarray]
    device_ids: dict[str, str] = field(default_factory=dict)
    shared_heading_segments: Collection[str] | None = None
    acc_in_world: dict[str, np.ndarray] = field(default_factory=dict)
    posture: Posture | None = None

    @property
    def shared(self) -> set[str]:
        """Segments whose sensors share one heading (9-axis fusion): all of them unless given."""
        return set(self.rot) if self.shared_heading_segments is None else set(self.shared_heading_segments)

    def ml_in_world(self, seg: str, axis_in_sensor: np.ndarray) -> np.ndarray:
        """(N, 3) an axis of ``seg``'s sensor in the world; NaN where invalid."""
        out = self.rot[seg].apply(axis_in_sensor)
        out[~self.ok[seg]] = np.nan
        return out

    def transitions(self) -> tuple[tuple[str, int, int], ...]:
        """The posture's turns ``(kind, start_index, end_index)``; none without a posture."""
        return self.posture.transitions() if self.posture is not None else ()


def transport_axis(
    world_from_a: Rotation,
    world_from_b: Rotation,
    ok: np.ndarray,
    window: StaticWindow,
    axis_in_a: np.ndarray,
) -> np.ndarray:
    """An axis given in sensor A's frame, expressed in sensor B's frame through the static pose.

    Args:
        world_from_a: (N,) orientations of sensor A in the world.
        world_from_b: (N,) orientations of sensor B in the world.
        ok: (N,) True where both are valid.
        window: The static reference (mean relative rotation over its valid samples).
        axis_in_a: (3,) the axis in A's frame.
    """
    sel = window.selection()
    use = ok[sel]
    if not use.any():
        raise CalibrationError("static pose: no sample where both sensors are valid to transport an axis")
    b_from_a = (world_from_b[sel][use].inv() * world_from_a[sel][use]).mean()
    return b_from_a.apply(axis_in_a)


def _upright_vertical(
    seg: str, body: BodyInputs, window: StaticWindow, params: AnglesParams, upright: StaticWindow | None
) -> np.ndarray | None:
    """The sensor's vertical when upright, for the sign, when the declared static pose of ``seg`` is not upright."""
    if (
        upright is None
        or abs(params.static_pose_rad[("shank", "thigh", "trunk", "arm").index(seg)]) <= UPRIGHT_POSE_RAD
    ):
        return None
    return vertical_in_sensor(body.rot[seg], upright, body.ok[seg])[0]


def _at_own_instants(body: BodyInputs, cand: Candidate, window: StaticWindow) -> Candidate:
    """The candidate's vertical at the segment's own full extension next to each of the thigh's upright instants
    (where its sagittal rate turns, within :data:`OWN_TURN_SEARCH_S`): an arm swinging forward in the rise is back
    at the trunk a moment after the thigh's extension."""
    seg = cand.segment
    rate = heading_free_rate(body.omega[seg], body.rot[seg], body.ok[seg]) @ cand.axis.axis_in_sensor
    width = max(1, int(round(0.05 / float(np.median(np.diff(body.time_s))))))
    moved = own_instants(body.time_s, moving_average(rate, width), _centres(window), OWN_TURN_SEARCH_S)
    own = instants_window(body.time_s, moved, upright_half_width(body.time_s), UPRIGHT_INSTANTS)
    return with_reference(cand, body.rot[seg], own, body.ok[seg])


def _centres(window: StaticWindow) -> tuple[int, ...]:
    """The instants of an upright-instants reference: the middle sample of each run of consecutive samples."""
    runs = np.split(np.asarray(window.samples), np.flatnonzero(np.diff(window.samples) > 1) + 1)
    return tuple(int(r[len(r) // 2]) for r in runs if r.size)


def _cross_check_headings(
    body: BodyInputs,
    cands: dict[str, Candidate],
    signs: dict[str, SignDecision],
    failed: dict[str, CalibrationError],
) -> bool:
    """Step 2 of the module docstring on the anatomy-signed segments; returns whether the headings are shared."""
    segs = [s for s in ANATOMY_PRECEDENCE if s in signs and s in body.shared]
    axes = {s: body.ml_in_world(s, cands[s].ml_in_sensor * (-1.0 if signs[s].flip else 1.0)) for s in segs}
    offset = {(a, b): heading_offset_rad(axes[a], axes[b]) for a in segs for b in segs if a != b}
    agree = {s: [o for o in segs if o != s and abs(offset[(o, s)]) <= AGREE_RAD] for s in segs}
    oppose = {s: [o for o in segs if o != s and abs(offset[(o, s)]) >= np.pi - AGREE_RAD] for s in segs}
    evidenced = any(agree[s] for s in segs)
    if not evidenced and len(segs) != 2:
        return len(segs) < 2
    for s in reversed(segs):  # weakest rule first
        if not oppose[s] or agree[s]:
            continue
        deg = ", ".join(f"{o}'s ({np.degrees(offset[(o, s)]):+.0f} deg)" for o in oppose[s])
        if len(oppose[s]) >= 2 and all(b in agree[a] for a in oppose[s] for b in oppose[s] if a != b):
            signs[s] = SignDecision(
                not signs[s].flip,
                f"shared heading: its axis was opposite the {deg} (anatomy: {signs[s].rule})",
            )
        elif len(oppose[s]) == 1 and segs.index(oppose[s][0]) < segs.index(s):
            failed[s] = CalibrationError(
                f"{s}: sign contradicted: {signs.pop(s).rule}, but its mediolateral axis points opposite the {deg} "
                "in the shared (magnetic) heading; check which sensor is on which segment"
            )
            return False
    return evidenced


def _displacement(seg: str, body: BodyInputs, axis_in_sensor: np.ndarray) -> SignDecision | None:
    """The forward-travel decision for ``seg``, or None when it has no accelerometer, no posture or no verdict."""
    if seg not in body.acc_in_world or not body.transitions():
        return None
    try:
        return sign_from_forward_displacement(
            seg,
            body.time_s,
            body.ml_in_world(seg, axis_in_sensor),
            body.acc_in_world[seg],
            body.transitions(),
        )
    except CalibrationError:
        return None


def _arm_sign(
    body: BodyInputs,
    cand: Candidate,
    cal: dict[str, SensorCalibration],
    shared_ok: bool,
    params: AnglesParams,
) -> SignDecision:
    """Step 3 of the module docstring.

    Raises:
        CalibrationError: No rule decides, or two rules contradict each other.
    """
    by_travel = _displacement("arm", body, cand.ml_in_sensor)
    ref = next((s for s in ARM_REFERENCES if s in cal and {s, "arm"} <= body.shared), None)
    if shared_ok and ref is not None:
        try:
            heading = sign_from_shared_heading(
                "arm",
                body.ml_in_world("arm", cand.ml_in_sensor),
                (ref, body.ml_in_world(ref, cal[ref].ml_axis_in_sensor)),
            )
        except CalibrationError:
            heading = None
        if heading is not None:
            if by_travel is not None and by_travel.flip != heading.flip:
                raise CalibrationError(
                    f"arm: sign contradicted: {heading.rule}, but {by_travel.rule} says the opposite; check the "
                    "sensor mapping"
                )
            return heading
    if by_travel is not None:
        return by_travel
    if "trunk" in cal:
        rate = sagittal_rate(body.omega["trunk"], cal["trunk"].ml_axis_in_sensor)
        reference = ("trunk", np.where(body.ok["trunk"], rate, np.nan))
        own = np.where(body.ok["arm"], sagittal_rate(body.omega["arm"], cand.ml_in_sensor), np.nan)
        flip, corr = sign_from_rate_correlation("arm", own, reference, params.moving_rate_min_rad_s)
        return SignDecision(
            flip,
            f"sagittal rate correlates with trunk ({abs(corr):+.2f}; assumes the arm is carried by the trunk)",
        )
    raise CalibrationError(
        "arm: sign undecided: no shared heading with a calibrated neighbour, no rise or sit-down with an "
        "accelerometer to show its forward travel, and no trunk sensor"
    )


def calibrate_body(
    body: BodyInputs, window: StaticWindow, params: AnglesParams, upright: StaticWindow | None = None
) -> tuple[dict[str, SensorCalibration], dict[str, str], list[str]]:
    """Calibrate every segment with a sensor (module docstring), then borrow axes for segments that did not
    rotate enough or had no dominant axis (``borrow_axis``), between segments whose headings are shared.

    Args:
        body: The sensors' orientations, rates and accelerations, and the posture.
        window: Static reference (the declared pose ``static_pose_rad``).
        params: Settings.
        upright: Upright reference for the signs when the declared static pose is not upright (the posture's
            upright instants); None: judge on the static pose.

    Returns:
        The calibrations by segment, segment -> reason for those refused, and notes.

    Raises:
        CalibrationError: The first refusal, when ``params.strict``.
    """
    dt_s = float(np.median(np.diff(body.time_s)))
    cands: dict[str, Candidate] = {}
    failed: dict[str, CalibrationError] = {}
    notes: list[str] = []
    for seg in SEGMENTS:
        if seg not in body.rot:
            continue
        try:
            cands[seg] = candidate_calibration(
                seg, body.rot[seg], body.omega[seg], dt_s, window, params,
                device_id=body.device_ids.get(seg), valid=body.ok[seg],
            )  # fmt: skip
        except CalibrationError as err:
            failed[seg] = err
    if window.source == UPRIGHT_INSTANTS:
        for seg in [s for s in cands if s != "thigh"]:
            cands[seg] = _at_own_instants(body, cands[seg], window)
    signs: dict[str, SignDecision] = {}
    for seg in ANATOMY_PRECEDENCE:
        if seg not in cands:
            continue
        try:
            vertical = _upright_vertical(seg, body, window, params, upright)
            signs[seg] = anatomy_decision(cands[seg], body.rot[seg], params, body.ok[seg], vertical)
        except CalibrationError as err:
            failed[seg] = err
    shared_ok = _cross_check_headings(body, cands, signs, failed)
    if not shared_ok:
        notes.append("the fused headings of the calibrated segments disagree: not used for the signs")
    if "trunk" in signs:
        travel = _displacement("trunk", body, cands["trunk"].ml_in_sensor)
        if travel is not None and travel.flip != signs["trunk"].flip:
            failed["trunk"] = CalibrationError(
                f"trunk: sign contradicted: {signs.pop('trunk').rule}, but {travel.rule} says the opposite"
            )
    cal = {s: finish_calibration(cands[s], d, params) for s, d in signs.items()}
    if "arm" in cands:
        try:
            cal["arm"] = finish_calibration(
                cands["arm"], _arm_sign(body, cands["arm"], cal, shared_ok, params), params
            )
        except CalibrationError as err:
            failed["arm"] = err
    reasons = _borrow(body, window, params, cal, failed, dt_s)
    return {s: cal[s] for s in SEGMENTS if s in cal}, reasons, notes


def _borrow(
    body: BodyInputs,
    window: StaticWindow,
    params: AnglesParams,
    cal: dict[str, SensorCalibration],
    failed: dict[str, CalibrationError],
    dt_s: float,
) -> dict[str, str]:
    """Borrow axes for the segments that failed for lack of movement; the reasons of those still refused."""
    reasons: dict[str, str] = {}
    for seg in SEGMENTS:
        if seg not in failed:
            continue
        err = failed[seg]
        src = next((s for s in BORROW_ORDER[seg] if s in cal and cal[s].axis_source == "functional"), None)
        movement_problem = "no rotation" in str(err) or "ambiguous" in str(err)
        if params.borrow_axis and movement_problem and src is not None and not {seg, src} <= body.shared:
            err = CalibrationError(
                f"{err}; cannot borrow the {src}'s axis: without a magnetometer (6-axis fusion) each sensor's "
                "heading is arbitrary, so an axis cannot be carried from one sensor to another (use 9-axis "
                "fusion, or a trial where this segment rotates)"
            )
        elif params.borrow_axis and movement_problem and src is not None:
            try:
                ok = body.ok[seg] & body.ok[src]
                axis = transport_axis(body.rot[src], body.rot[seg], ok, window, cal[src].ml_axis_in_sensor)
                cand = candidate_calibration(
                    seg, body.rot[seg], body.omega[seg], dt_s, window, params,
                    device_id=body.device_ids.get(seg), borrowed=(src, axis), valid=body.ok[seg],
                )  # fmt: skip
                cal[seg] = finish_calibration(cand, SignDecision(False, f"as {src} (transported)"), params)
                continue
            except CalibrationError as borrow_err:
                err = borrow_err
        if params.strict:
            raise err
        reasons[seg] = f"calibration refused: {err}"
    return reasons
