"""Calibrate every sensor of a body: anatomical signs, the arm's sign from its neighbour, borrowed axes.

A segment that barely rotates (the arm of a subject with arms crossed) has no functional axis of its own. Its
mediolateral axis is then *transported* from a functionally calibrated neighbour through the static pose:
``ml_in_B = mean_k(B_from_world_k * world_from_A_k) ml_in_A`` over the static window. This uses the two sensors'
fused headings, which disagree by a few degrees (fusion-anchors.md); an axis error about the vertical changes the
sagittal angle only to second order, and a barely rotating segment's angle hardly depends on its axis at all.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import SEGMENTS
from ..errors import CalibrationError
from .calibration import SensorCalibration, calibrate_segment
from .params import AnglesParams
from .static import StaticWindow

#: Where to borrow a mediolateral axis from, nearest in the chain first.
BORROW_ORDER: dict[str, tuple[str, ...]] = {
    "shank": ("thigh", "trunk", "arm"),
    "thigh": ("shank", "trunk", "arm"),
    "trunk": ("thigh", "arm", "shank"),
    "arm": ("trunk", "thigh", "shank"),
}
#: Segments whose sign comes from a calibrated neighbour (no anatomical rule), with the neighbours to ask.
SIGN_FROM_NEIGHBOUR: dict[str, tuple[str, ...]] = {"arm": ("trunk", "thigh", "shank")}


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
) -> tuple[dict[str, SensorCalibration], dict[str, str]]:
    """Calibrate every segment with a sensor (shank, thigh, trunk by anatomy; the arm's sign from a neighbour),
    then borrow axes for segments that did not rotate enough or had no dominant axis (``borrow_axis``).

    Args:
        rot: Segment -> (N,) world_from_sensor (identity where invalid).
        ok: Segment -> (N,) validity of the orientation.
        omega: Segment -> (N, 3) angular rate in the sensor frame [rad/s].
        dt_s: Sample interval [s].
        window: Static upright window.
        params: Settings.
        device_ids: Segment -> device ID, for the report.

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
            ref = transport_axis(
                rot[anchor], rot[seg], ok[seg] & ok[anchor], window, cal[anchor].ml_axis_in_sensor
            )
        try:
            cal[seg] = calibrate_segment(
                seg,
                rot[seg],
                omega[seg],
                dt_s,
                window,
                params,
                device_id=device_ids.get(seg),
                sign_reference_in_sensor=ref,
                valid=ok[seg],
            )
        except CalibrationError as cal_err:
            failed[seg] = cal_err
    reasons: dict[str, str] = {}
    for seg, first_err in failed.items():
        err: CalibrationError = first_err
        src = next((s for s in BORROW_ORDER[seg] if s in cal and cal[s].axis_source == "functional"), None)
        movement_problem = "no rotation" in str(err) or "ambiguous" in str(err)
        if params.borrow_axis and movement_problem and src is not None:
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
