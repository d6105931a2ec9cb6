"""The real tibia sit-to-stand recording (Xsens MTw, 40 Hz, on-board orientation only, 68 dropped packets)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

REAL = (
    Path(__file__).resolve().parents[1]
    / "fixtures"
    / "xsens"
    / "opensim_fixtures"
    / "MT_012005D6-000_sit_to_stand-000_00B421ED.txt"
)


def tibia_inclination():
    """The tibia sensor's inclination [rad] on a uniform 40 Hz grid from its PacketCounter (NaN when dropped).

    The axis closest to vertical in the standing start (sensor x, along the tibia) against world z.
    """
    from imupipe.io.xsens_text import read_export
    from imupipe.rotations import rotation_from_wxyz

    rec = read_export(REAL)
    world_from_sensor = rotation_from_wxyz(rec.global_from_sensor_quat_wxyz).as_matrix()
    up_in_sensor = world_from_sensor[:, 2, :]  # world z expressed in the sensor frame
    axis = int(np.argmax(np.abs(up_in_sensor[0])))
    sign = np.sign(up_in_sensor[0, axis])
    incl = np.arccos(np.clip(sign * up_in_sensor[:, axis], -1.0, 1.0))
    k = rec.counter - rec.counter[0]
    out = np.full(int(k[-1]) + 1, np.nan)
    out[k] = incl
    return np.arange(out.size) / float(rec.rate_hz), out, rec
