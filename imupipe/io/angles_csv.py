"""``angles.csv`` and ``angle_derivatives.csv`` (contract): fixed columns, radians, byte-reproducible text."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Protocol

import numpy as np

from ..conventions import ANGLE_NAMES
from .fixed_text import write_fixed_table


class AngleSeries(Protocol):
    """What the writers read of :class:`imupipe.kinematics.AnglesResult` (io sits below kinematics)."""

    @property
    def time_s(self) -> np.ndarray:
        """Sample times (N,) [s]."""

    @property
    def q(self) -> Mapping[str, np.ndarray]:
        """Angles by name, each (N,) [rad], over ``ANGLE_NAMES``."""

    @property
    def qd(self) -> Mapping[str, np.ndarray]:
        """Angular rates by name [rad/s]."""

    @property
    def qdd(self) -> Mapping[str, np.ndarray]:
        """Angular accelerations by name [rad/s^2]."""


#: The contract's columns of ``angles.csv``, in order.
ANGLES_CSV_COLUMNS: tuple[str, ...] = ("time_s",) + ANGLE_NAMES
#: Fixed float format (radians, seconds): the same numbers always give the same bytes.
FLOAT_FORMAT = "%.9f"


def _write_table(path: str | os.PathLike[str], columns: tuple[str, ...], data: list[np.ndarray]) -> None:
    """Header row, then every value as ``FLOAT_FORMAT`` prints it (:mod:`imupipe.io.fixed_text`), atomically."""
    decimals = int(FLOAT_FORMAT.removeprefix("%.").removesuffix("f"))
    seps = b"," * (len(columns) - 1) + b"\n"
    write_fixed_table(path, ",".join(columns) + "\n", data, [decimals] * len(columns), seps)


def angles_table(result: AngleSeries) -> np.ndarray:
    """(N, 9) array ``time_s, ankle, knee, hip, shoulder, shank, thigh, trunk, arm`` [s, rad]."""
    return np.column_stack(_angles_columns(result))


def _angles_columns(result: AngleSeries) -> list[np.ndarray]:
    t = np.asarray(result.time_s, dtype=float)
    return [t - t[0]] + [np.asarray(result.q[name], dtype=float) for name in ANGLE_NAMES]


def write_angles_csv(path: str | os.PathLike[str], result: AngleSeries) -> None:
    """Write ``angles.csv`` atomically: contract columns, radians, time from 0, NaN where unavailable."""
    _write_table(path, ANGLES_CSV_COLUMNS, _angles_columns(result))


def write_angle_derivatives_csv(path: str | os.PathLike[str], result: AngleSeries) -> None:
    """Write ``time_s, <name>_dot..., <name>_ddot...`` [rad/s, rad/s^2] atomically, same rows as angles.csv."""
    t = np.asarray(result.time_s, dtype=float)
    cols = ("time_s",) + tuple(f"{n}_dot" for n in ANGLE_NAMES) + tuple(f"{n}_ddot" for n in ANGLE_NAMES)
    data = [t - t[0]] + [result.qd[n] for n in ANGLE_NAMES] + [result.qdd[n] for n in ANGLE_NAMES]
    _write_table(path, cols, [np.asarray(c, dtype=float) for c in data])
