"""The global frame of a trial (NWU or ENU), told from the data and checked against the headers.

The on-board orientation rotates the measured magnetic field into the global frame, where its horizontal part
points north: along +x in NWU, along +y in ENU. Files without a ``// Coordinate system`` line are NWU; at least one
ENU-labelled real file has north on +x, so the data decide and a disagreement with the header is a warning.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from imupipe.constants import GRAVITY_MPS2
from imupipe.io.streams import SyncedSensor
from imupipe.rotations import rotation_from_wxyz

if TYPE_CHECKING:
    from imupipe.io.record import SensorRecord

_FRAME_CHECK_SAMPLES = 2000


def detect_global_frame(sensor: SyncedSensor) -> str:
    """``"NWU"``, ``"ENU"`` or ``"unknown"`` from one sensor's on-board orientation and magnetometer.

    The measured field rotated into the global frame, ``mag_in_global = global_from_sensor @ mag_in_sensor``,
    has its horizontal part along north: +x in NWU, +y in ENU. The frame is told when the mean horizontal
    direction is within 30 degrees of one of them, and gravity (the rotated specific force) points along +z.
    """
    q, mag, acc = sensor.global_from_sensor_quat_wxyz, sensor.mag_in_sensor_au, sensor.acc_in_sensor_mps2
    if q is None or mag is None:
        return "unknown"
    every = max(1, q.shape[0] // _FRAME_CHECK_SAMPLES)  # the mean direction needs no more samples
    q, mag = q[::every], mag[::every]
    acc = acc[::every] if acc is not None else None
    ok = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(mag), axis=1)
    if acc is not None:
        ok &= np.all(np.isfinite(acc), axis=1)
    if ok.sum() < 1:
        return "unknown"
    rot = rotation_from_wxyz(q[ok])
    if acc is not None and np.mean(rot.apply(acc[ok])[:, 2]) < 0.5 * GRAVITY_MPS2:
        return "unknown"  # gravity not along +z: orientation not sensor -> global z-up
    horizontal = np.mean(rot.apply(mag[ok]), axis=0)[:2]
    if np.linalg.norm(horizontal) < 1e-3:
        return "unknown"
    heading_deg = float(np.degrees(np.arctan2(horizontal[1], horizontal[0])))
    if abs(heading_deg) < 30.0:
        return "NWU"
    if abs(heading_deg - 90.0) < 30.0:
        return "ENU"
    return "unknown"


def global_frame_of(
    records: Sequence[SensorRecord], sensors: Mapping[str, SyncedSensor]
) -> tuple[str, str | None, list[str]]:
    """The trial's global frame as detected from the data, what the headers say, and warnings on disagreement."""
    warnings: list[str] = []
    stated = sorted({r.header_global_frame for r in records if r.header_global_frame is not None})
    if len(stated) > 1:
        warnings.append(f"the headers state different coordinate systems: {', '.join(stated)}")
    header_frame = stated[0] if len(stated) == 1 else None
    detected = {dev: detect_global_frame(s) for dev, s in sensors.items()}
    told = sorted({f for f in detected.values() if f != "unknown"})
    if len(told) > 1:
        warnings.append(f"sensors disagree on the global frame: {detected}")
        return "unknown", header_frame, warnings
    frame = told[0] if told else "unknown"
    if frame != "unknown" and header_frame is not None and header_frame != frame:
        warnings.append(
            f"header says coordinate system {header_frame} but the data show north along "
            f"{'+x' if frame == 'NWU' else '+y'} ({frame}); using {frame}"
        )
    return frame, header_frame, warnings
