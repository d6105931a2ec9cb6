"""When the seat bears load: seat-off and seat-on from the kinematics (seed 003 §4.1: the seat is support).

The criterion is the height of the hip joint centre (forward kinematics of the model, foot fixed): seated, it
rests at the height of the seat; the seat bears load until the hip has risen ``clearance_m`` above its seated
height (seat-off, in a sit-to-stand) and again from the instant it comes down within ``clearance_m`` of it
(seat-on, in a stand-to-sit). A seated rest's own height is its median, so a rest that sits lower or higher than
another is judged on its own; a motion without phases (a simulation) uses one reference height.

Seat contact is load, not posture: which rests are seated is the one posture classifier's verdict
(:mod:`imupipe.kinematics.seatedness`, through the motion stage's phases of kind ``PostureClass.SEATED``); this
module only grows each seated rest to the instants the seat starts and stops bearing load.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


def joint_height_m(pin_model: object, q: np.ndarray, joint: str) -> np.ndarray:
    """World z [m] of the origin of ``joint`` (its axis in the sagittal plane) along q (N, n)."""
    import pinocchio as pin

    jid = pin_model.getJointId(joint)  # type: ignore[attr-defined]
    if jid >= pin_model.njoints:  # type: ignore[attr-defined]
        raise KeyError(f"the model has no joint {joint!r}")
    data = pin_model.createData()  # type: ignore[attr-defined]
    out = np.empty(len(q))
    for k, qk in enumerate(np.asarray(q, dtype=float)):
        pin.forwardKinematics(pin_model, data, qk)
        out[k] = data.oMi[jid].translation[2]
    return out


@dataclass(frozen=True)
class SeatContact:
    """Where the seat bears load, and the events.

    Attributes:
        contact: (N,) bool, True while the seat is support.
        reference_m: Hip height of each seated rest [m] (median), in order.
        seat_off_s: Time of each seat-off (last sample on the seat, then the hip rises above the clearance).
        seat_on_s: Time of each seat-on (first sample back within the clearance).
    """

    contact: np.ndarray
    reference_m: tuple[float, ...]
    seat_off_s: tuple[float, ...]
    seat_on_s: tuple[float, ...]


def seat_contact(
    time_s: np.ndarray, hip_z_m: np.ndarray, rests: Sequence[tuple[int, int]], clearance_m: float
) -> SeatContact:
    """Grow each seated rest ``(start, end)`` (sample indices, inclusive) forward to its seat-off and backward
    to its seat-on: the samples next to it whose hip height stays within ``clearance_m`` of its median."""
    t = np.asarray(time_s, dtype=float)
    z = np.asarray(hip_z_m, dtype=float)
    contact = np.zeros(z.size, dtype=bool)
    refs: list[float] = []
    offs: list[float] = []
    ons: list[float] = []
    for start, end in rests:
        ref = float(np.nanmedian(z[start : end + 1]))
        refs.append(ref)
        on = ~(z > ref + clearance_m)  # NaN (a gap) counts as still seated: no event made up
        lo, hi = start, end
        while lo > 0 and on[lo - 1]:
            lo -= 1
        while hi < z.size - 1 and on[hi + 1]:
            hi += 1
        contact[lo : hi + 1] = True
        if lo > 0:
            ons.append(float(t[lo]))
        if hi < z.size - 1:
            offs.append(float(t[hi]))
    return SeatContact(contact, tuple(refs), tuple(offs), tuple(ons))


def seat_contact_free(hip_z_m: np.ndarray, reference_m: float, clearance_m: float) -> np.ndarray:
    """Seat contact of a motion without phases (a simulation): hip within ``clearance_m`` of ``reference_m``."""
    return np.asarray(hip_z_m, dtype=float) <= reference_m + clearance_m
