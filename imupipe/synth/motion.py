"""The true motion: a timeline of rests and transitions, each driven by a known VHC q_j = φ_j(θ).

In every transition a minimum-jerk profile moves the motion generator θ from rest to rest,

    θ(t) = θ_0 + (θ_1 - θ_0) s(τ),   s(τ) = 10τ³ - 15τ⁴ + 6τ⁵,   τ = (t - t_start) / T,

and every joint follows a cubic in θ (seed 004 eq. (5.1)): q_j(θ) = Σ_k c_jk θ^k, k = 0..3, low to high. The
cubics interpolate a pose table at four nodes u = 0, 1/3, 2/3, 1 of the stand (u = 0, all zero) to seated (u = 1)
path, so the endpoints are exactly the standing and seated poses and θ is exactly the generator coordinate
(its own polynomial is the identity). Joint angles follow ``imupipe.conventions`` (all zero upright).
"""

from __future__ import annotations

from dataclasses import dataclass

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


def nominal_joint_nodes(kind: str) -> np.ndarray:
    """Joint angles (4 nodes, 4 joints) [rad] of the nominal path of ``kind``, node u = 0 standing, u = 1 seated."""
    t = {k: np.array(v) for k, v in _NODE_TABLE[kind].items()}
    shank, thigh, trunk = t["shank"], t["thigh"], t["trunk"]
    return np.column_stack([shank, thigh - shank, trunk - thigh, t["shoulder"]])


def coordinate_values(q: np.ndarray, name: str) -> np.ndarray:
    """Value of a joint or segment coordinate ``name`` from joint angles q (..., 4) [rad]."""
    q = np.asarray(q, dtype=float)
    if name in JOINTS:
        return q[..., JOINTS.index(name)]
    return np.cumsum(q, axis=-1)[..., SEGMENTS.index(name)]


@dataclass(frozen=True)
class Transition:
    """One transition between rests.

    Attributes:
        kind: ``stand_to_sit`` or ``sit_to_stand``.
        start_s, end_s: Where the motion leaves and reaches rest [s] (trial time).
        theta_start, theta_end: Generator value at rest before and after [rad].
        coefficients: (4, 4) joint x power: q_j(θ) = Σ_k coefficients[j, k] θ^k [rad].
    """

    kind: str
    start_s: float
    end_s: float
    theta_start: float
    theta_end: float
    coefficients: np.ndarray

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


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


@dataclass(frozen=True)
class Motion:
    """The whole trial's true joint motion, evaluable at any time.

    Attributes:
        generator: Name of the coordinate θ (``thigh``...).
        transitions: In time order; rests lie between them (before the first: ``initial_posture``).
        seated_poses: (n_seated_rests, 4) joint angles during each seated rest, in time order [rad]: one per
            repetition, plus the initial rest first when the trial starts seated.
        end_s: End of the last rest [s].
        initial_posture: ``"standing"`` or ``"seated"``: the rest before the first transition.
    """

    generator: str
    transitions: tuple[Transition, ...]
    seated_poses: np.ndarray
    end_s: float
    initial_posture: str = "standing"

    def evaluate(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint angles, rates and accelerations, each (N, 4) [rad, rad/s, rad/s^2], and θ (N,) [rad]."""
        t = np.asarray(time_s, dtype=float)
        q = np.zeros((t.size, 4))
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
            theta, dtheta, ddtheta = self.theta_of(tr, t[inside])
            phi, dphi, ddphi = _poly(tr.coefficients, theta)
            q[inside] = phi
            qd[inside] = dphi * dtheta[:, None]
            qdd[inside] = ddphi * dtheta[:, None] ** 2 + dphi * ddtheta[:, None]
        return q, qd, qdd, coordinate_values(q, self.generator)

    @staticmethod
    def theta_of(tr: Transition, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """θ, θ', θ'' [rad, rad/s, rad/s^2] of one transition at times within it."""
        T = tr.duration_s
        s, ds, dds = _min_jerk((np.asarray(time_s) - tr.start_s) / T)
        amp = tr.theta_end - tr.theta_start
        return tr.theta_start + amp * s, amp * ds / T, amp * dds / T**2


def build_motion(
    *,
    generator: str,
    initial_standing_s: float,
    durations_s: np.ndarray,
    seated_offsets_rad: np.ndarray,
    initial_posture: str = "standing",
) -> Motion:
    """Lay out the trial: standing, then per repetition stand-to-sit, seated, sit-to-stand, standing; or, with
    ``initial_posture="seated"``, seated, then per repetition sit-to-stand, standing, stand-to-sit, seated.

    Args:
        generator: Coordinate name of θ.
        initial_standing_s: Rest before the first transition [s] (in ``initial_posture``).
        durations_s: (n_repetitions, 4) durations of stand-to-sit, seated rest, sit-to-stand, standing rest [s].
        seated_offsets_rad: (n_seated_rests, 4) change of each seated rest's pose from nominal [rad], in time
            order: n_repetitions rows, one more (the initial rest first) for a seated start. Blended in linearly
            along the path (u), so the two transitions on either side of a seated rest meet at the same pose.
        initial_posture: ``"standing"`` (default) or ``"seated"``.
    """
    if initial_posture == "seated":
        return _build_seated_start(generator, initial_standing_s, durations_s, seated_offsets_rad)
    if initial_posture != "standing":
        raise ValueError(f"initial_posture must be 'standing' or 'seated', got {initial_posture!r}")
    transitions: list[Transition] = []
    seated = []
    t = float(initial_standing_s)
    for rep in range(durations_s.shape[0]):
        d_down, d_seat, d_up, d_stand = (float(x) for x in durations_s[rep])
        offset = np.asarray(seated_offsets_rad[rep], dtype=float)
        seated.append(nominal_joint_nodes(STAND_TO_SIT)[-1] + offset)
        for kind, dur in ((STAND_TO_SIT, d_down), (SIT_TO_STAND, d_up)):
            nodes = nominal_joint_nodes(kind) + _U_NODES[:, None] * offset[None, :]
            coeffs = vhc_coefficients(nodes, generator)
            th_seat = float(coordinate_values(nodes[-1], generator))
            th0, th1 = (0.0, th_seat) if kind == STAND_TO_SIT else (th_seat, 0.0)
            transitions.append(Transition(kind, t, t + dur, th0, th1, coeffs))
            t += dur + (d_seat if kind == STAND_TO_SIT else d_stand)
    return Motion(generator, tuple(transitions), np.array(seated).reshape(-1, 4), t)


def _build_seated_start(
    generator: str, initial_seated_s: float, durations_s: np.ndarray, seated_offsets_rad: np.ndarray
) -> Motion:
    """The seated-start layout of :func:`build_motion`: repetition r rises from seated pose r and sits down
    into seated pose r + 1 (its durations are the same columns as a standing start's, in the order of use)."""
    offsets = np.asarray(seated_offsets_rad, dtype=float).reshape(-1, 4)
    n_rep = durations_s.shape[0]
    if offsets.shape[0] != n_rep + 1:
        raise ValueError(f"a seated start needs {n_rep + 1} seated offsets, got {offsets.shape[0]}")
    seated = [nominal_joint_nodes(STAND_TO_SIT)[-1] + off for off in offsets]
    transitions: list[Transition] = []
    t = float(initial_seated_s)
    for rep in range(n_rep):
        d_down, d_seat, d_up, d_stand = (float(x) for x in durations_s[rep])
        for kind, dur, rest, offset in (
            (SIT_TO_STAND, d_up, d_stand, offsets[rep]),
            (STAND_TO_SIT, d_down, d_seat, offsets[rep + 1]),
        ):
            nodes = nominal_joint_nodes(kind) + _U_NODES[:, None] * offset[None, :]
            coeffs = vhc_coefficients(nodes, generator)
            th_seat = float(coordinate_values(nodes[-1], generator))
            th0, th1 = (0.0, th_seat) if kind == STAND_TO_SIT else (th_seat, 0.0)
            transitions.append(Transition(kind, t, t + dur, th0, th1, coeffs))
            t += dur + rest
    return Motion(generator, tuple(transitions), np.array(seated).reshape(-1, 4), t, "seated")


def transition_bump(
    motion: Motion, time_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Index of the transition at each time (-1 at rest) and a smooth bump g = 64 τ³(1-τ)³ with g', g'' [1/s^k].

    The bump peaks at 1 mid-transition and vanishes with its first two derivatives at both rests (so the sensor's
    acceleration stays continuous); it shapes the skin-motion artefacts so that they follow the motion.
    """
    t = np.asarray(time_s, dtype=float)
    idx = np.full(t.size, -1)
    g = np.zeros(t.size)
    dg = np.zeros(t.size)
    ddg = np.zeros(t.size)
    for i, tr in enumerate(motion.transitions):
        inside = (t > tr.start_s) & (t < tr.end_s)
        tau = (t[inside] - tr.start_s) / tr.duration_s
        h = tau - tau**2
        idx[inside] = i
        g[inside] = 64.0 * h**3
        dg[inside] = 192.0 * h**2 * (1.0 - 2.0 * tau) / tr.duration_s
        ddg[inside] = 192.0 * (2.0 * h * (1.0 - 2.0 * tau) ** 2 - 2.0 * h**2) / tr.duration_s**2
    return idx, g, dg, ddg
