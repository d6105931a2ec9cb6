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
* Sign of y, by anatomy, judged on the sagittal angle over the large excursions (|angle| >= half its maximum):
  the thigh's is negative (seated ~ -1.45 rad), the shank's positive (tibia forward, ~ +0.3), the trunk's
  positive (forward lean during the transitions). The arm has no excursion rule of its own (it may swing or stay
  crossed); it takes the sign that makes its sagittal rate ``omega . y`` (gyro on its own ML axis) positively
  correlated with the calibrated trunk's over the moving samples (:func:`sign_from_rate_correlation`). The
  shoulder sits on the trunk, so the arm's absolute rotation is the trunk's plus the shoulder's; in sit-to-stand
  the trunk flexes and extends by 30-50 deg and the arms, crossed, hanging or reaching forward, are carried with
  it (the shoulder moves less, and reaching forward is in phase with the trunk lean): the correlation is
  strongly positive (+0.93...+0.95 on the synthetic seeds). The rule uses no heading, so it holds in 6-axis
  fusion where every sensor's heading is arbitrary; when ``|correlation| < MIN_SIGN_CORRELATION`` (arms swung
  against the trunk, a still trunk) it refuses rather than guess. Without a trunk, the arm follows the trunk's
  excursion rule.

Residuals: ``axis_tilt_rad`` = angle between the functional axis and the plane perpendicular to the vertical
(before orthogonalisation), ``axis_spread_rad`` = RMS angle between the axes of the single movement bouts and
the pooled axis. :class:`CalibrationError` when no static pose, no rotation, or no dominant axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import CalibrationError
from ..rotations import wxyz_from_rotation
from .params import AnglesParams
from .static import StaticWindow, vertical_in_sensor

#: Expected sign of each segment's sagittal angle over its large excursions (see the module docstring).
ANATOMICAL_EXCURSION_SIGN: dict[str, float] = {"shank": 1.0, "thigh": -1.0, "trunk": 1.0, "arm": 1.0}
#: Least |correlation| of the sagittal rates that decides a sign from a neighbour [-] (synthetic arm-trunk:
#: +0.93...+0.95; a sign flip would read -0.93).
MIN_SIGN_CORRELATION = 0.5
#: Least number of moving samples (either rate above ``moving_rate_min_rad_s``) to judge the correlation.
MIN_SIGN_SAMPLES = 20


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

    @property
    def sensor_from_segment(self) -> Rotation:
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


def sign_from_rate_correlation(
    segment: str, rate_rad_s: np.ndarray, reference: tuple[str, np.ndarray], moving_rate_min_rad_s: float
) -> tuple[bool, float]:
    """Whether to flip a candidate axis so that its sagittal rate correlates positively with a neighbour's.

    Args:
        segment: The candidate segment (for messages).
        rate_rad_s: (N,) the candidate's sagittal rate with the candidate sign [rad/s].
        reference: ``(neighbour name, (N,) its calibrated sagittal rate [rad/s])``.
        moving_rate_min_rad_s: Samples where either rate exceeds this enter the correlation.

    Returns:
        ``(flip, correlation)``; the correlation ``sum(a b) / sqrt(sum(a^2) sum(b^2))`` (uncentred: rates are
        zero at rest) is that of the candidate sign, before the flip.

    Raises:
        CalibrationError: Too few moving samples, or ``|correlation| < MIN_SIGN_CORRELATION``.
    """
    name, ref = reference
    a = np.asarray(rate_rad_s, dtype=float)
    b = np.asarray(ref, dtype=float)
    fin = np.isfinite(a) & np.isfinite(b)
    use = fin & ((np.abs(a) > moving_rate_min_rad_s) | (np.abs(b) > moving_rate_min_rad_s))
    if int(use.sum()) < MIN_SIGN_SAMPLES:
        raise CalibrationError(
            f"{segment}: sign undecided: {int(use.sum())} samples where it or the {name} turns faster than "
            f"{moving_rate_min_rad_s} rad/s (need {MIN_SIGN_SAMPLES}) to correlate their sagittal rates"
        )
    au, bu = a[use], b[use]
    corr = float(au @ bu / np.sqrt((au @ au) * (bu @ bu)))
    if abs(corr) < MIN_SIGN_CORRELATION:
        raise CalibrationError(
            f"{segment}: sign undecided: its sagittal rate correlates {corr:+.2f} with the {name}'s (need "
            f"|r| >= {MIN_SIGN_CORRELATION}): it does not move with the {name}; set its sign by hand or "
            "record a trial where it is carried by the trunk"
        )
    return corr < 0.0, corr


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
    sign_reference: tuple[str, np.ndarray] | None = None,
    valid: np.ndarray | None = None,
) -> SensorCalibration:
    """Calibrate one sensor on ``segment`` (see the module docstring).

    Args:
        segment: Segment name.
        world_from_sensor: (N,) fused orientations (NaN quaternions allowed where invalid).
        omega_in_sensor: (N, 3) angular rate of the sensor in its own frame [rad/s].
        dt_s: Sample interval [s].
        window: The static upright window.
        params: Thresholds.
        device_id: For the report.
        borrowed: ``(source segment, ML axis in this sensor's frame)`` to use instead of a functional axis.
        sign_reference: ``(neighbour, (N,) its calibrated sagittal rate [rad/s])``: the sign makes this
            segment's sagittal rate correlate positively with it, instead of anatomy (used for the arm; see
            :func:`sign_from_rate_correlation`).
        valid: (N,) False where the orientation is a placeholder (dropped sample); default all valid.

    Raises:
        CalibrationError: No valid static orientation, no rotation, ambiguous or tilted axis, sign undecided.
    """
    omega_raw = np.asarray(omega_in_sensor, dtype=float)
    vertical, v_spread = vertical_in_sensor(world_from_sensor, window, valid)
    up_in_sensor = world_from_sensor.inv().apply(np.array([0.0, 0.0, 1.0]))
    if valid is not None:
        up_in_sensor[~np.asarray(valid, dtype=bool)] = np.nan
    # Heading-free rate: remove the rotation about the current vertical (turning, heading drift, magnetic
    # disturbance), i.e. keep -u x du/dt, the rate at which the vertical moves in the sensor frame.
    omega_in_sensor = omega_in_sensor - np.sum(omega_in_sensor * up_in_sensor, axis=1)[:, None] * up_in_sensor
    if borrowed is None:
        fa = functional_axis(omega_in_sensor, dt_s, segment, params)
        axis, source = fa.axis_in_sensor, "functional"
    else:
        axis = borrowed[1]
        w = np.linalg.norm(omega_in_sensor, axis=1)
        moving = np.isfinite(w) & (w > params.moving_rate_min_rad_s)
        fa = FunctionalAxis(axis, float("nan"), float(np.sum(w[moving]) * dt_s), float("nan"), 0)
        source = f"borrowed from {borrowed[0]}"
    sensor_from_static, tilt = frame_from_axes(vertical, axis)
    if tilt > params.max_axis_tilt_rad:
        raise CalibrationError(
            f"{segment}: rotation axis {np.degrees(tilt):.1f} deg out of the horizontal plane (limit "
            f"{np.degrees(params.max_axis_tilt_rad):.1f} deg): not a mediolateral axis"
        )
    if borrowed is not None:
        sign_rule = f"as {borrowed[0]} (transported)"
        flip = False
    elif sign_reference is not None:
        y_now = sensor_from_static.apply(np.array([0.0, 1.0, 0.0]))
        rate = sagittal_rate(omega_raw, y_now)
        if valid is not None:
            rate = np.where(np.asarray(valid, dtype=bool), rate, np.nan)
        flip, corr = sign_from_rate_correlation(segment, rate, sign_reference, params.moving_rate_min_rad_s)
        sign_rule = f"sagittal rate correlates with {sign_reference[0]} ({abs(corr):+.2f})"
    else:
        theta = sagittal_angle(sensor_from_static.inv().apply(up_in_sensor))
        big = np.isfinite(theta) & (np.abs(theta) >= 0.5 * np.nanmax(np.abs(theta)))
        observed = float(np.sign(np.median(theta[big])))
        expected = ANATOMICAL_EXCURSION_SIGN[segment]
        flip = observed != expected
        sign_rule = f"anatomy: large excursions {'+' if expected > 0 else '-'}"
    if flip:
        sensor_from_static = sensor_from_static * Rotation.from_euler("z", np.pi)
    idx = ("shank", "thigh", "trunk", "arm").index(segment)
    sensor_from_segment = sensor_from_static * Rotation.from_euler("y", params.static_pose_rad[idx])
    return SensorCalibration(
        segment=segment,
        device_id=device_id,
        sensor_from_segment_quat_wxyz=wxyz_from_rotation(sensor_from_segment),
        vertical_in_sensor=vertical,
        ml_axis_in_sensor=sensor_from_static.apply(np.array([0.0, 1.0, 0.0])),
        axis_source=source,
        axis_tilt_rad=tilt,
        axis_spread_rad=fa.spread_rad,
        axis_eigen_ratio=fa.eigen_ratio,
        rotation_rad=fa.rotation_rad,
        n_bouts=fa.n_bouts,
        static_vertical_spread_rad=v_spread,
        sign_rule=sign_rule,
    )
