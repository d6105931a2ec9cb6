"""Stick figure of the planar 4-segment model: joint positions from segment angles (pure numpy)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

#: Segment length as a fraction of body height (ankle-knee, knee-hip, hip-shoulder, shoulder-fingertip),
#: rounded from de Leva (1996) / Winter's tables; for drawing only.
SEGMENT_FRACTIONS: dict[str, float] = {"shank": 0.246, "thigh": 0.245, "trunk": 0.288, "arm": 0.33}


def stick_points(segment_angles: np.ndarray, lengths_m: Mapping[str, float]) -> np.ndarray:
    """(N, 5, 3) points ankle, knee, hip, shoulder, hand in the world frame (x forward, y left, z up) [m].

    Args:
        segment_angles: (N, 4) absolute angles of shank, thigh, trunk, arm about +y [rad], 0 upright (the arm
            hanging down). A rotation by ``a`` about +y maps the up direction to ``(sin a, 0, cos a)``.
        lengths_m: Segment lengths [m] by name.
    """
    a = np.asarray(segment_angles, dtype=float)
    n = a.shape[0]
    pts = np.zeros((n, 5, 3))
    for i, seg in enumerate(("shank", "thigh", "trunk")):
        d = np.stack([np.sin(a[:, i]), np.zeros(n), np.cos(a[:, i])], axis=1)
        pts[:, i + 1] = pts[:, i] + lengths_m[seg] * d
    hang = np.stack([-np.sin(a[:, 3]), np.zeros(n), -np.cos(a[:, 3])], axis=1)
    pts[:, 4] = pts[:, 3] + lengths_m["arm"] * hang
    return pts
