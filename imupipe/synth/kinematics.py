"""Planar forward kinematics of the 4-segment chain, placed in the world, with analytic derivatives.

Frames: the subject's sagittal frame M (x anterior, y left, z up, origin on the floor below the ankle) is the
world frame (NWU, z up) turned by the heading: ``world_from_model = Rz(heading_rad)``. Each segment frame is M
turned by its absolute segment angle φ about +y (``model_from_segment = Ry(φ)``), with its origin at the joint
closest to the foot (ankle, knee, hip; the arm's at the shoulder, the top of the trunk). At zero every segment
frame is aligned with M; shank, thigh and trunk extend along their +z, the hanging arm along its -z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from imupipe.conventions import SEGMENTS

#: Segment lengths as fractions of body height (Winter, Biomechanics and Motor Control of Human Movement):
#: shank = knee - ankle (0.285 - 0.039), thigh = hip - knee (0.530 - 0.285), trunk = shoulder - hip
#: (0.818 - 0.530), arm = shoulder - wrist (upper arm 0.186 + forearm 0.146).
LENGTH_FRACTION_OF_HEIGHT: dict[str, float] = {"shank": 0.246, "thigh": 0.245, "trunk": 0.288, "arm": 0.332}
ANKLE_HEIGHT_FRACTION = 0.039

_Y = np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True)
class Body:
    """The simulated subject.

    Attributes:
        height_m: Body height [m].
        segment_lengths_m: Segment name -> length [m] (see :data:`LENGTH_FRACTION_OF_HEIGHT`).
        ankle_height_m: Height of the ankle joint above the floor [m].
        heading_rad: Yaw of the subject's anterior axis in the world (NWU: 0 = north, +pi/2 = west) [rad].
    """

    height_m: float
    segment_lengths_m: dict[str, float]
    ankle_height_m: float
    heading_rad: float

    @property
    def world_from_model(self) -> Rotation:
        """Rotation from the model's sagittal frame to the world: the heading about z."""
        return Rotation.from_rotvec([0.0, 0.0, self.heading_rad])


def make_body(height_m: float, heading_rad: float) -> Body:
    """Anthropometric body of the given height [m] facing ``heading_rad``."""
    lengths = {s: LENGTH_FRACTION_OF_HEIGHT[s] * height_m for s in SEGMENTS}
    return Body(height_m, lengths, ANKLE_HEIGHT_FRACTION * height_m, float(heading_rad))


@dataclass(frozen=True)
class SegmentMotion:
    """One segment's planar motion in the sagittal frame M, shape (N, ...).

    Attributes:
        angle_rad, rate_rad_s, acc_rad_s2: Absolute segment angle φ and its derivatives (N,).
        origin_in_model_m, origin_vel_in_model_mps, origin_acc_in_model_mps2: (N, 3) position of the segment
            origin relative to the floor point below the ankle, and its derivatives, in M.
    """

    angle_rad: np.ndarray
    rate_rad_s: np.ndarray
    acc_rad_s2: np.ndarray
    origin_in_model_m: np.ndarray
    origin_vel_in_model_mps: np.ndarray
    origin_acc_in_model_mps2: np.ndarray


def _ry_apply(angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Ry(angle) v for (N,) angles and (N, 3) vectors."""
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack([c * v[:, 0] + s * v[:, 2], v[:, 1], -s * v[:, 0] + c * v[:, 2]])


def chain_motion(body: Body, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, SegmentMotion]:
    """Segment motions from joint angles q, rates, accelerations (N, 4) [rad, rad/s, rad/s^2]."""
    phi, dphi, ddphi = (np.cumsum(np.asarray(x, dtype=float), axis=1) for x in (q, qd, qdd))
    n = phi.shape[0]
    origin = np.tile([0.0, 0.0, body.ankle_height_m], (n, 1))
    vel = np.zeros((n, 3))
    acc = np.zeros((n, 3))
    out: dict[str, SegmentMotion] = {}
    for j, seg in enumerate(SEGMENTS):
        out[seg] = SegmentMotion(phi[:, j], dphi[:, j], ddphi[:, j], origin, vel, acc)
        if seg == "arm":
            break
        # Distal end along the segment's +z: e = (sin φ, 0, cos φ), e' = φ' e_perp, e'' = φ'' e_perp - φ'^2 e.
        length = body.segment_lengths_m[seg]
        e = np.column_stack([np.sin(phi[:, j]), np.zeros(n), np.cos(phi[:, j])])
        e_perp = np.column_stack([np.cos(phi[:, j]), np.zeros(n), -np.sin(phi[:, j])])
        origin = origin + length * e
        vel = vel + length * dphi[:, j, None] * e_perp
        acc = acc + length * (ddphi[:, j, None] * e_perp - dphi[:, j, None] ** 2 * e)
    return out


def point_motion(
    body: Body,
    seg: SegmentMotion,
    r_in_segment_m: np.ndarray,
    rd_in_segment_mps: np.ndarray,
    rdd_in_segment_mps2: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration (N, 3) in the WORLD frame of a point r(t) given in the segment frame.

    :func:`point_motion_in_model` turned by the heading.
    """
    p, v, a = point_motion_in_model(seg, r_in_segment_m, rd_in_segment_mps, rdd_in_segment_mps2)
    rot = body.world_from_model
    return rot.apply(p), rot.apply(v), rot.apply(a)


def point_motion_in_model(
    seg: SegmentMotion,
    r_in_segment_m: np.ndarray,
    rd_in_segment_mps: np.ndarray,
    rdd_in_segment_mps2: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration (N, 3) in the sagittal frame M of a point r(t) given in the segment frame.

    With R = Ry(φ) and ω = φ' y (in the segment frame):
    p = o + R r,  p' = o' + R (ω × r + r'),  p'' = o'' + R (α × r + ω × (ω × r) + 2 ω × r' + r'').
    """
    n = seg.angle_rad.shape[0]
    r = np.broadcast_to(np.asarray(r_in_segment_m, dtype=float), (n, 3))
    rd = np.broadcast_to(np.asarray(rd_in_segment_mps, dtype=float), (n, 3))
    rdd = np.broadcast_to(np.asarray(rdd_in_segment_mps2, dtype=float), (n, 3))
    omega = seg.rate_rad_s[:, None] * _Y
    alpha = seg.acc_rad_s2[:, None] * _Y
    w_x_r = np.cross(omega, r)
    p = seg.origin_in_model_m + _ry_apply(seg.angle_rad, r)
    v = seg.origin_vel_in_model_mps + _ry_apply(seg.angle_rad, w_x_r + rd)
    a_local = np.cross(alpha, r) + np.cross(omega, w_x_r) + 2.0 * np.cross(omega, rd) + rdd
    a = seg.origin_acc_in_model_mps2 + _ry_apply(seg.angle_rad, a_local)
    return p, v, a


def world_from_segment(body: Body, seg: SegmentMotion) -> Rotation:
    """Orientation of the segment frame in the world: Rz(heading) Ry(φ), N rotations."""
    return body.world_from_model * Rotation.from_rotvec(seg.angle_rad[:, None] * _Y)


def model_point(body: Body, q: np.ndarray, segment: str, r_in_segment_m: np.ndarray) -> np.ndarray:
    """Static position (N, 3) in the sagittal frame M of a fixed point of ``segment`` at poses q (N, 4)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    zero = np.zeros_like(q)
    seg = chain_motion(body, q, zero, zero)[segment]
    r = np.broadcast_to(np.asarray(r_in_segment_m, dtype=float), (q.shape[0], 3))
    return seg.origin_in_model_m + _ry_apply(seg.angle_rad, r)
