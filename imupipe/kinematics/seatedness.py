"""Seated or standing from the legs' angles: the one posture classifier, and its labels.

Physics: seated, the thigh is about horizontal (contract: thigh -1.45 rad, knee -1.75 rad) and the shank tilted
forward (+0.3 rad); standing, every segment is about vertical (0). The thigh's inclination is the strongest cue
(it turns through ~80 deg between the postures, and no other everyday movement turns it past ~35 deg while
standing: walking swings it +-0.4 rad); the knee carries the same information with the shank's; the shank alone
is a weak cue (17-40 deg seated, 0-10 deg standing), used only without a thigh. Trunk and arm do not tell sitting
from standing and are never used.

*Seatedness* of a pose, for the posture coordinates j present (:func:`posture_coordinates`)::

    x_j = sign_j q_j                        (sign_j = sign of the contract's seated pose: seated x_j > 0)
    n_j = (x_j - L0_j) / (L1_j - L0_j)      (0 at the standing level L0_j, 1 at the seated level L1_j)
    s   = sum_j w_j n_j / sum_j w_j

On the physical levels (L0 = 0 upright, L1 = the contract's seated pose) this is :func:`classify_pose`; on the
levels a recording shows (:mod:`imupipe.motion.posture`) it is the time series the phases are found from. Every
posture label in the package is a :class:`PostureClass`, whichever cue gave it (these angles, or the thigh's turn
and the heights of :mod:`imupipe.kinematics.posture` and :mod:`imupipe.kinematics.static` before the angles
exist). It lives in ``kinematics``, the lowest package that needs it: the static pose is chosen there.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from enum import StrEnum

import numpy as np


class PostureClass(StrEnum):
    """A posture label (a ``str``: the result files keep the words they always had)."""

    #: Every posture coordinate near upright.
    STANDING = "standing"
    #: The legs at (or towards) the contract's seated pose.
    SEATED = "seated"
    #: Not decided (no posture coordinate, or a cue too weak).
    UNKNOWN = "unknown"
    #: Bent the other way than sitting by more than half a seated pose: no body takes it, the angles are wrong.
    IMPLAUSIBLE = "implausible"


#: Typical seated pose [rad] (contract) and the weight of each coordinate in the seatedness.
SEATED_POSE_RAD: dict[str, float] = {"thigh": -1.45, "knee": -1.75, "hip": 1.6, "shank": 0.3, "ankle": 0.3}
SCORE_WEIGHT: dict[str, float] = {"thigh": 1.0, "knee": 1.0, "hip": 1.0, "shank": 0.5, "ankle": 0.5}
#: Coordinates that never vote on posture.
NOT_POSTURE = ("trunk", "arm", "shoulder")
#: Seatedness below which a pose bends the legs the other way than sitting by more than half a seated pose (a
#: thigh 40 deg behind vertical, a knee hyperextended by 50 deg): no body takes it, the angles are wrong (e.g. a
#: seated rest calibrated as the upright pose makes the standing pose read so).
IMPLAUSIBLE_BELOW = -0.5


def posture_coordinates(names: Iterable[str]) -> tuple[str, ...]:
    """The coordinates that vote on posture, strongest cue first.

    Args:
        names: The coordinates present (contract names).

    Returns:
        Thigh and knee when either is present; else the shank (or the ankle, the same angle); else the hip; else
        any coordinate that is not trunk, arm or shoulder (an inclination given under another name).
    """
    present = list(names)
    legs = [k for k in ("thigh", "knee") if k in present]
    if legs:
        return tuple(legs)
    for k in ("shank", "ankle", "hip"):
        if k in present:
            return (k,)
    return tuple(k for k in present if k not in NOT_POSTURE and k not in SEATED_POSE_RAD)


def classify_pose(pose_rad: Mapping[str, float], threshold: float = 0.5) -> tuple[PostureClass, float]:
    """Posture of one pose on the physical levels, and its seatedness.

    The seatedness is that of the module docstring with L0 = 0 (upright) and L1 = the contract's seated pose, over
    the posture coordinates present (:func:`posture_coordinates`).

    Args:
        pose_rad: Coordinate name -> angle [rad] (contract convention, calibrated).
        threshold: Seatedness from which the pose is seated (0.5: half-way).

    Returns:
        ``(SEATED | STANDING | IMPLAUSIBLE | UNKNOWN, seatedness)``: ``UNKNOWN`` (seatedness NaN) when no posture
        coordinate is finite; ``IMPLAUSIBLE`` below :data:`IMPLAUSIBLE_BELOW`.
    """
    names = posture_coordinates(k for k, v in pose_rad.items() if np.isfinite(v))
    num = den = 0.0
    for k in names:
        ref = SEATED_POSE_RAD.get(k, 1.0)
        w = SCORE_WEIGHT.get(k, 1.0)
        num += w * float(pose_rad[k]) / ref
        den += w
    if den == 0.0:
        return PostureClass.UNKNOWN, float("nan")
    s = num / den
    if s < IMPLAUSIBLE_BELOW:
        return PostureClass.IMPLAUSIBLE, float(s)
    return (PostureClass.SEATED if s >= threshold else PostureClass.STANDING), float(s)


def posture_by_heights(combined_m: Sequence[float], min_rise_m: float) -> list[PostureClass]:
    """Posture of each still window from the height changes of the movements between them.

    A window is standing when the body comes down by at least ``min_rise_m`` after it or rose by as much before
    it, seated in the mirror case; ``UNKNOWN`` when neither or both hold (a change too small, or contradictory).

    Args:
        combined_m: Height change of each movement between consecutive still windows [m] (NaN: untrusted).
        min_rise_m: Least height change that tells the postures apart [m] (typ. 0.1).

    Returns:
        The ``len(combined_m) + 1`` windows' postures, in order.
    """
    out = []
    for j in range(len(combined_m) + 1):
        before = combined_m[j - 1] if j > 0 else float("nan")
        after = combined_m[j] if j < len(combined_m) else float("nan")
        standing = after <= -min_rise_m or before >= min_rise_m
        seated = after >= min_rise_m or before <= -min_rise_m
        out.append(
            PostureClass.STANDING
            if standing and not seated
            else PostureClass.SEATED
            if seated and not standing
            else PostureClass.UNKNOWN
        )
    return out
