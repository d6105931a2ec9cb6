"""The contract's conventions, declared once (see ``shared/notes/contract.md``).

World frame: z up, gravity -9.81 m/s^2 along z. Sagittal plane: x forward (anterior), z up, y to the subject's
left. The planar human model is a serial chain from a fixed foot: ``shank, thigh, trunk, arm`` (the arm hangs
from the top of the trunk). Generalized coordinates ``q = [ankle, knee, hip, shoulder]`` are the rotation of each
segment relative to its parent about the mediolateral axis pointing left (+y, right-hand rule), in radians,
all zero when standing upright with the arms hanging along the trunk. Segment angles are the absolute rotations
about the same axis::

    shank = ankle, thigh = shank + knee, trunk = thigh + hip, arm = trunk + shoulder

Seated, for example: shank ~ +0.3, thigh ~ -1.45, knee ~ -1.75, hip ~ +1.6.

Clinical exports (OpenSim .mot) use ISB signs in degrees: hip flexion +, knee flexion +, ankle dorsiflexion +.
"""

from __future__ import annotations

import numpy as np

from imupipe.constants import GRAVITY_MPS2

SEGMENTS: tuple[str, ...] = ("shank", "thigh", "trunk", "arm")
JOINTS: tuple[str, ...] = ("ankle", "knee", "hip", "shoulder")
#: The eight coordinates of the contract (``angles.csv``), joints first, then segments.
ANGLE_NAMES: tuple[str, ...] = JOINTS + SEGMENTS
#: Parent of each segment in the chain (the shank hangs from the fixed foot).
PARENT_SEGMENT: dict[str, str] = {"shank": "foot", "thigh": "shank", "trunk": "thigh", "arm": "trunk"}
#: The joint whose rotation moves each segment relative to its parent.
JOINT_OF_SEGMENT: dict[str, str] = dict(zip(SEGMENTS, JOINTS, strict=True))
#: Gravity in the world frame (z up) [m/s^2]; its norm :data:`imupipe.constants.GRAVITY_MPS2` (re-exported).
GRAVITY_IN_WORLD_MPS2 = np.array([0.0, 0.0, -GRAVITY_MPS2])
#: Mediolateral axis (pointing left) in the world frame: every sagittal angle is a rotation about it.
MEDIOLATERAL_AXIS_IN_WORLD = np.array([0.0, 1.0, 0.0])

#: ISB sign of each joint relative to the contract: ISB value = sign * contract value.
#: Contract ankle + = shank rotated about +y (left) = tibia tilted forward over the foot = dorsiflexion +.
#: Contract knee + = thigh rotated backward relative to the shank, i.e. knee extension beyond straight: ISB knee
#: flexion is -knee. Contract hip + = trunk rotated forward relative to the thigh = hip flexion +. Contract
#: shoulder + swings the hanging arm backward (a rotation about +y takes -z towards -x) = shoulder extension.
ISB_SIGN: dict[str, float] = {"ankle": 1.0, "knee": -1.0, "hip": 1.0, "shoulder": -1.0}


def segment_from_joint_angles(q: np.ndarray) -> np.ndarray:
    """Absolute segment angles [rad] from joint angles [rad]: cumulative sum along the chain. Shape (..., 4)."""
    return np.cumsum(np.asarray(q, dtype=float), axis=-1)


def joint_from_segment_angles(segment: np.ndarray) -> np.ndarray:
    """Joint angles [rad] from absolute segment angles [rad] (inverse of :func:`segment_from_joint_angles`)."""
    s = np.asarray(segment, dtype=float)
    return np.diff(s, axis=-1, prepend=0.0)


def joint_weights(coordinate: str) -> dict[str, float]:
    """A contract coordinate as a combination of the joints: ``coordinate = sum_j w_j q_j``, ``{joint: w_j}``.

    A joint is itself (``{"knee": 1.0}``); a segment angle is the sum of the joints from the foot up to it
    (``thigh = ankle + knee``: ``{"ankle": 1.0, "knee": 1.0}``).

    Raises:
        KeyError: ``coordinate`` is neither a joint nor a segment of the contract.
    """
    if coordinate in JOINTS:
        return {coordinate: 1.0}
    if coordinate in SEGMENTS:
        return {j: 1.0 for j in JOINTS[: SEGMENTS.index(coordinate) + 1]}
    raise KeyError(f"{coordinate!r} is neither a joint {JOINTS} nor a segment {SEGMENTS}")
