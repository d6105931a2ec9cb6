"""``angles.csv`` and ``angle_derivatives.csv`` (contract): fixed columns, radians, byte-reproducible text."""

from __future__ import annotations

import io
import os

import numpy as np

from ..kinematics.result import ANGLE_NAMES, AnglesResult
from .atomic import write_text

#: The contract's columns of ``angles.csv``, in order.
ANGLES_CSV_COLUMNS: tuple[str, ...] = ("time_s",) + ANGLE_NAMES
#: Fixed float format (radians, seconds): the same numbers always give the same bytes.
FLOAT_FORMAT = "%.9f"


def _table_text(columns: tuple[str, ...], data: np.ndarray) -> str:
    buf = io.StringIO()
    np.savetxt(buf, data, fmt=FLOAT_FORMAT, delimiter=",", header=",".join(columns), comments="")
    return buf.getvalue()


def angles_table(result: AnglesResult) -> np.ndarray:
    """(N, 9) array ``time_s, ankle, knee, hip, shoulder, shank, thigh, trunk, arm`` [s, rad]."""
    t = np.asarray(result.time_s, dtype=float)
    return np.column_stack([t - t[0]] + [result.q[name] for name in ANGLE_NAMES])


def write_angles_csv(path: str | os.PathLike[str], result: AnglesResult) -> None:
    """Write ``angles.csv`` atomically: contract columns, radians, time from 0, NaN where unavailable."""
    write_text(path, _table_text(ANGLES_CSV_COLUMNS, angles_table(result)))


def write_angle_derivatives_csv(path: str | os.PathLike[str], result: AnglesResult) -> None:
    """Write ``time_s, <name>_dot..., <name>_ddot...`` [rad/s, rad/s^2] atomically, same rows as angles.csv."""
    t = np.asarray(result.time_s, dtype=float)
    cols = ("time_s",) + tuple(f"{n}_dot" for n in ANGLE_NAMES) + tuple(f"{n}_ddot" for n in ANGLE_NAMES)
    data = np.column_stack(
        [t - t[0]] + [result.qd[n] for n in ANGLE_NAMES] + [result.qdd[n] for n in ANGLE_NAMES]
    )
    write_text(path, _table_text(cols, data))
