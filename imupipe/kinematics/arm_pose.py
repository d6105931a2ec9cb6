"""An arm held against the trunk throughout: its static pose cannot be established from the trial.

The calibration takes the arm as hanging along the trunk in the static pose (``static_pose_rad`` of the arm equal
to the trunk's). With the arms folded on the chest, as clinical chair-rise protocols ask, the upper arm is flexed
~20 deg in every pose of the trial, the standing rest too, and nothing in the recording shows where hanging is:
the shoulder would read 0 where it is -20 deg and the arm segment 20 deg off, silently (issue 12: "a trial whose
posture cannot be established is refused, never calibrated silently the wrong way").

Physics that tells a held arm: a relaxed arm hangs under gravity, so while the trunk leans forward 20-50 deg in a
chair rise the shoulder turns by about as much (it stays near vertical in the world); an arm swinging forward
turns it more, a hand on a support too. An arm whose angle relative to the trunk stays within
:data:`HELD_MAX_SHOULDER_RANGE_RAD` while the trunk turns by at least :data:`HELD_MIN_TRUNK_RANGE_RAD` is held
on the trunk, and its only information, the constant shoulder angle, is exactly the unknown. The arm (and with it
the shoulder) is then refused with the reason and the remedy: a calibration recording of the session
(``calibration.trial``, arms hanging) or the declared static pose (``static_pose_rad``).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..rotations import compose
from .calibration import SensorCalibration, pose_index, sagittal_angle
from .params import AnglesParams

#: Largest 1st-99th percentile range of the measured shoulder (arm minus trunk sagittal angle) of an arm held on
#: the trunk [rad]: 10 deg, the skin artefact and fusion error of two segments (2.4-6.0 deg measured with the arms
#: folded, synthetic seeds 101-108) plus a fold that shifts a little; a hanging arm turns relative to the trunk
#: by about the trunk's lean (30-45 deg measured in every other synthetic strategy, >= 15 deg in any rise).
HELD_MAX_SHOULDER_RANGE_RAD = float(np.radians(10.0))
#: Least 1st-99th percentile range of the trunk's sagittal angle for the test to apply [rad]: 15 deg, a chair
#: rise leans the trunk 20-50 deg; a trial without such a lean (quiet standing) says nothing about the arm.
HELD_MIN_TRUNK_RANGE_RAD = float(np.radians(15.0))

_UP = np.array([0.0, 0.0, 1.0])


def _sagittal(rot: Rotation, ok: np.ndarray, cal: SensorCalibration) -> np.ndarray:
    theta = sagittal_angle(compose(rot, cal.sensor_from_segment).inv().apply(_UP))
    return np.where(ok, theta, np.nan)


def _range(values: np.ndarray) -> float:
    fin = values[np.isfinite(values)]
    return float(np.percentile(fin, 99) - np.percentile(fin, 1)) if fin.size else float("nan")


def held_arm_reason(
    rot: dict[str, Rotation],
    ok: dict[str, np.ndarray],
    cal: dict[str, SensorCalibration],
    params: AnglesParams,
) -> str | None:
    """Why the arm's static pose cannot be established (module docstring), or None when it can or the test does
    not apply (no arm or trunk calibration, too little trunk lean, a declared arm pose).

    Args:
        rot: Segment -> (N,) world_from_sensor.
        ok: Segment -> (N,) validity of the orientation.
        cal: Segment -> calibration on this trial.
        params: ``static_pose_rad``: a declared shoulder (arm angle unlike the trunk's in the static pose) says
            where the arm was held, and the test does not apply.
    """
    if "arm" not in cal or "trunk" not in cal:
        return None
    pose = params.static_pose_rad
    if pose[pose_index("arm")] != pose[pose_index("trunk")]:
        return None
    both = np.asarray(ok["arm"], dtype=bool) & np.asarray(ok["trunk"], dtype=bool)
    if not both.any():
        return None
    trunk = _sagittal(rot["trunk"], both, cal["trunk"])
    arm = _sagittal(rot["arm"], both, cal["arm"])
    return held_arm_reason_from_angles(trunk[both], arm[both])


def held_arm_reason_from_angles(trunk_rad: np.ndarray, arm_rad: np.ndarray) -> str | None:
    """The held-arm test (module docstring) on sagittal angles: the reason, or None.

    Args:
        trunk_rad: (M,) the trunk's sagittal angle [rad] (NaN ignored).
        arm_rad: (M,) the arm's sagittal angle [rad], same samples.
    """
    trunk = np.asarray(trunk_rad, dtype=float)
    shoulder = np.angle(np.exp(1j * (np.asarray(arm_rad, dtype=float) - trunk)))
    fin = np.isfinite(trunk)
    trunk_range = _range(np.unwrap(trunk[fin])) if fin.any() else float("nan")
    shoulder_range = _range(shoulder)
    if not (trunk_range >= HELD_MIN_TRUNK_RANGE_RAD and shoulder_range <= HELD_MAX_SHOULDER_RANGE_RAD):
        return None
    return (
        f"arm: held on the trunk throughout (the shoulder turns {np.degrees(shoulder_range):.1f} deg while the "
        f"trunk leans through {np.degrees(trunk_range):.0f} deg; a hanging arm would turn by about as much): arms "
        "folded? its hanging pose is never seen, so its angle cannot be established; record the session's "
        "standing pose with the arms hanging (calibration.trial) or declare the arm's angle in the static pose "
        "(angles.static_pose_rad)"
    )
