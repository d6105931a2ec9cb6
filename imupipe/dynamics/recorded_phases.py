"""The recorded phases of one kind along a constraint's generator: the reduced dynamics and the passive torque
against each of them (:mod:`imupipe.dynamics.recorded`), and the recorded rates a feasible constraint is asked to
match.

Both read the recorded angles through the generator ``theta = w^T q`` of a
:class:`~imupipe.dynamics.reduced.VirtualConstraint` (a joint: ``w`` one-hot) over the model's joints, and the
phases as the motion stage found them (anything with ``kind``, ``start_index``, ``end_index``: sample indices,
inclusive).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from imupipe.dynamics.model import PlanarModel
from imupipe.dynamics.recorded import passive_torque, reduced_vs_recorded
from imupipe.dynamics.reduced import ReducedDynamics, VirtualConstraint
from imupipe.errors import ModelError
from imupipe.kinematics.result import AnglesResult
from imupipe.motion.monotone import PhaseLike


def spread_evenly(n: int, k: int | None) -> list[int]:
    """``min(n, k)`` indices of ``range(n)`` spread evenly, the first and the last included.

    Args:
        n: How many items there are.
        k: How many to keep; None: all of them.

    Returns:
        Sorted indices; all of ``range(n)`` when ``k`` is None or ``k >= n``.
    """
    if k is None or k >= n:
        return list(range(n))
    if k == 1:
        return [0]
    return sorted({int(round(i * (n - 1) / (k - 1))) for i in range(k)})


def recorded_check(
    reduced: ReducedDynamics,
    model: PlanarModel,
    vhc: VirtualConstraint,
    angles: AnglesResult,
    phases: Sequence[PhaseLike],
    kind: str,
    max_phases: int | None = None,
) -> list[dict[str, Any]]:
    """The reduced dynamics and the passive torque against each recorded phase of ``kind``.

    Per recorded phase of ``kind`` (at most ``max_phases`` of them, :func:`spread_evenly`): the reduced dynamics
    from the recorded start against the recorded generator ``theta = w^T q`` of ``vhc``
    (:func:`~imupipe.dynamics.recorded.reduced_vs_recorded`), and the passive-joint torque the recorded motion
    needs (inverse dynamics, :func:`~imupipe.dynamics.recorded.passive_torque`). Phases with fewer than 3 samples
    where q, qd and qdd are all finite are left out.

    Args:
        reduced: The reduced dynamics the controller's orbit follows.
        model: The planar model.
        vhc: The constraint whose generator measures the recorded motion.
        angles: The recorded angles (every model joint available).
        phases: The motion stage's generator phases.
        kind: The phase kind (``sit_to_stand`` or ``stand_to_sit``).
        max_phases: At most this many phases (None: every one).

    Returns:
        One ``{"start_s", "end_s", "reduced_dynamics", "passive_torque"}`` per phase checked, in time order.
    """
    t = np.asarray(angles.time_s, dtype=float)
    joints = list(model.joint_names)
    q, qd, qdd = angles.stacked(joints)
    theta, thetadot = np.asarray(vhc.theta(q)), np.asarray(vhc.theta(qd))
    out = []
    of_kind = [p for p in phases if p.kind == kind]
    for p in (of_kind[i] for i in spread_evenly(len(of_kind), max_phases)):
        sl = slice(p.start_index, p.end_index + 1)
        ok = np.all(np.isfinite(q[sl]) & np.isfinite(qd[sl]) & np.isfinite(qdd[sl]), axis=1)
        if ok.sum() < 3:
            continue
        entry: dict[str, Any] = {"start_s": float(t[sl][0]), "end_s": float(t[sl][-1])}
        entry["reduced_dynamics"] = reduced_vs_recorded(reduced, t[sl][ok], theta[sl][ok], thetadot[sl][ok])
        entry["passive_torque"] = passive_torque(model, q[sl][ok], qd[sl][ok], qdd[sl][ok])
        out.append(entry)
    return out


def recorded_selection(checked: int, of_kind: int, max_phases: int | None) -> dict[str, Any]:
    """The ``recorded_phases`` block of control.json: how many phases :func:`recorded_check` covered, of how many.

    Args:
        checked: Entries :func:`recorded_check` returned (phases with fewer than 3 finite samples are left out).
        of_kind: Recorded phases of the kind.
        max_phases: The cap given to :func:`recorded_check` (None: none).
    """
    return {
        "checked": checked,
        "of": of_kind,
        "selection": "every phase"
        if max_phases is None or of_kind <= max_phases
        else "spread evenly over the recording, first and last included (control.recorded_max_phases)",
    }


def recorded_motion(
    model: PlanarModel,
    vhc: VirtualConstraint,
    angles: AnglesResult,
    phases: Sequence[PhaseLike],
    kind: str,
    theta_range: tuple[float, float],
) -> dict[str, Any]:
    """The recorded phases of ``kind`` along the generator ``theta = w^T q`` of ``vhc``.

    Args:
        model: The planar model (its joints order q).
        vhc: The constraint whose generator measures the recorded motion.
        angles: The recorded angles.
        phases: The motion stage's generator phases.
        kind: The phase kind.
        theta_range: The fitted range of theta [rad].

    Returns:
        ``direction`` (+1 or -1: theta grows or falls), ``theta_start`` / ``theta_end`` (the fitted range's end
        the motion starts from / goes to) [rad], ``start_rate_rad_s`` (the mean rate at the start in the
        direction of motion, >= 0), ``mean_rate_rad_s`` (net change / duration), ``peak_rate_rad_s``,
        ``duration_s`` (mean over the phases).

    Raises:
        ModelError: No phase of that kind.
    """
    t = np.asarray(angles.time_s, dtype=float)
    q, qd, _ = angles.stacked(list(model.joint_names))
    theta, thetadot = np.asarray(vhc.theta(q)), np.asarray(vhc.theta(qd))
    of_kind = [p for p in phases if p.kind == kind]
    if not of_kind:
        raise ModelError(f"control.phase: no {kind} phase was found (phases.json); choose the other kind")
    steps = [float(theta[p.end_index] - theta[p.start_index]) for p in of_kind]
    direction = 1.0 if np.nanmean(steps) >= 0 else -1.0
    lo, hi = float(np.min(theta_range)), float(np.max(theta_range))
    start, end = (lo, hi) if direction > 0 else (hi, lo)
    rates = [direction * float(thetadot[p.start_index]) for p in of_kind]
    peak = max(float(np.nanmax(np.abs(thetadot[p.start_index : p.end_index + 1]))) for p in of_kind)
    duration = float(np.mean([t[p.end_index] - t[p.start_index] for p in of_kind]))
    return {
        "direction": direction,
        "theta_start": start,
        "theta_end": end,
        "start_rate_rad_s": max(0.0, float(np.nanmean(rates))),
        "mean_rate_rad_s": abs(float(np.nanmean(steps))) / duration if duration > 0 else 0.0,
        "peak_rate_rad_s": peak,
        "duration_s": duration,
    }
