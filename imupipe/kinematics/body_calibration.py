"""Calibrate every sensor of a body: anatomical signs, the arm's sign from the trunk, borrowed axes.

The arm's sign comes from the trunk's sagittal rate (:func:`.calibration.sign_from_rate_correlation`): gyro
rates only, no heading, so it holds in 6-axis fusion, where each sensor's fused heading is arbitrary.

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

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import SEGMENTS
from ..errors import CalibrationError
from .calibration import SensorCalibration, calibrate_segment, sagittal_rate
from .params import AnglesParams
from .static import StaticWindow

#: Where to borrow a mediolateral axis from, nearest in the chain first.
BORROW_ORDER: dict[str, tuple[str, ...]] = {
    "shank": ("thigh", "trunk", "arm"),
    "thigh": ("shank", "trunk", "arm"),
    "trunk": ("thigh", "arm", "shank"),
    "arm": ("trunk", "thigh", "shank"),
}
#: Segments whose sign comes from a calibrated neighbour (no anatomical rule), with the neighbours to ask. Only
#: the trunk carries the arm; the thigh's rate is not in phase with the arm's (it rises while the trunk first
#: leans forward, then back), so without a trunk the arm falls back to the trunk's excursion rule.
SIGN_FROM_NEIGHBOUR: dict[str, tuple[str, ...]] = {"arm": ("trunk",)}


def transport_axis(
    world_from_a: Rotation,
    world_from_b: Rotation,
    ok: np.ndarray,
    window: StaticWindow,
    axis_in_a: np.ndarray,
) -> np.ndarray:
    """An axis given in sensor A's frame, expressed in sensor B's frame through the static pose.

    Args:
        world_from_a, world_from_b: (N,) orientations of the two sensors.
        ok: (N,) True where both are valid.
        window: The static window (mean relative rotation over its valid samples).
        axis_in_a: (3,) the axis in A's frame.
    """
    sl = slice(window.start_index, window.stop_index)
    sel = ok[sl]
    if not sel.any():
        raise CalibrationError("static pose: no sample where both sensors are valid to transport an axis")
    b_from_a = (world_from_b[sl][sel].inv() * world_from_a[sl][sel]).mean()
    return b_from_a.apply(axis_in_a)


def calibrate_body(
    rot: dict[str, Rotation],
    ok: dict[str, np.ndarray],
    omega: dict[str, np.ndarray],
    dt_s: float,
    window: StaticWindow,
    params: AnglesParams,
    device_ids: dict[str, str],
    shared_heading_segments: Collection[str] | None = None,
) -> tuple[dict[str, SensorCalibration], dict[str, str]]:
    """Calibrate every segment with a sensor (shank, thigh, trunk by anatomy; the arm's sign from the trunk's
    sagittal rate), then borrow axes for segments that did not rotate enough or had no dominant axis
    (``borrow_axis``), between segments whose headings are shared.

    Args:
        rot: Segment -> (N,) world_from_sensor (identity where invalid).
        ok: Segment -> (N,) validity of the orientation.
        omega: Segment -> (N, 3) angular rate in the sensor frame [rad/s].
        dt_s: Sample interval [s].
        window: Static upright window.
        params: Settings.
        device_ids: Segment -> device ID, for the report.
        shared_heading_segments: Segments whose fused heading refers to the common (magnetic) north, i.e.
            fused with a magnetometer; None = all. An axis is transported only between two of them.

    Returns:
        The calibrations by segment, and segment -> reason for those refused.

    Raises:
        CalibrationError: The first refusal, when ``params.strict``.
    """
    cal: dict[str, SensorCalibration] = {}
    failed: dict[str, CalibrationError] = {}
    for seg in SEGMENTS:
        if seg not in rot:
            continue
        ref = None
        anchor = next((s for s in SIGN_FROM_NEIGHBOUR.get(seg, ()) if s in cal), None)
        if anchor is not None:
            rate = sagittal_rate(omega[anchor], cal[anchor].ml_axis_in_sensor)
            ref = (anchor, np.where(ok[anchor], rate, np.nan))
        try:
            cal[seg] = calibrate_segment(
                seg,
                rot[seg],
                omega[seg],
                dt_s,
                window,
                params,
                device_id=device_ids.get(seg),
                sign_reference=ref,
                valid=ok[seg],
            )
        except CalibrationError as cal_err:
            failed[seg] = cal_err
    reasons: dict[str, str] = {}
    for seg, first_err in failed.items():
        err: CalibrationError = first_err
        src = next((s for s in BORROW_ORDER[seg] if s in cal and cal[s].axis_source == "functional"), None)
        movement_problem = "no rotation" in str(err) or "ambiguous" in str(err)
        shared = set(rot) if shared_heading_segments is None else set(shared_heading_segments)
        if params.borrow_axis and movement_problem and src is not None and not {seg, src} <= shared:
            err = CalibrationError(
                f"{err}; cannot borrow the {src}'s axis: without a magnetometer (6-axis fusion) each sensor's "
                "heading is arbitrary, so an axis cannot be carried from one sensor to another (use 9-axis "
                "fusion, or a trial where this segment rotates)"
            )
        elif params.borrow_axis and movement_problem and src is not None:
            try:
                axis = transport_axis(
                    rot[src], rot[seg], ok[seg] & ok[src], window, cal[src].ml_axis_in_sensor
                )
                cal[seg] = calibrate_segment(
                    seg,
                    rot[seg],
                    omega[seg],
                    dt_s,
                    window,
                    params,
                    device_id=device_ids.get(seg),
                    borrowed=(src, axis),
                    valid=ok[seg],
                )
                continue
            except CalibrationError as borrow_err:
                err = borrow_err
        if params.strict:
            raise err
        reasons[seg] = f"calibration refused: {err}"
    return cal, reasons
