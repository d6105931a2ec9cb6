"""OpenSim ``.mot`` joint-angle files: ISB signs, degrees, and a header that says so.

Layout (what OpenSim 4.6's ``STOFileAdapter`` / legacy ``Storage`` read)::

    <name>
    version=1
    nRows=<N>
    nColumns=<M>            # time included
    inDegrees=yes
    <free-text lines: the sign convention>
    endheader
    time<TAB>hip_flexion_r<TAB>...
    0.000000<TAB>...

Columns are named after the Rajagopal (2015) model's coordinates, whose signs are ISB (hip flexion +, knee
flexion +, ankle dorsiflexion +, shoulder flexion +); values are ``ISB_SIGN[joint] * degrees(q_joint)`` from the
contract's radians (:mod:`imupipe.conventions`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from imupipe.conventions import ISB_SIGN, JOINTS
from imupipe.errors import InputFormatError
from imupipe.io.fixed_text import write_fixed_table

#: Contract joint -> OpenSim coordinate name (Rajagopal 2015, right side; signs there are ISB).
OPENSIM_COORDINATE: dict[str, str] = {
    "ankle": "ankle_angle_r",
    "knee": "knee_angle_r",
    "hip": "hip_flexion_r",
    "shoulder": "arm_flex_r",
}
_CONVENTION_LINES = (
    "Joint angles in degrees, ISB signs: hip flexion +, knee flexion +, ankle dorsiflexion +, shoulder flexion +.",
    "Written by imupipe from the contract's sagittal angles (rotation about the left-pointing axis).",
)


def write_mot(
    path: str | os.PathLike[str],
    time_s: np.ndarray,
    angles_rad_by_joint: Mapping[str, np.ndarray],
    *,
    name: str = "imupipe_joint_angles",
) -> None:
    """Write joint angles (contract convention, radians) as an OpenSim ``.mot`` in ISB degrees.

    Args:
        path: Output file (written atomically).
        time_s: (N,) time [s].
        angles_rad_by_joint: Joint name (``ankle, knee, hip, shoulder``; any subset) -> (N,) angle [rad]. NaN is
            written as ``nan`` (OpenSim reads it as NaN).
        name: The first header line.
    """
    t = np.asarray(time_s, dtype=float)
    joints = [j for j in JOINTS if j in angles_rad_by_joint]
    unknown = sorted(set(angles_rad_by_joint) - set(JOINTS))
    if unknown:
        raise ValueError(f"write_mot: not joints of the contract: {unknown}")
    cols = [t] + [ISB_SIGN[j] * np.degrees(np.asarray(angles_rad_by_joint[j], dtype=float)) for j in joints]
    for j, c in zip(joints, cols[1:], strict=True):
        if c.shape != t.shape:
            raise ValueError(f"write_mot: {j} has shape {c.shape}, time has {t.shape}")
    lines = [
        name,
        "version=1",
        f"nRows={t.shape[0]}",
        f"nColumns={len(cols)}",
        "inDegrees=yes",
        *_CONVENTION_LINES,
        "endheader",
        "\t".join(["time", *(OPENSIM_COORDINATE[j] for j in joints)]),
    ]
    # OpenSim reads "nan" as NaN; an infinite value is written as "nan" too.
    cols = [np.where(np.isfinite(c), c, np.nan) for c in cols]
    seps = b"\t" * (len(cols) - 1) + b"\n"
    write_fixed_table(path, "\n".join(lines) + "\n", cols, [6] * len(cols), seps)


@dataclass(frozen=True)
class MotTable:
    """A ``.mot`` read back: header key/values, column labels (``time`` first) and the (N, M) data."""

    name: str
    metadata: dict[str, str]
    labels: tuple[str, ...]
    data: np.ndarray

    def column(self, label: str) -> np.ndarray:
        """The column named ``label`` (N,)."""
        return self.data[:, self.labels.index(label)]


def read_mot(path: str | os.PathLike[str]) -> MotTable:
    """Parse a ``.mot`` the way OpenSim's ``STOFileAdapter`` does: name line, ``key=value`` lines (free text
    ignored) up to ``endheader``, a tab-separated label row, then rows of numbers; nRows/nColumns are checked."""
    with open(path, encoding="utf-8") as fh:
        lines = fh.read().splitlines()
    try:
        end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    except StopIteration as err:
        raise InputFormatError(f"{path}: no 'endheader' line") from err
    meta = dict(line.split("=", 1) for line in lines[1:end] if "=" in line)
    labels = tuple(lines[end + 1].split("\t"))
    rows = [line.split("\t") for line in lines[end + 2 :] if line.strip()]
    try:
        data = np.array(rows, dtype=float).reshape(len(rows), len(labels))
    except ValueError as err:
        raise InputFormatError(f"{path}: data rows do not match the {len(labels)} labels") from err
    if int(meta.get("nRows", len(rows))) != len(rows) or int(meta.get("nColumns", len(labels))) != len(
        labels
    ):
        raise InputFormatError(
            f"{path}: nRows/nColumns disagree with the table ({len(rows)} x {len(labels)})"
        )
    return MotTable(name=lines[0], metadata=meta, labels=labels, data=data)
