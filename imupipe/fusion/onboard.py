"""Fusion mode ``"onboard"``: each sensor's orientation is the one its file already holds (Xsens XKF3hm).

Many MT Manager exports carry only the on-board estimate (``Quat_q0..q3``, ``Mat[r][c]`` or ``Roll Pitch Yaw``),
maybe with ``Acc_*``, and no gyroscope, so the filter of :mod:`.orientation` cannot run. This mode passes the
on-board orientation through, converted to the fusion's z-up world, as the same :class:`SensorOrientation` the
filter returns:

- ``world_from_sensor = world_from_global * global_from_sensor``, where ``global`` is the file's frame. NWU and
  ENU are z up and kept as they are (``world_from_global`` = identity; the label says where north is); NED
  (z down) is turned into NWU by ``world_from_global = Rx(pi)`` (N stays, E -> -W, D -> -U). Which one a file is
  in: the frame the trial's data show (:func:`imupipe.io.frames.detect_global_frame`, needs a magnetometer), else
  the header's ``// Coordinate system:``, else NWU (exports without that line are NWU); where an accelerometer is
  present, gravity decides whether z is up or down, because it is measured while the header is only stated.
- Rows without a usable on-board sample (dropped packets, NaN quaternions) are NaN in every array: there is no
  rate to bridge them with, and :func:`imupipe.kinematics.compute_angles` reads a non-finite quaternion as
  invalid. Rows filled by ``input.max_interp_gap`` (slerp) are kept, as the user asked for them.
- ``attitude_std_rad`` is not estimated: the tilt columns (world x, y) are ``onboard_attitude_std_rad`` (the MTw
  datasheet's dynamic roll/pitch accuracy) and the heading column (world z) ``mag_heading_std_rad``. The gyro
  bias is zero and the accelerometer/magnetometer flags are 0 ("no update used"): the filter did not run.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from imupipe.errors import CalibrationError
from imupipe.fusion.params import STANDARD_GRAVITY_MPS2, FusionParams
from imupipe.fusion.result import SensorOrientation
from imupipe.io.streams import SyncedSensor, SyncedTrial
from imupipe.rotations import rotation_from_wxyz, wxyz_from_rotation

#: Columns that carry an on-board orientation, named in the error of a file without one.
ONBOARD_COLUMNS = "Quat_q0..q3 (or Quat_w..z), Mat[1][1]..Mat[3][3] or Roll Pitch Yaw"
#: world (z up, north on +x) from an NED global frame: a half turn about north.
NWU_FROM_NED = Rotation.from_rotvec([math.pi, 0.0, 0.0])


def _frame_stated(trial: SyncedTrial) -> tuple[str, str]:
    """The file's global frame as far as the data or the header tell it, and where that came from."""
    if trial.global_frame in ("NWU", "ENU"):
        return trial.global_frame, "data"
    header = (trial.header_global_frame or "").upper()
    if header in ("NWU", "ENU", "NED"):
        return header, "header"
    return "NWU", "default (no '// Coordinate system' line: NWU)"


def _mean_up_specific_force_mps2(sensor: SyncedSensor, usable: np.ndarray) -> float | None:
    """Mean of the specific force rotated into the file's global frame, along its z axis [m/s^2]: ~+g when the
    frame is z up, ~-g when z down (the mean body acceleration over a recording is ~0). None without acc."""
    acc, quat = sensor.acc_in_sensor_mps2, sensor.global_from_sensor_quat_wxyz
    if acc is None or quat is None:
        return None
    ok = usable & np.all(np.isfinite(acc), axis=1)
    if not ok.any():
        return None
    return float(np.mean(rotation_from_wxyz(quat[ok]).apply(acc[ok])[:, 2]))


def world_frame_of_onboard(trial: SyncedTrial) -> tuple[str, Rotation, dict[str, Any]]:
    """The fusion world of the trial's on-board orientations: its label (``"NWU"``/``"ENU"``), the rotation
    ``world_from_global`` applied to every sensor, and the evidence (JSON-ready).

    Raises:
        CalibrationError: The sensors' accelerometers disagree on whether the file's z axis is up or down.
    """
    frame, source = _frame_stated(trial)
    up: dict[str, float] = {}
    for dev, s in trial.sensors.items():
        value = _mean_up_specific_force_mps2(s, _usable(s))
        if value is not None and abs(value) > 0.5 * STANDARD_GRAVITY_MPS2:
            up[dev] = value
    z_down = {dev for dev, v in up.items() if v < 0.0}
    if z_down and len(z_down) != len(up):
        raise CalibrationError(
            f"fusion: the on-board orientations disagree on the vertical: gravity points down in the global frame "
            f"of {', '.join(sorted(z_down))} and up in that of {', '.join(sorted(set(up) - z_down))}"
        )
    if up:
        # Gravity is measured; the frame's z sense follows it whatever the header says.
        is_ned = bool(z_down)
        if is_ned != (frame == "NED"):
            source = f"{source}, overruled by gravity (z {'down' if is_ned else 'up'})"
        frame = "NED" if is_ned else ("NWU" if frame == "NED" else frame)
    evidence: dict[str, Any] = {"onboard_global_frame": frame, "onboard_global_frame_source": source}
    if frame == "NED":
        return "NWU", NWU_FROM_NED, evidence
    return frame, Rotation.identity(), evidence


def _usable(sensor: SyncedSensor) -> np.ndarray:
    """(N,) rows with an on-board orientation that is a finite, unit-ish quaternion (sampled or interpolated)."""
    quat = sensor.global_from_sensor_quat_wxyz
    n = sensor.valid.shape[0]
    if quat is None:
        return np.zeros(n, dtype=bool)
    present = np.asarray(sensor.valid, dtype=bool)
    if sensor.interpolated is not None:
        present = present | np.asarray(sensor.interpolated, dtype=bool)
    finite = np.all(np.isfinite(quat), axis=1)
    norm = np.linalg.norm(np.where(finite[:, None], quat, 0.0), axis=1)
    return present & finite & (norm > 0.5)


def orientation_from_onboard(
    sensor: SyncedSensor, params: FusionParams, world_from_global: Rotation, evidence: dict[str, Any]
) -> SensorOrientation:
    """One sensor's :class:`~imupipe.fusion.result.SensorOrientation` from its on-board orientation.

    Raises:
        CalibrationError: The file has no on-board orientation, or none of its rows holds a usable one.
    """
    dev = sensor.device_id
    quat_in_global = sensor.global_from_sensor_quat_wxyz
    if quat_in_global is None:
        raise CalibrationError(
            f'fusion: sensor {dev} has no on-board orientation: [fusion] mode = "onboard" needs the columns '
            f"{ONBOARD_COLUMNS}",
            device_id=dev,
        )
    usable = _usable(sensor)
    if not usable.any():
        raise CalibrationError(
            f"fusion: sensor {dev} has no row with a finite on-board orientation", device_id=dev
        )
    n = usable.shape[0]
    quat = np.full((n, 4), np.nan)
    world_from_sensor = world_from_global * rotation_from_wxyz(quat_in_global[usable])
    quat[usable] = wxyz_from_rotation(world_from_sensor)
    std = np.full((n, 3), np.nan)
    std[usable] = [
        params.onboard_attitude_std_rad,
        params.onboard_attitude_std_rad,
        params.mag_heading_std_rad,
    ]
    bias = np.where(usable[:, None], 0.0, np.nan)
    stats: dict[str, Any] = {
        "mode": "onboard",
        "source": "on-board orientation (Xsens XKF3hm) from the file",
        "samples": int(usable.sum()),
        "invalid_rows": int(n - usable.sum()),
        **evidence,
    }
    return SensorOrientation(
        world_from_sensor_quat_wxyz=quat,
        attitude_std_rad=std,
        gyro_bias_rad_s=bias,
        filtered_quat_wxyz=quat.copy(),
        acc_flag=np.zeros(n, dtype=np.int8),
        mag_flag=np.zeros(n, dtype=np.int8),
        stats=stats,
    )
