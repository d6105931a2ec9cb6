"""The angles stage's result: joint and segment angles with rates, accelerations, std and the calibration."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..conventions import ANGLE_NAMES
from .calibration import SensorCalibration
from .reference import StaticWindow


@dataclass(frozen=True)
class AnglesResult:
    """Sagittal joint and segment angles on the common time base.

    Sign convention (contract, ``imupipe.conventions``): every angle is a rotation about the mediolateral axis
    pointing left (+y, right-hand rule) [rad], zero standing upright; segment angles are absolute
    (``thigh`` < 0 seated), joint angles relative to the parent: ``ankle = shank``, ``knee = thigh - shank``,
    ``hip = trunk - thigh``, ``shoulder = arm - trunk``.

    Attributes:
        time_s: (N,) time [s], 0 at the first common sample.
        q: Name -> (N,) smoothed angle [rad], over :data:`ANGLE_NAMES`; all NaN where unavailable.
        qd: Name -> (N,) angular rate [rad/s].
        qdd: Name -> (N,) angular acceleration [rad/s^2].
        q_std: Name -> (N,) 1-sigma of ``q`` [rad]: measurement (fused tilt about the ML axis + noise floor) and
            calibration offset, never credited below one measurement; joint variances add the two segments'.
        q_measured: Name -> (N,) unsmoothed angle from the calibrated orientations [rad].
        available: Names with data, in :data:`ANGLE_NAMES` order.
        unavailable: Name -> reason (no sensor, calibration refused, parent missing).
        calibration: Segment -> :class:`SensorCalibration` of its sensor.
        static_window: The static reference used (a still window, the upright instants, or the calibration
            trial's reference on its own time base).
        parent_from_child_quat_wxyz: Joint (``knee``, ``hip``, ``shoulder``) -> (N, 4) 3D orientation of the
            child segment frame relative to the parent's, scalar first. It uses the fused headings, so it carries
            their inconsistency (see ``diagnostics['heading_offset_rad']``); the sagittal angles do not.
        world_from_segment_quat_wxyz: Segment -> (N, 4) calibrated segment orientation, scalar first.
        diagnostics: ``heading_offset_rad`` (per joint, median heading difference between the parent's and the
            child's mediolateral axes: the fused headings' inconsistency), ``measurement_std_rad`` and
            ``calibration_std_rad`` per segment, ``static_window`` (why this static window: the posture cue and
            the height changes [m] of the movements between still windows, see
            :func:`imupipe.kinematics.static.choose_static_window`), ``notes``.
    """

    time_s: np.ndarray
    q: dict[str, np.ndarray]
    qd: dict[str, np.ndarray]
    qdd: dict[str, np.ndarray]
    q_std: dict[str, np.ndarray]
    q_measured: dict[str, np.ndarray]
    available: tuple[str, ...]
    unavailable: dict[str, str]
    calibration: dict[str, SensorCalibration]
    static_window: StaticWindow
    parent_from_child_quat_wxyz: dict[str, np.ndarray] = field(default_factory=dict)
    world_from_segment_quat_wxyz: dict[str, np.ndarray] = field(default_factory=dict)
    diagnostics: dict[str, Any] = field(default_factory=dict)

    def to_pandas(self) -> Any:
        """A DataFrame indexed by ``time_s`` with ``<name>``, ``<name>_dot``, ``<name>_ddot``, ``<name>_std``."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {}
        for name in ANGLE_NAMES:
            cols[name] = self.q[name]
            cols[f"{name}_dot"] = self.qd[name]
            cols[f"{name}_ddot"] = self.qdd[name]
            cols[f"{name}_std"] = self.q_std[name]
        return pd.DataFrame(cols, index=pd.Index(self.time_s, name="time_s"))

    def stacked(self, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` as (N, len(names)) arrays, columns in the order of ``names`` (e.g. a model's joints)."""
        return tuple(  # type: ignore[return-value]
            np.column_stack([np.asarray(d[n], dtype=float) for n in names])
            for d in (self.q, self.qd, self.qdd)
        )

    def available_series(
        self,
    ) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
        """``(time_s, q, qd, q_std)`` [s, rad, rad/s, rad] over the available names only (the motion and VHC
        stages' input: plain arrays, no NaN columns of missing sensors)."""
        names = list(self.available)
        return (
            np.asarray(self.time_s, dtype=float),
            {n: np.asarray(self.q[n], dtype=float) for n in names},
            {n: np.asarray(self.qd[n], dtype=float) for n in names},
            {n: np.asarray(self.q_std[n], dtype=float) for n in names},
        )

    def with_held_shoulder(self, shoulder_rad: float) -> AnglesResult:
        """A copy in which an unmeasured shoulder (no arm sensor) is held at ``shoulder_rad`` [rad] relative to the
        trunk: ``shoulder`` constant, its rates zero, ``arm = trunk + shoulder``, its std zero (a choice, not a
        measurement). The copy is unchanged when the shoulder was measured or the trunk is missing."""
        if "shoulder" in self.available or "trunk" not in self.available:
            return self
        n = self.time_s.shape[0]
        held = np.full(n, float(shoulder_rad))
        zero = np.zeros(n)
        q = {**self.q, "shoulder": held, "arm": self.q["trunk"] + held}
        qd = {**self.qd, "shoulder": zero, "arm": self.qd["trunk"]}
        qdd = {**self.qdd, "shoulder": zero, "arm": self.qdd["trunk"]}
        q_std = {**self.q_std, "shoulder": zero, "arm": self.q_std["trunk"]}
        unavailable = {k: v for k, v in self.unavailable.items() if k not in ("shoulder", "arm")}
        names = set(self.available) | {"shoulder", "arm"}
        available = tuple(k for k in ANGLE_NAMES if k in names)
        return replace(self, q=q, qd=qd, qdd=qdd, q_std=q_std, available=available, unavailable=unavailable)

    def summary(self) -> dict[str, Any]:
        """Summary: availability, reasons, calibration residuals, static window (with the evidence of its
        posture: ``static_window_evidence``, height changes in metres and the thigh's ``posture``, NaN where
        untrusted: pass it through :func:`imupipe.jsonsafe.json_ready` for strict JSON, as the angles stage does),
        ``calibration_trial`` (the session's calibration recording: which sensors it calibrated, refused or
        ignored; None when the trial calibrated itself)."""
        return {
            "available": list(self.available),
            "unavailable": dict(self.unavailable),
            "static_window_s": [self.static_window.start_s, self.static_window.end_s],
            "static_window_source": self.static_window.source,
            "static_window_evidence": self.diagnostics.get("static_window", {}),
            "calibration": {seg: cal.to_dict() for seg, cal in self.calibration.items()},
            "calibration_trial": self.diagnostics.get("calibration_trial"),
            "heading_offset_deg": {
                k: float(np.degrees(v)) for k, v in self.diagnostics.get("heading_offset_rad", {}).items()
            },
        }
