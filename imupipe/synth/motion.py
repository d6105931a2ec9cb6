"""The true motion: a timeline of rests and transitions, each driven by a known VHC q_j = φ_j(θ).

In every transition a minimum-jerk profile moves the motion generator θ from rest to rest,

    θ(t) = θ_0 + (θ_1 - θ_0) s(τ),   s(τ) = 10τ³ - 15τ⁴ + 6τ⁵,   τ = (t - t_start) / T,

and every joint follows a cubic in θ (seed 004 eq. (5.1)): q_j(θ) = Σ_k c_jk θ^k, k = 0..3, low to high. The
cubics interpolate a pose table at four nodes u = 0, 1/3, 2/3, 1 of the stand (u = 0, all zero) to seated (u = 1)
path, so the endpoints are exactly the standing and seated poses and θ is exactly the generator coordinate
(its own polynomial is the identity). Joint angles follow ``imupipe.conventions`` (all zero upright).

Options (:mod:`imupipe.synth.timeline`, :mod:`imupipe.synth.strategies`) add C² bumps to a transition (a trunk
that leads the rise, a landing that overshoots the seated pose), let two transitions overlap at a standing
turn-round (the motion is then the sum of both minus the standing pose), and may replace the shoulder by a rule
of the rest of the body (a hand on a support). Where none applies, q = Φ(θ) exactly as above.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from imupipe.conventions import JOINTS, SEGMENTS

STAND_TO_SIT = "stand_to_sit"
SIT_TO_STAND = "sit_to_stand"

#: Segment angles [rad] (shank, thigh, trunk, arm-relative shoulder joint) at u = 0, 1/3, 2/3, 1 of each kind.
#: Standing to seated on the way down: shank tilts forward, trunk leans forward then back, arms reach forward.
#: On the way up the trunk leans further forward (momentum transfer) before the thigh rises.
_NODE_TABLE: dict[str, dict[str, tuple[float, float, float, float]]] = {
    STAND_TO_SIT: {
        "shank": (0.0, 0.25, 0.38, 0.30),
        "thigh": (0.0, -0.4833, -0.9667, -1.45),
        "trunk": (0.0, 0.45, 0.65, 0.15),
        "shoulder": (0.0, -0.30, -0.45, -0.30),
    },
    SIT_TO_STAND: {
        "shank": (0.0, 0.20, 0.35, 0.30),
        "thigh": (0.0, -0.4833, -0.9667, -1.45),
        "trunk": (0.0, 0.50, 0.75, 0.15),
        "shoulder": (0.0, -0.35, -0.55, -0.30),
    },
}
_U_NODES = np.array([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0])


def node_table(kind: str) -> dict[str, np.ndarray]:
    """The nominal path of ``kind`` as node values [rad] at u = 0, 1/3, 2/3, 1: segments ``shank``, ``thigh``,
    ``trunk`` and the ``shoulder`` joint (a fresh copy each call)."""
    return {k: np.array(v) for k, v in _NODE_TABLE[kind].items()}


def joint_nodes_from_table(table: dict[str, np.ndarray]) -> np.ndarray:
    """Joint angles (4 nodes, 4 joints) [rad] from a :func:`node_table`-like dict."""
    shank, thigh, trunk = table["shank"], table["thigh"], table["trunk"]
    return np.column_stack([shank, thigh - shank, trunk - thigh, table["shoulder"]])


def nominal_joint_nodes(kind: str) -> np.ndarray:
    """Joint angles (4 nodes, 4 joints) [rad] of the nominal path of ``kind``, node u = 0 standing, u = 1 seated."""
    return joint_nodes_from_table(node_table(kind))


def coordinate_values(q: np.ndarray, name: str) -> np.ndarray:
    """Value of a joint or segment coordinate ``name`` from joint angles q (..., 4) [rad]."""
    q = np.asarray(q, dtype=float)
    if name in JOINTS:
        return q[..., JOINTS.index(name)]
    return np.cumsum(q, axis=-1)[..., SEGMENTS.index(name)]


def bump_profile(
    time_s: np.ndarray, start_s: float, end_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The smooth bump g = 64 τ³(1-τ)³, τ = (t - start) / (end - start), and g', g'' [1/s^k]; zero outside.

    g peaks at 1 mid-way and vanishes with g' and g'' at both ends, so adding it keeps a motion C².
    """
    t = np.asarray(time_s, dtype=float)
    g = np.zeros(t.size)
    dg = np.zeros(t.size)
    ddg = np.zeros(t.size)
    inside = (t > start_s) & (t < end_s)
    dur = end_s - start_s
    tau = (t[inside] - start_s) / dur
    h = tau - tau**2
    g[inside] = 64.0 * h**3
    dg[inside] = 192.0 * h**2 * (1.0 - 2.0 * tau) / dur
    ddg[inside] = 192.0 * (2.0 * h * (1.0 - 2.0 * tau) ** 2 - 2.0 * h**2) / dur**2
    return g, dg, ddg


@dataclass(frozen=True)
class Bump:
    """An additive joint motion ``joints_rad * g(t)`` (:func:`bump_profile`) within a transition.

    Attributes:
        start_s, end_s: Support of the bump [s] (trial time).
        joints_rad: (4,) peak change of [ankle, knee, hip, shoulder] [rad].
        role: What it models (``"trunk_lead"``, ``"landing"``).
    """

    start_s: float
    end_s: float
    joints_rad: np.ndarray
    role: str


@dataclass(frozen=True)
class Transition:
    """One transition between rests.

    Its motion is the VHC path q = Φ(θ) with θ on a minimum-jerk profile over ``[path_start_s, path_end_s]``,
    plus its ``bumps`` (a trunk that leads the rise, a landing that overshoots the seated pose).

    Attributes:
        kind: ``stand_to_sit`` or ``sit_to_stand``.
        start_s, end_s: Where the motion leaves and reaches rest [s] (trial time).
        theta_start, theta_end: Generator value at rest before and after [rad].
        coefficients: (4, 4) joint x power: q_j(θ) = Σ_k coefficients[j, k] θ^k [rad].
        path_start_s, path_end_s: Span of the minimum-jerk θ profile [s]; None: ``start_s`` / ``end_s``.
        bumps: Additive joint motions; empty: q = Φ(θ) exactly over the transition.
    """

    kind: str
    start_s: float
    end_s: float
    theta_start: float
    theta_end: float
    coefficients: np.ndarray
    path_start_s: float | None = None
    path_end_s: float | None = None
    bumps: tuple[Bump, ...] = ()

    @property
    def duration_s(self) -> float:
        """Duration of the transition [s]."""
        return self.end_s - self.start_s

    @property
    def path_span_s(self) -> tuple[float, float]:
        """(start, end) of the θ profile [s]."""
        a = self.start_s if self.path_start_s is None else self.path_start_s
        b = self.end_s if self.path_end_s is None else self.path_end_s
        return a, b


def vhc_coefficients(joint_nodes: np.ndarray, generator: str) -> np.ndarray:
    """Cubics (4 joints, 4 powers low->high) through the pose nodes, in powers of the generator θ.

    Raises:
        ValueError: When θ is not strictly monotonic over the nodes (it could not parameterise the path).
    """
    theta_nodes = coordinate_values(joint_nodes, generator)
    steps = np.diff(theta_nodes)
    if not (np.all(steps > 1e-3) or np.all(steps < -1e-3)):
        raise ValueError(
            f"generator {generator!r} is not monotonic along the sit-to-stand path (node values "
            f"{np.round(theta_nodes, 3).tolist()}); use 'thigh' or 'knee'"
        )
    vander = np.vander(theta_nodes, 4, increasing=True)
    return np.linalg.solve(vander, joint_nodes).T


def _min_jerk(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s(τ), s'(τ), s''(τ) of the minimum-jerk profile, τ clipped to [0, 1]."""
    t = np.clip(tau, 0.0, 1.0)
    s = t**3 * (10.0 - 15.0 * t + 6.0 * t**2)
    ds = 30.0 * t**2 * (1.0 - t) ** 2
    dds = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t)
    return s, ds, dds


def _poly(coeffs: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """φ(θ), φ'(θ), φ''(θ) of cubics ``coeffs`` (J, 4) at θ (N,): each (N, J)."""
    th = theta[:, None]
    c0, c1, c2, c3 = (coeffs[:, k][None, :] for k in range(4))
    return (
        c0 + th * (c1 + th * (c2 + th * c3)),
        c1 + th * (2.0 * c2 + 3.0 * th * c3),
        2.0 * c2 + 6.0 * th * c3,
    )


class ArmRule(Protocol):
    """Replaces the shoulder column of a motion by a rule of the rest of the body (hands on a support)."""

    def __call__(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' (N, 4) with the shoulder column replaced [rad, rad/s, rad/s^2]."""
        ...


@dataclass(frozen=True)
class Motion:
    """The whole trial's true joint motion, evaluable at any time.

    Attributes:
        generator: Name of the coordinate θ (``thigh``...).
        transitions: In time order; rests lie between them (before the first: ``initial_posture``). Two may
            overlap at a standing turn-round (the sit-down starts before the rise ends): there the motion is
            the sum of both minus the standing pose.
        seated_poses: (n_seated_rests, 4) joint angles during each seated rest, in time order [rad]: one per
            repetition, plus the initial rest first when the trial starts seated.
        end_s: End of the last rest [s].
        initial_posture: ``"standing"`` or ``"seated"``: the rest before the first transition.
        standing_pose: (4,) joint angles standing [rad]; None: all zero (the contract's upright pose).
        arm_rule: Replaces the shoulder by a rule (:mod:`imupipe.synth.strategies`); None: the VHC's shoulder.
    """

    generator: str
    transitions: tuple[Transition, ...]
    seated_poses: np.ndarray
    end_s: float
    initial_posture: str = "standing"
    standing_pose: np.ndarray | None = None
    arm_rule: ArmRule | None = None

    def evaluate(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint angles, rates and accelerations, each (N, 4) [rad, rad/s, rad/s^2], and θ (N,) [rad]."""
        t = np.asarray(time_s, dtype=float)
        q = np.zeros((t.size, 4))
        if self.standing_pose is not None:
            q[:] = self.standing_pose
        qd = np.zeros_like(q)
        qdd = np.zeros_like(q)
        seated_start = self.initial_posture == "seated"
        if seated_start:
            first = self.transitions[0].start_s if self.transitions else np.inf
            q[t <= first] = self.seated_poses[0]
        for i, tr in enumerate(self.transitions):
            if tr.kind == STAND_TO_SIT:  # seated after this transition until the next one starts
                nxt = self.transitions[i + 1].start_s if i + 1 < len(self.transitions) else np.inf
                q[(t >= tr.end_s) & (t <= nxt)] = self.seated_poses[i // 2 + int(seated_start)]
            inside = (t > tr.start_s) & (t < tr.end_s)
            if not np.any(inside):
                continue
            phi, dq, ddq = self.path_of(tr, t[inside])
            prev = self.transitions[i - 1] if i > 0 else None
            if prev is not None and prev.end_s > tr.start_s:  # a standing turn-round: add to the rise
                both = inside & (t < prev.end_s)
                sub = both[inside]
                standing = np.zeros(4) if self.standing_pose is None else self.standing_pose
                q[both] += phi[sub] - standing
                qd[both] += dq[sub]
                qdd[both] += ddq[sub]
                inside, phi, dq, ddq = inside & ~both, phi[~sub], dq[~sub], ddq[~sub]
            q[inside] = phi
            qd[inside] = dq
            qdd[inside] = ddq
        if self.arm_rule is not None:
            q, qd, qdd = self.arm_rule(q, qd, qdd)
        return q, qd, qdd, coordinate_values(q, self.generator)

    @staticmethod
    def path_of(tr: Transition, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' (N, 4) of one transition alone at times within it: Φ(θ(t)) plus its bumps."""
        theta, dtheta, ddtheta = Motion.theta_of(tr, time_s)
        phi, dphi, ddphi = _poly(tr.coefficients, theta)
        dq = dphi * dtheta[:, None]
        ddq = ddphi * dtheta[:, None] ** 2 + dphi * ddtheta[:, None]
        for b in tr.bumps:
            g, dg, ddg = bump_profile(time_s, b.start_s, b.end_s)
            phi = phi + g[:, None] * b.joints_rad[None, :]
            dq = dq + dg[:, None] * b.joints_rad[None, :]
            ddq = ddq + ddg[:, None] * b.joints_rad[None, :]
        return phi, dq, ddq

    @staticmethod
    def theta_of(tr: Transition, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """θ, θ', θ'' [rad, rad/s, rad/s^2] of one transition's path at times within it (constant outside
        ``path_span_s``)."""
        start, end = tr.path_span_s
        T = end - start
        s, ds, dds = _min_jerk((np.asarray(time_s) - start) / T)
        amp = tr.theta_end - tr.theta_start
        return tr.theta_start + amp * s, amp * ds / T, amp * dds / T**2


def transition_bump(
    motion: Motion, time_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Index of the transition at each time (-1 at rest) and a smooth bump g = 64 τ³(1-τ)³ with g', g'' [1/s^k].

    The bump peaks at 1 mid-transition and vanishes with its first two derivatives at both rests (so the sensor's
    acceleration stays continuous); it shapes the skin-motion artefacts so that they follow the motion. Where two
    transitions overlap (a standing turn-round) the later one's bump is used.
    """
    t = np.asarray(time_s, dtype=float)
    idx = np.full(t.size, -1)
    g = np.zeros(t.size)
    dg = np.zeros(t.size)
    ddg = np.zeros(t.size)
    for i, tr in enumerate(motion.transitions):
        inside = (t > tr.start_s) & (t < tr.end_s)
        gi, dgi, ddgi = bump_profile(t, tr.start_s, tr.end_s)
        idx[inside] = i
        g[inside] = gi[inside]
        dg[inside] = dgi[inside]
        ddg[inside] = ddgi[inside]
    return idx, g, dg, ddg
