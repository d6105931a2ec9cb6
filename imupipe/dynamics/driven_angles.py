"""The recorded angles a planar model is driven with: every model joint measured, or the shoulder held.

Without an arm sensor the shoulder is not measured; in the usual sit-to-stand protocol the arms are kept still
relative to the trunk, so the control and interaction stages hold it at a configured angle
(:meth:`imupipe.kinematics.AnglesResult.with_held_shoulder`) and say so in their result files
(``held_joints``). Every other joint shapes the motion and must be measured.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from imupipe.errors import ModelError
from imupipe.kinematics.result import AnglesResult

#: Why a held joint is held, as ``control.json`` and ``balance.json`` say it.
HELD_REASON = "no arm sensor: held at control.shoulder_if_unmeasured_rad"


def hold_unmeasured_shoulder(
    angles: AnglesResult, joints: Iterable[str], shoulder_rad: float
) -> tuple[AnglesResult, dict[str, float]]:
    """``angles`` with the shoulder held when the model needs it and no arm sensor measured it.

    Args:
        angles: The recorded angles.
        joints: The model's joint names.
        shoulder_rad: The shoulder angle relative to the trunk to hold [rad].

    Returns:
        The angles (a copy with the shoulder held at ``shoulder_rad``, or ``angles`` itself), and the joints so
        held (``{"shoulder": shoulder_rad}``, or ``{}`` when none): the control and interaction stages drive and
        weigh the same body.
    """
    if "shoulder" in joints and "shoulder" not in angles.available and "trunk" in angles.available:
        return angles.with_held_shoulder(shoulder_rad), {"shoulder": float(shoulder_rad)}
    return angles, {}


def held_joints_json(held: Mapping[str, float]) -> dict[str, Any]:
    """The ``held_joints`` block of control.json and balance.json.

    Args:
        held: Joint name -> held angle [rad] (:func:`hold_unmeasured_shoulder`).

    Returns:
        ``{joint: {"value_rad": angle, "reason": HELD_REASON}}``.
    """
    return {j: {"value_rad": v, "reason": HELD_REASON} for j, v in held.items()}


def model_angles(
    angles: AnglesResult, joint_names: Iterable[str], shoulder_if_unmeasured_rad: float
) -> tuple[AnglesResult, dict[str, float]]:
    """The angles the model is driven with, and the joints held constant because no sensor measured them.

    Only the shoulder may be held (no arm sensor: the arms kept still relative to the trunk, as in the usual
    sit-to-stand protocol): every other joint shapes the motion and must be measured.

    Args:
        angles: The recorded angles.
        joint_names: The model's joints, in order.
        shoulder_if_unmeasured_rad: The shoulder angle to hold when no arm sensor measured it [rad].

    Returns:
        The angles (:func:`hold_unmeasured_shoulder`) and the held joints.

    Raises:
        ModelError: A model joint other than the shoulder is unavailable, naming why (angles stage).
    """
    joints = list(joint_names)
    angles, held = hold_unmeasured_shoulder(angles, joints, shoulder_if_unmeasured_rad)
    absent = [j for j in joints if j not in angles.available]
    if absent:
        why = "; ".join(f"{j}: {angles.unavailable.get(j, 'not measured')}" for j in absent)
        raise ModelError(
            f"control: the model needs joint angle(s) {absent} ({why}); without an arm sensor only the shoulder "
            "is held (control.shoulder_if_unmeasured_rad)"
        )
    return angles, held
