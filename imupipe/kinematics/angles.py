"""Sagittal segment and joint angles from fused orientations: calibrate, measure, smooth.

Pipeline per segment with a sensor (:func:`compute_angles_from_orientations`):

1. static reference, common to all sensors (:mod:`.static`): the first still window, or a later one when the
   accelerometers or the thigh's posture (:mod:`.posture`) show that the first is seated, or the instants of
   full extension of a trial that never stands still; or the calibration of the session's calibration
   recording (``session``, :mod:`.session`), by device ID;
2. ``sensor_from_segment`` from the static vertical and the functional mediolateral axis (:mod:`.calibration`,
   seed 004 eq. 6.1 made automatic), its sign from physics (:mod:`.signs`, :mod:`.body_calibration`); an arm
   held on the trunk throughout (arms folded: its hanging pose never seen) is refused (:mod:`.arm_pose`);
3. ``world_from_segment = world_from_sensor * sensor_from_segment`` and the sagittal angle
   ``theta = atan2(-up_x, up_z)`` of the world vertical seen in the segment frame: it depends on the fused tilt
   only, never on the (magnetic) heading;
4. one Kalman/RTS smoother over every segment angle (:mod:`.smoothing`) with measurement variance
   ``r = sigma_att^2 + angle_noise_floor_rad^2`` (``sigma_att`` = the fusion's attitude std about the segment's
   mediolateral axis), giving q, qd, qdd of one model. ``q_std^2 = max(P_smoothed, r) + sigma_cal^2``: fused
   orientations err coherently over seconds, so smoothing is not credited below ``r``, and the calibration
   carries the static window's tilt error ``sigma_cal`` as an offset;
5. joints per the contract: ``ankle = shank``, ``knee = thigh - shank``, ``hip = trunk - thigh``,
   ``shoulder = arm - trunk`` (states subtract, variances add).

Any subset of segments works; missing coordinates are NaN and listed in ``unavailable`` with the reason.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import JOINT_OF_SEGMENT, PARENT_SEGMENT, SEGMENTS
from ..errors import CalibrationError
from ..rotations import compose, rotation_from_wxyz, wxyz_from_rotation
from .arm_pose import held_arm_reason
from .body_calibration import BodyInputs, calibrate_body
from .calibration import SensorCalibration, sagittal_angle
from .heights import acceleration_in_world
from .params import AnglesParams
from .posture import Posture, establish_posture
from .rates import angular_rate_in_sensor, tilt_rate_in_sensor
from .reference import UPRIGHT_INSTANTS, StaticWindow, instants_window, upright_half_width
from .result import ANGLE_NAMES, AnglesResult
from .session import CALIBRATION_TRIAL, SessionCalibration
from .smoothing import kalman_rts
from .static import choose_static_window

UP = np.array([0.0, 0.0, 1.0])
Y = np.array([0.0, 1.0, 0.0])


def _rotation_allowing_nan(quat_wxyz: np.ndarray) -> tuple[Rotation, np.ndarray]:
    """Rotations (N,) with identity where the quaternion is not finite, and the (N,) validity mask."""
    q = np.asarray(quat_wxyz, dtype=float)
    ok = np.all(np.isfinite(q), axis=1) & (np.linalg.norm(np.nan_to_num(q), axis=1) > 0.5)
    safe = np.where(ok[:, None], q, np.array([1.0, 0.0, 0.0, 0.0]))
    return rotation_from_wxyz(safe), ok


def _unwrap_finite(theta: np.ndarray) -> np.ndarray:
    out = theta.copy()
    fin = np.isfinite(theta)
    out[fin] = np.unwrap(theta[fin])
    return out


def angle_variance_from_attitude_std(
    attitude_std_rad: np.ndarray | None, ml_in_world: np.ndarray, default: float
) -> np.ndarray:
    """Variance [rad^2] of the rotation about the ML axis from a per-axis world-frame attitude std (N, 3)."""
    if attitude_std_rad is None:
        return np.full(ml_in_world.shape[0], default**2)
    s = np.asarray(attitude_std_rad, dtype=float)
    var = np.sum((s * ml_in_world) ** 2, axis=1)
    return np.where(np.isfinite(var), var, default**2)


def _heading_of_axis(axis_in_world: np.ndarray) -> np.ndarray:
    """Heading [rad] of a horizontal-ish left axis: ``y = Rz(psi) e_y``."""
    return np.arctan2(-axis_in_world[:, 0], axis_in_world[:, 1])


def _calibrate_on_trial(
    t: np.ndarray,
    rot: dict[str, Rotation],
    ok: dict[str, np.ndarray],
    omega: dict[str, np.ndarray],
    gyro_norm: dict[str, np.ndarray],
    acc_norm: dict[str, np.ndarray] | None,
    acc_in_world: dict[str, np.ndarray],
    params: AnglesParams,
    device_id_by_segment: dict[str, str] | None,
    shared_heading_segments: Collection[str] | None,
) -> tuple[dict[str, SensorCalibration], dict[str, str], StaticWindow, dict[str, Any], list[str]]:
    """Posture, static reference and every segment's calibration from the trial itself (steps 1-2 of the module
    docstring): calibrations, refusal reasons, the reference, its evidence, notes."""
    vertical_acc = {s: a[:, 2] for s, a in acc_in_world.items()}
    posture = (
        establish_posture(t, rot["thigh"], omega["thigh"], ok["thigh"], vertical_acc, params)
        if "thigh" in rot
        else Posture(False, "no thigh sensor to follow")
    )
    window, evidence = choose_static_window(t, gyro_norm, acc_norm, params, vertical_acc, posture)
    upright = None
    if posture.established and window.source != UPRIGHT_INSTANTS:
        upright = instants_window(t, posture.standing_instants(), upright_half_width(t), UPRIGHT_INSTANTS)
    body = BodyInputs(
        time_s=t,
        rot=rot,
        ok=ok,
        omega=omega,
        device_ids=device_id_by_segment or {},
        shared_heading_segments=shared_heading_segments,
        acc_in_world=acc_in_world,
        posture=posture,
    )
    cal, reasons, notes = calibrate_body(body, window, params, upright)
    held = held_arm_reason(rot, ok, cal, params)
    if held is not None:
        if params.strict:
            raise CalibrationError(held)
        cal = {s: c for s, c in cal.items() if s != "arm"}
        reasons = {**reasons, "arm": held}
    return cal, reasons, window, evidence, notes


def compute_angles_from_orientations(
    time_s: np.ndarray,
    world_from_sensor_quat_wxyz_by_segment: dict[str, np.ndarray],
    attitude_std_by_segment: dict[str, np.ndarray] | None,
    params: AnglesParams | None = None,
    *,
    gyr_in_sensor_by_segment: dict[str, np.ndarray] | None = None,
    acc_in_sensor_by_segment: dict[str, np.ndarray] | None = None,
    device_id_by_segment: dict[str, str] | None = None,
    shared_heading_segments: Collection[str] | None = None,
    unsmoothed_segments: Collection[str] | None = None,
    session: SessionCalibration | None = None,
) -> AnglesResult:
    """Angles from per-segment fused orientations (no fusion or trial objects needed).

    Args:
        time_s: (N,) uniform time base [s].
        world_from_sensor_quat_wxyz_by_segment: Segment -> (N, 4) sensor -> world (z up), scalar first, NaN
            rows where invalid. Names outside ``shank thigh trunk arm`` are ignored (noted in diagnostics).
        attitude_std_by_segment: Segment -> (N, 3) 1-sigma attitude error about the world x, y, z axes [rad],
            or None (``default_attitude_std_rad``).
        params: Settings; default :class:`AnglesParams`.
        gyr_in_sensor_by_segment: Optional raw gyro (N, 3) [rad/s] for the still test (else rates from the
            orientations).
        acc_in_sensor_by_segment: Optional raw specific force (N, 3) [m/s^2] for the still test and the posture
            of the still windows (height change of each movement, with the fused orientation).
        device_id_by_segment: Optional device IDs for the calibration report.
        shared_heading_segments: Segments whose heading refers to the common magnetic north (9-axis fusion);
            None = all. Axes are borrowed only between two of them (see :mod:`.body_calibration`).
        unsmoothed_segments: Segments whose orientation is an outside estimate with per-sample noise (the
            on-board orientation of ``"onboard"`` fusion): their angular rate for the functional axis is a wider
            central difference (``static_smoothing_s``). None: none.
        session: The calibration of the session's calibration recording (:func:`calibrate_from_recording`): every
            segment takes its sensor's rotation from it by ``device_id_by_segment`` (required then), and this
            trial's own posture and static window are not used. None: calibrate on this trial.

    Raises:
        CalibrationError: No static pose, or no segment could be calibrated (or any, with ``strict``);
            ``params.trial`` set without ``session``; a device the session does not hold.
    """
    params = params or AnglesParams()
    t = np.asarray(time_s, dtype=float)
    n = t.shape[0]
    dt_s = float(np.median(np.diff(t))) if n > 1 else 0.01
    notes = [
        f"ignored unknown segment {s!r}" for s in world_from_sensor_quat_wxyz_by_segment if s not in SEGMENTS
    ]
    segs = [s for s in SEGMENTS if s in world_from_sensor_quat_wxyz_by_segment]
    rot: dict[str, Rotation] = {}
    ok: dict[str, np.ndarray] = {}
    omega: dict[str, np.ndarray] = {}
    gyr = gyr_in_sensor_by_segment or {}
    still_half_width = max(1, int(round(0.5 * params.static_smoothing_s / dt_s)))
    for seg in segs:
        rot[seg], ok[seg] = _rotation_allowing_nan(world_from_sensor_quat_wxyz_by_segment[seg])
        # An unsmoothed orientation (the on-board estimate of "onboard" fusion) carries per-sample noise that no
        # smoother of ours removed: differentiated over 2 x 0.02 s, 0.01 rad of it reaches ~0.35 rad/s and
        # swamps moving_rate_min_rad_s in the functional axis; the still test's wider difference
        # (2 x static_smoothing_s / 2) keeps it ~5 times lower and barely blurs a transition.
        noisy = seg in (unsmoothed_segments or ())
        half_width = still_half_width if noisy else max(1, int(round(0.02 / dt_s)))
        omega[seg] = angular_rate_in_sensor(t, rot[seg], half_width, ok[seg])
    gyro_norm = {
        s: np.linalg.norm(gyr[s], axis=1)
        if s in gyr
        else tilt_rate_in_sensor(t, rot[s], still_half_width, ok[s])
        for s in segs
    }
    acc = acc_in_sensor_by_segment or {}
    acc_norm = {s: np.linalg.norm(acc[s], axis=1) for s in segs if s in acc} or None
    if not segs:
        # Name what was mapped: an OpenSense mapping gives model frames (tibia_r_imu...), not our segments.
        mapped = ", ".join(sorted(world_from_sensor_quat_wxyz_by_segment)) or "nothing"
        raise CalibrationError(
            f"angles: no sensor mapped to any of the segments shank, thigh, trunk, arm (mapped: {mapped}); map "
            'device IDs to segments in [input.sensors], e.g. <device ID> = "shank"'
        )
    session_std: dict[str, float] | None = None
    if session is not None:
        devices = device_id_by_segment or {}
        missing = [seg for seg in segs if seg not in devices]
        if missing:
            raise CalibrationError(
                f"calibration.trial: no device ID for the {', '.join(missing)}: cannot match"
            )
        cal, reasons, session_std = session.for_segments({seg: devices[seg] for seg in segs})
        window = session.static_window
        window_evidence = {
            "cue": CALIBRATION_TRIAL,
            "note": f"calibrated from the calibration trial {session.source}",
        }
    else:
        if params.trial is not None:
            raise CalibrationError(
                f"calibration.trial = {params.trial!r} is set but its calibration was not given: calibrate it with "
                "calibrate_from_recording and pass it as session="
            )
        acc_world = {s: acceleration_in_world(rot[s], acc[s], ok[s]) for s in segs if s in acc}
        cal, reasons, window, window_evidence, sign_notes = _calibrate_on_trial(
            t,
            rot,
            ok,
            omega,
            gyro_norm,
            acc_norm,
            acc_world,
            params,
            device_id_by_segment,
            shared_heading_segments,
        )
        notes += sign_notes
    if not cal:
        raise CalibrationError("angles: no segment could be calibrated: " + "; ".join(reasons.values()))

    unavailable: dict[str, str] = {}
    for seg in SEGMENTS:
        if seg not in world_from_sensor_quat_wxyz_by_segment:
            unavailable[seg] = f"no sensor mapped to {seg}"
        elif seg in reasons:
            unavailable[seg] = reasons[seg]
    calibrated = [s for s in SEGMENTS if s in cal]
    world_from_segment = {s: compose(rot[s], cal[s].sensor_from_segment) for s in calibrated}
    measured: dict[str, np.ndarray] = {}
    variance: dict[str, np.ndarray] = {}
    calibration_var: dict[str, float] = {}
    std_in = attitude_std_by_segment or {}
    for s in calibrated:
        up_in_segment = world_from_segment[s].inv().apply(UP)
        theta = _unwrap_finite(np.where(ok[s], sagittal_angle(up_in_segment), np.nan))
        measured[s] = theta
        ml_world = world_from_segment[s].apply(Y)
        att = angle_variance_from_attitude_std(std_in.get(s), ml_world, params.default_attitude_std_rad)
        variance[s] = att + params.angle_noise_floor_rad**2
        # The calibration inherits the fused tilt error of the static window as a constant offset.
        if session_std is not None:
            calibration_var[s] = session_std[s] ** 2
        else:
            calibration_var[s] = float(np.mean(att[window.selection()]))
    sm = kalman_rts(
        np.array([measured[s] for s in calibrated]),
        np.array([variance[s] for s in calibrated]),
        dt_s,
        params.jerk_psd_rad2_s5,
        return_covariance=False,
    )
    nan = np.full(n, np.nan)
    q = {name: nan.copy() for name in ANGLE_NAMES}
    qd = {name: nan.copy() for name in ANGLE_NAMES}
    qdd = {name: nan.copy() for name in ANGLE_NAMES}
    var = {name: nan.copy() for name in ANGLE_NAMES}
    q_meas = {name: nan.copy() for name in ANGLE_NAMES}
    for i, s in enumerate(calibrated):
        q[s], qd[s], qdd[s] = sm.q[i], sm.qd[i], sm.qdd[i]
        # The smoother's posterior assumes white measurement errors; fused orientations err coherently over
        # seconds, so the angle std is never below the measurement std, plus the calibration offset.
        var[s] = np.maximum(sm.q_std[i] ** 2, variance[s]) + calibration_var[s]
        q_meas[s] = measured[s]
    pfc: dict[str, np.ndarray] = {}
    heading_offset: dict[str, float] = {}
    for seg in SEGMENTS:
        joint = JOINT_OF_SEGMENT[seg]
        parent = PARENT_SEGMENT[seg]
        if seg not in cal:
            unavailable[joint] = f"needs {seg}: " + unavailable[seg]
            continue
        if parent == "foot":
            q[joint], qd[joint], qdd[joint], var[joint] = q[seg], qd[seg], qdd[seg], var[seg]
            q_meas[joint] = q_meas[seg]
            continue
        if parent not in cal:
            unavailable[joint] = f"needs {parent}: " + unavailable[parent]
            continue
        q[joint] = q[seg] - q[parent]
        qd[joint] = qd[seg] - qd[parent]
        qdd[joint] = qdd[seg] - qdd[parent]
        var[joint] = var[seg] + var[parent]
        q_meas[joint] = q_meas[seg] - q_meas[parent]
        rel = compose(world_from_segment[parent].inv(), world_from_segment[seg])
        quat = wxyz_from_rotation(rel)
        quat[~(ok[seg] & ok[parent])] = np.nan
        pfc[joint] = quat
        d = _heading_of_axis(world_from_segment[seg].apply(Y)) - _heading_of_axis(
            world_from_segment[parent].apply(Y)
        )
        valid = ok[seg] & ok[parent]
        heading_offset[joint] = (
            float(np.median(np.angle(np.exp(1j * d[valid])))) if valid.any() else float("nan")
        )
    diagnostics: dict[str, Any] = {
        "calibration_trial": session.summary() if session is not None else None,
        "heading_offset_rad": heading_offset,
        "measurement_std_rad": {s: float(np.sqrt(np.median(variance[s]))) for s in calibrated},
        "calibration_std_rad": {s: float(np.sqrt(calibration_var[s])) for s in calibrated},
        "static_window": window_evidence,
        "notes": notes,
    }
    wfs = {}
    for s in calibrated:
        quat = wxyz_from_rotation(world_from_segment[s])
        quat[~ok[s]] = np.nan
        wfs[s] = quat
    return AnglesResult(
        time_s=t - t[0],
        q=q,
        qd=qd,
        qdd=qdd,
        q_std={k: np.sqrt(v) for k, v in var.items()},
        q_measured=q_meas,
        available=tuple(name for name in ANGLE_NAMES if name not in unavailable),
        unavailable={name: unavailable[name] for name in ANGLE_NAMES if name in unavailable},
        calibration=cal,
        static_window=window,
        parent_from_child_quat_wxyz=pfc,
        world_from_segment_quat_wxyz=wfs,
        diagnostics=diagnostics,
    )
