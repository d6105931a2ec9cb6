"""Sensor-to-segment calibration: static vertical + functional mediolateral axis (seed 004 eq. 6.1, automatic).

Seed 004 eq. (6.1) writes the object (segment) orientation as ``R_GO = R_GS (R_OS)^T`` with a hand-chosen
``R_OS``; here ``sensor_from_segment`` is found from the data, so that

    world_from_segment = world_from_sensor * sensor_from_segment.

Segment frame (contract): x forward, y = mediolateral axis pointing left, z along the segment from its distal to
its proximal end (up when standing upright), so that upright stance is ``world_from_segment = Rz(heading)``.

* z: the world vertical in the sensor frame during the static upright pose (:mod:`.static`), rotated by the
  given static segment angle if the pose is not the contract's zero.
* y: the dominant rotation axis of the segment in the sensor frame over the moving samples: the principal
  eigenvector of ``M = sum_k w_k w_k^T dt`` with ``w = omega - (omega . u) u`` the angular rate in the sensor
  frame without its component about the current world vertical ``u`` (``w = -u x du/dt``: heading-free, blind
  to turning, heading drift and magnetic disturbances; a sagittal rotation about a horizontal mediolateral axis
  passes unchanged), samples with ``|w| > moving_rate_min_rad_s`` (the weight |w|^2 is implicit),
  orthogonalised against z. On a real tibia recording where the subject turns round, the raw rate gives an
  eigenvalue ratio of 0.88 (ambiguous), the heading-free rate 0.09.
* Sign of y: :mod:`.signs` (anatomy of a chair rise for the shank, thigh and trunk; for the arm the shared
  heading of 9-axis fusion or the forward travel of the rises), decided in :mod:`.body_calibration`; alone,
  :func:`calibrate_segment` uses :func:`.signs.sign_from_anatomy`, judged on the angle from upright (the static
  pose ``static_pose_rad`` added, or the ``upright`` reference when the static pose is not upright).

Residuals: ``axis_tilt_rad`` = angle between the functional axis and the plane perpendicular to the vertical
(before orthogonalisation), ``axis_spread_rad`` = RMS angle between the axes of the single movement bouts and
the pooled axis. :class:`CalibrationError` when no static pose, no rotation, or no dominant axis.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import CalibrationError
from ..rotations import wxyz_from_rotation
from .params import AnglesParams
from .rates import heading_free_rate, up_in_sensor
from .reference import StaticWindow, vertical_in_sensor
from .signs import SignDecision, sign_from_anatomy


@dataclass(frozen=True)
class SensorCalibration:
    """The calibration of one sensor on one segment, with its residuals.

    Attributes:
        segment: Segment name (``shank``, ``thigh``, ``trunk``, ``arm``).
        device_id: Sensor device ID, or None when unknown.
        sensor_from_segment_quat_wxyz: (4,) rotation segment frame -> sensor frame, scalar first.
        vertical_in_sensor: (3,) world up in the sensor frame during the static pose (unit).
        ml_axis_in_sensor: (3,) the segment's mediolateral axis (left) in the sensor frame (unit, after
            orthogonalisation and sign).
        axis_source: ``"functional"`` or ``"borrowed from <segment>"``.
        axis_tilt_rad: Angle between the (functional or borrowed) axis and the plane perpendicular to the
            vertical, before orthogonalisation [rad].
        axis_spread_rad: RMS angle between per-bout axes and the pooled axis [rad]; NaN with < 2 bouts.
        axis_eigen_ratio: Second / first eigenvalue of the angular-rate second moment [-] (NaN if borrowed).
        rotation_rad: Total rotation of the moving samples [rad].
        n_bouts: Number of movement bouts that rotated at least ``min_bout_rotation_rad``.
        static_vertical_spread_rad: RMS spread of the vertical over the static window [rad].
        sign_rule: How the sign of the axis was decided.
        calibration_trial: The calibration recording this calibration comes from (``calibration.trial``); None:
            from the trial itself.
    """

    segment: str
    device_id: str | None
    sensor_from_segment_quat_wxyz: np.ndarray
    vertical_in_sensor: np.ndarray
    ml_axis_in_sensor: np.ndarray
    axis_source: str
    axis_tilt_rad: float
    axis_spread_rad: float
    axis_eigen_ratio: float
    rotation_rad: float
    n_bouts: int
    static_vertical_spread_rad: float
    sign_rule: str
    calibration_trial: str | None = None

    @property
    def sensor_from_segment(self) -> Rotation:
        """The sensor-to-segment rotation as a scipy Rotation (from the stored wxyz quaternion)."""
        return Rotation.from_quat(
            np.r_[self.sensor_from_segment_quat_wxyz[1:], self.sensor_from_segment_quat_wxyz[0]]
        )

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary."""
        return {
            "segment": self.segment,
            "device_id": self.device_id,
            "sensor_from_segment_quat_wxyz": [float(v) for v in self.sensor_from_segment_quat_wxyz],
            "vertical_in_sensor": [float(v) for v in self.vertical_in_sensor],
            "ml_axis_in_sensor": [float(v) for v in self.ml_axis_in_sensor],
            "axis_source": self.axis_source,
            "axis_tilt_deg": float(np.degrees(self.axis_tilt_rad)),
            "axis_spread_deg": None
            if np.isnan(self.axis_spread_rad)
            else float(np.degrees(self.axis_spread_rad)),
            "axis_eigen_ratio": None if np.isnan(self.axis_eigen_ratio) else float(self.axis_eigen_ratio),
            "rotation_rad": float(self.rotation_rad),
            "n_bouts": self.n_bouts,
            "static_vertical_spread_deg": float(np.degrees(self.static_vertical_spread_rad)),
            "sign_rule": self.sign_rule,
            "calibration_trial": self.calibration_trial,
        }


@dataclass(frozen=True)
class FunctionalAxis:
    """Dominant rotation axis in the sensor frame (sign arbitrary) and its diagnostics."""

    axis_in_sensor: np.ndarray
    eigen_ratio: float
    rotation_rad: float
    spread_rad: float
    n_bouts: int


def sagittal_angle(up_in_segment: np.ndarray) -> np.ndarray:
    """Sagittal segment angle [rad], (N,), from the world vertical expressed in the segment frame, (N, 3).

    With ``world_from_segment = Rz(psi) Rx(phi) Ry(theta)`` (heading, tilt of the mediolateral axis, rotation
    about it), the third row of the matrix is ``up_in_segment = (-sin th cos ph, sin ph, cos th cos ph)``, so
    ``theta = atan2(-up_x, up_z)``: the angle of the segment's long axis from the vertical, in the plane
    perpendicular to its own mediolateral axis. It never involves the heading (no magnetometer).
    """
    u = np.asarray(up_in_segment, dtype=float)
    return np.arctan2(-u[..., 0], u[..., 2])


def functional_axis(
    omega_in_sensor: np.ndarray, dt_s: float, segment: str, params: AnglesParams
) -> FunctionalAxis:
    """Principal rotation axis of (N, 3) angular rates in the sensor frame [rad/s].

    Raises:
        CalibrationError: Not enough rotation, or no dominant axis.
    """
    w = np.asarray(omega_in_sensor, dtype=float)
    norm = np.linalg.norm(w, axis=1)
    moving = np.isfinite(norm) & (norm > params.moving_rate_min_rad_s)
    rotation = float(np.sum(norm[moving]) * dt_s)
    if rotation < params.min_rotation_rad:
        raise CalibrationError(
            f"{segment}: no rotation to find the mediolateral axis: {rotation:.2f} rad above "
            f"{params.moving_rate_min_rad_s} rad/s (need {params.min_rotation_rad} rad)"
        )
    wm = w[moving]
    second = wm.T @ wm * dt_s
    vals, vecs = np.linalg.eigh(second)
    ratio = float(vals[1] / vals[2])
    if ratio > params.max_axis_eigen_ratio:
        raise CalibrationError(
            f"{segment}: mediolateral axis ambiguous: second/first eigenvalue of the rotation {ratio:.2f} "
            f"> {params.max_axis_eigen_ratio}"
        )
    axis = vecs[:, 2]
    # Movement bouts: moving runs, bridged over pauses shorter than 0.3 s.
    gap = max(1, int(round(0.3 / dt_s)))
    bridged = np.convolve(moving.astype(float), np.ones(gap), mode="same") > 0
    edges = np.diff(np.concatenate([[0], bridged.astype(np.int8), [0]]))
    angles = []
    for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
        sel = moving[a:b]
        if np.sum(norm[a:b][sel]) * dt_s < params.min_bout_rotation_rad:
            continue
        wb = w[a:b][sel]
        vb = np.linalg.eigh(wb.T @ wb)[1][:, 2]
        angles.append(np.arccos(min(1.0, abs(float(vb @ axis)))))
    spread = float(np.sqrt(np.mean(np.square(angles)))) if len(angles) >= 2 else float("nan")
    return FunctionalAxis(axis, ratio, rotation, spread, len(angles))


def frame_from_axes(vertical_in_sensor: np.ndarray, ml_in_sensor: np.ndarray) -> tuple[Rotation, float]:
    """``sensor_from_static`` with z = vertical, y = ML axis orthogonalised against it; and the axis tilt [rad]."""
    v = vertical_in_sensor / np.linalg.norm(vertical_in_sensor)
    a = ml_in_sensor / np.linalg.norm(ml_in_sensor)
    tilt = float(np.arcsin(min(1.0, abs(float(a @ v)))))
    y = a - (a @ v) * v
    y /= np.linalg.norm(y)
    x = np.cross(y, v)
    return Rotation.from_matrix(np.column_stack([x, y, v])), tilt


def sagittal_rate(omega_in_sensor: np.ndarray, ml_axis_in_sensor: np.ndarray) -> np.ndarray:
    """Sagittal angular rate (N,) [rad/s]: the sensor's rate (N, 3) projected on the segment's ML axis (3,),
    both in the sensor frame. Heading-free (no orientation involved)."""
    return np.asarray(omega_in_sensor, dtype=float) @ np.asarray(ml_axis_in_sensor, dtype=float)


@dataclass(frozen=True)
class Candidate:
    """A sensor's calibration before the sign of its mediolateral axis is decided.

    Attributes:
        segment: Segment name.
        device_id: Device ID, or None.
        vertical_in_sensor: (3,) world up in the sensor frame over the reference (unit).
        vertical_spread_rad: RMS spread of the vertical over the reference [rad].
        axis: The functional (or borrowed) axis and its diagnostics (sign arbitrary).
        axis_source: ``"functional"`` or ``"borrowed from <segment>"``.
        sensor_from_static: Frame with z = vertical, y = the axis orthogonalised (candidate sign).
        tilt_rad: Angle between the axis and the plane perpendicular to the vertical [rad].
    """

    segment: str
    device_id: str | None
    vertical_in_sensor: np.ndarray
    vertical_spread_rad: float
    axis: FunctionalAxis
    axis_source: str
    sensor_from_static: Rotation
    tilt_rad: float

    @property
    def ml_in_sensor(self) -> np.ndarray:
        """(3,) the candidate mediolateral axis in the sensor frame (orthogonal to the vertical)."""
        return self.sensor_from_static.apply(np.array([0.0, 1.0, 0.0]))


def candidate_calibration(
    segment: str,
    world_from_sensor: Rotation,
    omega_in_sensor: np.ndarray,
    dt_s: float,
    window: StaticWindow,
    params: AnglesParams,
    *,
    device_id: str | None = None,
    borrowed: tuple[str, np.ndarray] | None = None,
    valid: np.ndarray | None = None,
) -> Candidate:
    """The vertical over ``window`` and the functional (or ``borrowed``) axis of one sensor.

    Raises:
        CalibrationError: No valid orientation in the window, no rotation, ambiguous or tilted axis.
    """
    vertical, v_spread = vertical_in_sensor(world_from_sensor, window, valid)
    rate = heading_free_rate(omega_in_sensor, world_from_sensor, valid)
    if borrowed is None:
        fa = functional_axis(rate, dt_s, segment, params)
        source = "functional"
    else:
        w = np.linalg.norm(rate, axis=1)
        moving = np.isfinite(w) & (w > params.moving_rate_min_rad_s)
        fa = FunctionalAxis(borrowed[1], float("nan"), float(np.sum(w[moving]) * dt_s), float("nan"), 0)
        source = f"borrowed from {borrowed[0]}"
    sensor_from_static, tilt = frame_from_axes(vertical, fa.axis_in_sensor)
    if tilt > params.max_axis_tilt_rad:
        raise CalibrationError(
            f"{segment}: rotation axis {np.degrees(tilt):.1f} deg out of the horizontal plane (limit "
            f"{np.degrees(params.max_axis_tilt_rad):.1f} deg): not a mediolateral axis"
        )
    return Candidate(segment, device_id, vertical, v_spread, fa, source, sensor_from_static, tilt)


def with_reference(
    candidate: Candidate, world_from_sensor: Rotation, window: StaticWindow, valid: np.ndarray | None = None
) -> Candidate:
    """The candidate with its vertical taken over another reference (same axis)."""
    vertical, v_spread = vertical_in_sensor(world_from_sensor, window, valid)
    sensor_from_static, tilt = frame_from_axes(vertical, candidate.axis.axis_in_sensor)
    return replace(
        candidate,
        vertical_in_sensor=vertical,
        vertical_spread_rad=v_spread,
        sensor_from_static=sensor_from_static,
        tilt_rad=tilt,
    )


def pose_index(segment: str) -> int:
    """Index of ``segment`` in ``static_pose_rad`` (shank, thigh, trunk, arm)."""
    return ("shank", "thigh", "trunk", "arm").index(segment)


def theta_from_reference(
    candidate: Candidate,
    world_from_sensor: Rotation,
    valid: np.ndarray | None,
    vertical: np.ndarray | None = None,
) -> np.ndarray:
    """(N,) sagittal angle [rad] of the candidate frame relative to the reference pose (NaN where invalid); with
    ``vertical`` (3,), relative to the pose in which the sensor's vertical is that instead (e.g. upright)."""
    frame = candidate.sensor_from_static
    if vertical is not None:
        frame = frame_from_axes(vertical, candidate.ml_in_sensor)[0]
    return sagittal_angle(frame.inv().apply(up_in_sensor(world_from_sensor, valid)))


def anatomy_decision(
    candidate: Candidate,
    world_from_sensor: Rotation,
    params: AnglesParams,
    valid: np.ndarray | None = None,
    upright_vertical: np.ndarray | None = None,
) -> SignDecision:
    """:func:`.signs.sign_from_anatomy` on the candidate's angle from upright: relative to the static pose plus
    its declared angle, or relative to ``upright_vertical`` (the sensor's vertical when upright, (3,)) when given.

    Raises:
        CalibrationError: The anatomy does not decide (see :func:`.signs.sign_from_anatomy`).
    """
    theta = theta_from_reference(candidate, world_from_sensor, valid, upright_vertical)
    pose = 0.0 if upright_vertical is not None else params.static_pose_rad[pose_index(candidate.segment)]
    return sign_from_anatomy(candidate.segment, theta, pose)


def finish_calibration(
    candidate: Candidate, decision: SignDecision, params: AnglesParams, calibration_trial: str | None = None
) -> SensorCalibration:
    """The calibration with the decided sign and the declared static pose: ``sensor_from_segment =
    sensor_from_static [* Rz(pi) if flipped] * Ry(static pose angle)``."""
    sensor_from_static = candidate.sensor_from_static
    if decision.flip:
        sensor_from_static = sensor_from_static * Rotation.from_euler("z", np.pi)
    pose = params.static_pose_rad[pose_index(candidate.segment)]
    sensor_from_segment = sensor_from_static * Rotation.from_euler("y", pose)
    fa = candidate.axis
    return SensorCalibration(
        segment=candidate.segment,
        device_id=candidate.device_id,
        sensor_from_segment_quat_wxyz=wxyz_from_rotation(sensor_from_segment),
        vertical_in_sensor=candidate.vertical_in_sensor,
        ml_axis_in_sensor=sensor_from_static.apply(np.array([0.0, 1.0, 0.0])),
        axis_source=candidate.axis_source,
        axis_tilt_rad=candidate.tilt_rad,
        axis_spread_rad=fa.spread_rad,
        axis_eigen_ratio=fa.eigen_ratio,
        rotation_rad=fa.rotation_rad,
        n_bouts=fa.n_bouts,
        static_vertical_spread_rad=candidate.vertical_spread_rad,
        sign_rule=decision.rule,
        calibration_trial=calibration_trial,
    )


def calibrate_segment(
    segment: str,
    world_from_sensor: Rotation,
    omega_in_sensor: np.ndarray,
    dt_s: float,
    window: StaticWindow,
    params: AnglesParams,
    *,
    device_id: str | None = None,
    borrowed: tuple[str, np.ndarray] | None = None,
    valid: np.ndarray | None = None,
    upright_vertical: np.ndarray | None = None,
) -> SensorCalibration:
    """Calibrate one sensor on ``segment`` alone: :func:`candidate_calibration`, the sign by anatomy
    (:func:`anatomy_decision`; a borrowed axis keeps the sign it was transported with), the declared pose.

    Args:
        segment: Segment name (``shank``, ``thigh``, ``trunk``; the arm needs :mod:`.body_calibration`).
        world_from_sensor: (N,) fused orientations (identity where invalid).
        omega_in_sensor: (N, 3) angular rate of the sensor in its own frame [rad/s].
        dt_s: Sample interval [s].
        window: The static reference.
        params: Thresholds and the static pose.
        device_id: For the report.
        borrowed: ``(source segment, ML axis in this sensor's frame)`` to use instead of a functional axis.
        valid: (N,) False where the orientation is a placeholder (dropped sample); default all valid.
        upright_vertical: (3,) the sensor's vertical when upright, to judge the sign on when the static pose is
            not upright; None: the static pose plus its declared angle.

    Raises:
        CalibrationError: No valid static orientation, no rotation, ambiguous or tilted axis, sign undecided.
    """
    cand = candidate_calibration(
        segment, world_from_sensor, omega_in_sensor, dt_s, window, params, device_id=device_id,
        borrowed=borrowed, valid=valid,
    )  # fmt: skip
    if borrowed is not None:
        decision = SignDecision(False, f"as {borrowed[0]} (transported)")
    else:
        decision = anatomy_decision(cand, world_from_sensor, params, valid, upright_vertical)
    return finish_calibration(cand, decision, params)
