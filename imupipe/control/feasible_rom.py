"""Physiological joint range of motion for the feasible VHC design (:mod:`imupipe.control.feasible`).

The feasible programme moves the person's path until a motion with the passive joint runs along it. Without
joint limits it may return a posture no person takes: on the issue-12 trials the ``alpha < 0`` branch folds the
trunk onto the thighs (hip flexion 164-207 deg) and hyperextends the knee by 14-17 deg
(``benchmarks/CLOSED_LOOP_START.md``). The limits below bound every path's joints at the collocation points of
the programme and are checked again on a dense grid after the solve.

Limits are in the model's joint coordinates (contract signs, :mod:`imupipe.conventions`): ankle + is
dorsiflexion, knee + is hyperextension (ISB knee flexion is -knee), hip + is flexion, shoulder + is extension
(ISB shoulder flexion is -shoulder). The defaults are typical adult values of the clinical literature
(American Academy of Orthopaedic Surgeons, *Joint Motion: Method of Measuring and Recording*, 1965; Greene and
Heckman, *The Clinical Measurement of Joint Motion*, AAOS 1994; Soucie et al., *Haemophilia* 17:500-507, 2011,
normal ROM of 674 subjects), rounded outward so that a normal sit-to-stand stays well inside them:

* ankle: plantarflexion 50 deg, dorsiflexion 40 deg (weight-bearing, knee flexed: the lunge test's ~35-45 deg;
  AAOS 20 deg is the knee-straight, non-weight-bearing value);
* knee: flexion 140 deg (AAOS 135, Soucie 134-142), hyperextension 5 deg (AAOS 0-10);
* hip: flexion 125 deg (AAOS 120, Soucie 120-130 with the knee flexed), extension 30 deg (AAOS 30);
* shoulder: flexion 180 deg, extension 60 deg (AAOS).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from imupipe.constants import DEG_PER_RAD
from imupipe.dynamics.reduced import VirtualConstraint
from imupipe.errors import ModelError

#: Typical adult range of motion ``{joint: (lowest, highest)}`` [deg] in contract signs (module doc): the one
#: default of :class:`~imupipe.control.feasible.FeasibleVhcProblem` ``rom_deg`` and of ``control.feasible_rom_deg``.
DEFAULT_ROM_DEG: Mapping[str, tuple[float, float]] = MappingProxyType(
    {
        "ankle": (-50.0, 40.0),
        "knee": (-140.0, 5.0),
        "hip": (-30.0, 125.0),
        "shoulder": (-180.0, 60.0),
    }
)

#: The dense check after the solve accepts this excess over a limit [deg] (the programme enforces the limits at
#: its nodes and midpoints; between them a smooth polynomial overshoots by far less).
ROM_CHECK_TOL_DEG = 0.1


@dataclass(frozen=True)
class JointLimit:
    """One joint's range of motion in the model.

    Attributes:
        index: The joint's index in ``q``.
        name: The joint's name.
        low_rad, high_rad: The lowest and highest angle allowed [rad] (contract signs).
    """

    index: int
    name: str
    low_rad: float
    high_rad: float

    def describe(self) -> str:
        """``"hip [-30, 125] deg"``."""
        return f"{self.name} [{self.low_rad * DEG_PER_RAD:.4g}, {self.high_rad * DEG_PER_RAD:.4g}] deg"


def joint_limits(
    joint_names: Sequence[str], rom_deg: Mapping[str, Sequence[float]]
) -> tuple[JointLimit, ...]:
    """The limits of ``rom_deg`` that apply to the model's joints (a joint the model lacks is not limited).

    Args:
        joint_names: The model's joints, in ``q`` order.
        rom_deg: ``{joint: (lowest, highest)}`` [deg] (contract signs).

    Returns:
        One :class:`JointLimit` per model joint named in ``rom_deg``, in ``q`` order.

    Raises:
        ModelError: A value is not two finite numbers with the lowest below the highest (the message names
            the joint and the value).
    """
    out = []
    for name, value in rom_deg.items():
        pair = tuple(value)
        if len(pair) != 2 or not all(isinstance(v, int | float) and math.isfinite(v) for v in pair):
            raise ModelError(
                f"feasible VHC: range of motion of {name!r}: expected [lowest, highest] in deg, got {list(pair)}"
            )
        low, high = float(pair[0]), float(pair[1])
        if not low < high:
            raise ModelError(
                f"feasible VHC: range of motion of {name!r}: the lowest angle ({low:g} deg) must be below the"
                f" highest ({high:g} deg)"
            )
        if name in joint_names:
            out.append(JointLimit(list(joint_names).index(name), name, low / DEG_PER_RAD, high / DEG_PER_RAD))
    return tuple(sorted(out, key=lambda lim: lim.index))


@dataclass(frozen=True)
class RomExcess:
    """The worst departure of a path from one joint's range of motion.

    Attributes:
        joint: The joint.
        angle_deg: The joint's angle there [deg].
        limit_deg: The limit it passes [deg].
        theta_rad: The generator's value there [rad].
    """

    joint: str
    angle_deg: float
    limit_deg: float
    theta_rad: float

    @property
    def excess_deg(self) -> float:
        """How far beyond the limit [deg] (> 0)."""
        return abs(self.angle_deg - self.limit_deg)

    def describe(self) -> str:
        """``"hip 169.2 deg > 125 deg at theta = -1.2 rad"``."""
        side = ">" if self.angle_deg > self.limit_deg else "<"
        return (
            f"{self.joint} {self.angle_deg:.1f} deg {side} {self.limit_deg:.4g} deg at theta ="
            f" {self.theta_rad:.4g} rad"
        )


def posture_extremes_deg(
    vhc: VirtualConstraint, bounds: tuple[float, float], points: int = 2001
) -> dict[str, list[float]]:
    """``{joint: [lowest, highest]}`` [deg] of every joint of ``vhc`` over the theta range ``bounds`` [rad]."""
    q = _dense(vhc, bounds, points)[1]
    return {
        name: [float(DEG_PER_RAD * q[:, i].min()), float(DEG_PER_RAD * q[:, i].max())]
        for i, name in enumerate(vhc.joint_names)
    }


def rom_excesses(
    vhc: VirtualConstraint,
    limits: Sequence[JointLimit],
    bounds: tuple[float, float],
    tol_deg: float = 0.0,
    points: int = 2001,
) -> list[RomExcess]:
    """Per limited joint, the worst departure of the path from its range by more than ``tol_deg``.

    Args:
        vhc: The path ``q = Phi(theta)``.
        limits: The joints' ranges (:func:`joint_limits`).
        bounds: The theta range ``(low, high)`` [rad].
        tol_deg: The accepted excess [deg].
        points: Evaluation points over the range.

    Returns:
        One :class:`RomExcess` per joint that leaves its range by more than ``tol_deg`` (empty: inside), in
        ``q`` order.
    """
    th, q = _dense(vhc, bounds, points)
    out = []
    for lim in limits:
        col = q[:, lim.index]
        above, below = col - lim.high_rad, lim.low_rad - col
        k_hi, k_lo = int(np.argmax(above)), int(np.argmax(below))
        if max(above[k_hi], below[k_lo]) * DEG_PER_RAD <= tol_deg:
            continue
        k, limit = (k_hi, lim.high_rad) if above[k_hi] >= below[k_lo] else (k_lo, lim.low_rad)
        out.append(RomExcess(lim.name, float(DEG_PER_RAD * col[k]), float(DEG_PER_RAD * limit), float(th[k])))
    return out


def _dense(vhc: VirtualConstraint, bounds: tuple[float, float], points: int) -> tuple[np.ndarray, np.ndarray]:
    th = np.linspace(bounds[0], bounds[1], points)
    return th, np.array([vhc.phi(float(t)) for t in th])
