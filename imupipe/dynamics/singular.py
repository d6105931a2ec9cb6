"""Where the reduced dynamics is singular (``alpha(theta) = 0``) and whether any motion passes there.

The reduced dynamics (seed 004 eq. 4.39) ``alpha thetadd + beta thetad^2 + gamma = 0`` has bounded ``thetadd``
at a zero ``theta_s`` of ``alpha`` only if ``beta(theta_s) thetad^2 + gamma(theta_s) = 0``, i.e. at the one
squared rate ``thetad_s^2 = -gamma/beta``. When that is negative (``gamma`` and ``beta`` of one sign) no motion
of the passive joint follows the constraint through ``theta_s``, at any speed: the path needs a torque at the
passive joint there. When it is positive, exactly one speed passes (a measure-zero set of motions; the
transverse coordinates of eq. 4.45 are singular there, so the Riccati design does not cover it).

``alpha = B_perp M(Phi) Phi'`` is the passive joint's generalised momentum per unit ``thetad``, so its zeros are
points of the *path* in joint space: they do not move when the constraint is re-parametrised by another
generator (``Phi'`` only scales), and :func:`passive_joint_survey` tells which choice of passive joint a path
allows. For the first joint of a fixed-base chain (the ankle of ``human4``) ``M`` does not depend on ``q_1``,
so ``beta = alpha'`` there and ``alpha`` is the angular momentum about that joint per unit ``thetad``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .model import PlanarModel
from .reduced import ReducedDynamics, VirtualConstraint, reduced_dynamics


@dataclass(frozen=True)
class SingularPoint:
    """A zero of ``alpha`` on the path.

    Attributes:
        theta: Where ``alpha = 0`` [rad] (generator coordinate).
        beta, gamma: The other coefficients there (eq. 4.38) [kg m^2], [N m].
        passing_thetadot_sq: ``-gamma/beta`` [(rad/s)^2]: the only squared rate at which a motion passes.
    """

    theta: float
    beta: float
    gamma: float
    passing_thetadot_sq: float

    @property
    def passable(self) -> bool:
        """True when some real rate passes (``-gamma/beta >= 0``)."""
        return bool(np.isfinite(self.passing_thetadot_sq) and self.passing_thetadot_sq >= 0.0)

    @property
    def passing_thetadot(self) -> float | None:
        """The passing rate magnitude [rad/s], None when no real rate passes."""
        return float(np.sqrt(self.passing_thetadot_sq)) if self.passable else None

    def to_json(self) -> dict[str, float | bool | None]:
        """The point as a JSON object (theta [rad] and its diagnostics)."""
        return {
            "theta": self.theta,
            "beta": self.beta,
            "gamma": self.gamma,
            "passing_thetadot_sq": self.passing_thetadot_sq
            if np.isfinite(self.passing_thetadot_sq)
            else None,
            "passable": self.passable,
        }


def singular_points(
    reduced: ReducedDynamics, lo: float, hi: float, samples: int = 2001
) -> tuple[SingularPoint, ...]:
    """The zeros of ``alpha`` on ``[lo, hi]`` (sign changes on ``samples`` points, refined by Brent's method)."""
    grid = np.linspace(float(lo), float(hi), max(int(samples), 2))
    alpha = np.array([reduced.alpha(float(t)) for t in grid])
    out = []
    for i in np.nonzero(np.sign(alpha[:-1]) * np.sign(alpha[1:]) <= 0)[0]:
        if alpha[i] == 0.0 and i > 0 and alpha[i - 1] == 0.0:
            continue
        root = (
            float(grid[i])
            if alpha[i] == 0.0
            else float(brentq(reduced.alpha, grid[i], grid[i + 1], xtol=1e-13))
        )
        _, b, g = reduced.coefficients(root)
        sq = -g / b if b != 0.0 else (0.0 if g == 0.0 else -np.inf)  # beta = 0, gamma != 0: no rate passes
        out.append(SingularPoint(root, float(b), float(g), float(sq)))
    return tuple(sorted({p.theta: p for p in out}.values(), key=lambda p: p.theta))


def passive_joint_survey(
    model: PlanarModel, vhc: VirtualConstraint, lo: float, hi: float, samples: int = 2001
) -> dict[str, tuple[SingularPoint, ...]]:
    """For each joint taken as the passive one: the singular points of the path on ``[lo, hi]``."""
    return {
        joint: singular_points(reduced_dynamics(PlanarModel(model.pin_model, joint), vhc), lo, hi, samples)
        for joint in model.joint_names
    }


def describe(points: tuple[SingularPoint, ...], generator: str, passive: str) -> str:
    """One sentence on the singular points for the passive joint ``passive``."""
    if not points:
        return f"alpha keeps its sign along the path with a passive {passive}"
    parts = []
    for p in points:
        if p.passable:
            parts.append(
                f"{generator} = {p.theta:.4g} rad (passable only at |thetadot| = {p.passing_thetadot:.3g} rad/s)"
            )
        else:
            parts.append(
                f"{generator} = {p.theta:.4g} rad (no real rate passes: -gamma/beta = "
                f"{p.passing_thetadot_sq:.3g} (rad/s)^2 < 0)"
            )
    return f"alpha = 0 with a passive {passive} at " + ", ".join(parts)


def path_passability(
    model: PlanarModel, vhc: VirtualConstraint, lo: float, hi: float, samples: int = 2001
) -> tuple[bool, str]:
    """Whether motions with the model's passive joint follow the path over ``[lo, hi]`` [rad], and why.

    True when ``alpha`` keeps its sign there. A zero of ``alpha`` counts against the path even where one rate
    passes it: that rate is a single value (no neighbouring motion passes) and the transverse coordinates of
    eq. 4.45 are singular there, so no controller of :mod:`imupipe.control` is designed through it.

    Returns:
        ``(passable, sentence)``; the sentence names the zeros (:func:`describe`).
    """
    points = singular_points(reduced_dynamics(model, vhc), lo, hi, samples)
    gen, passive = vhc.generator, model.passive_joint
    where = f"{gen} in [{min(lo, hi):.4g}, {max(lo, hi):.4g}] rad"
    if not points:
        return True, f"alpha keeps its sign along the fitted path ({where}) with a passive {passive}"
    return False, (
        f"{describe(points, gen, passive)} on the fitted path ({where}), so the controller drives the nearest"
        f" path a motion with a passive {passive} follows"
    )
