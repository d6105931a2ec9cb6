"""Virtual holonomic constraints and the reduced dynamics, seed 004 eq. (4.31)-(4.39).

A VHC ``q = Phi(theta)`` gives every joint a polynomial ``Phi_j(theta) = sum_k c_jk theta^k`` of the motion
generator ``theta``. The generator is either one joint (``Phi_g(theta) = theta``, the seed's choice) or a linear
combination of the joints, ``theta = w^T q`` (e.g. the thigh's absolute angle ``ankle + knee`` of the contract's
chain), and then the constraint holds it exactly: ``w^T Phi(theta) = theta`` for every theta. One joint ``e`` with
``w_e != 0`` is *eliminated* - its function follows from the others, ``Phi_e = (theta - sum_{j != e} w_j Phi_j) /
w_e`` - and the others are the transverse coordinates' joints (:mod:`imupipe.dynamics.transverse`); for a joint
generator the eliminated joint is the generator itself. On the constraint the passive row
``B_perp (M qdd + C qd + G) = 0`` becomes (eq. 4.39), whatever the generator,

    alpha(theta) thetadd + beta(theta) thetad^2 + gamma(theta) = 0,
    alpha = B_perp M(Phi) Phi',  beta = B_perp [M(Phi) Phi'' + C(Phi, Phi') Phi'],  gamma = B_perp G(Phi)  (4.38)

(``qd = Phi' thetad``, ``qdd = Phi' thetadd + Phi'' thetad^2`` need only ``q = Phi(theta)``), evaluated here with
one RNEA call: ``rnea(Phi, Phi', Phi'') = M Phi'' + C(Phi, Phi') Phi' + G``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from imupipe.errors import ModelError

from .model import PlanarModel

#: Largest |w^T Phi(theta) - theta| coefficient mismatch (relative to the largest coefficient and weight)
#: accepted when every joint's polynomial is given with a combination generator.
_IDENTITY_RTOL = 1e-8


@dataclass(frozen=True)
class VirtualConstraint:
    """``q = Phi(theta)`` over the joints of a model, with ``theta = w^T q``.

    Attributes:
        joint_names: All joints, in model order.
        generator: Name of theta: a joint, or the name of the combination (e.g. ``thigh``).
        coefficients: (n, K) polynomial coefficients of every ``Phi_j``, low to high power; ``w^T coefficients =
            [0, 1, 0, ...]`` (the eliminated joint's row is recomputed from the others so that it holds exactly).
        weights: ``w`` (n,) with ``theta = w^T q`` [-]; None: the unit vector of the joint ``generator``.
        eliminated: The joint whose ``Phi`` follows from the others (``w`` non-zero there); None: the generator
            when it is a joint, else the joint with the largest ``|w_j|`` (the last of equal ones).
    """

    joint_names: tuple[str, ...]
    generator: str
    coefficients: np.ndarray
    weights: np.ndarray | None = None
    eliminated: str | None = None
    _derivatives: tuple[np.ndarray, ...] = field(init=False, repr=False, compare=False)

    @staticmethod
    def from_polynomials(
        joint_names: Sequence[str],
        generator: str,
        polynomials: Mapping[str, Sequence[float]],
        weights: Mapping[str, float] | None = None,
    ) -> VirtualConstraint:
        """Build from ``{joint: [c0, c1, ...]}`` (contract ``[vhc]``).

        Args:
            joint_names: The model's joints, in order.
            generator: A joint (``weights`` None), or the name of ``theta = sum_j weights[j] q_j``.
            polynomials: Every joint but the generator joint; with ``weights``, every joint but one (the
                eliminated joint, derived from ``w^T Phi = theta``) or every joint (then ``w^T Phi = theta`` is
                checked to a relative 1e-8 of the coefficients).
            weights: ``{joint: w_j}`` [-] of a combination generator (joints left out weigh 0); None: a joint.

        Raises:
            ModelError: An unknown joint, a missing polynomial, non-finite numbers, zero weights, or polynomials
                that contradict ``w^T Phi(theta) = theta``.
        """
        names = tuple(joint_names)
        unknown = sorted(set(polynomials) - set(names))
        if unknown:
            raise ModelError(
                f"vhc.polynomials: {', '.join(unknown)} not joints of the model ({', '.join(names)})"
            )
        w = _weight_vector(names, generator, weights)
        if weights is None and generator in polynomials:
            raise ModelError(
                f"vhc.polynomials: {generator!r} is the generator; its constraint is theta itself"
            )
        missing = [j for j in names if j not in polynomials and (weights is not None or j != generator)]
        if weights is not None and len(missing) > 1:
            raise ModelError(
                f"vhc.polynomials: no polynomial for {', '.join(missing)} (with a combination generator only one"
                " joint may be left out: the one derived from theta = w^T q)"
            )
        if weights is None and missing:
            raise ModelError(f"vhc.polynomials: no polynomial for {', '.join(missing)}")
        eliminated = missing[0] if missing else (generator if weights is None else None)
        if eliminated is not None and w[names.index(eliminated)] == 0.0:
            raise ModelError(
                f"vhc.polynomials: {eliminated!r} is left out but does not enter theta = w^T q (weight 0)"
            )
        degree = max([1] + [len(c) - 1 for c in polynomials.values()])
        coeffs = np.zeros((len(names), degree + 1))
        for i, j in enumerate(names):
            if j == eliminated:
                continue
            c = np.asarray(polynomials[j], float)
            if c.ndim != 1 or c.size == 0 or not np.all(np.isfinite(c)):
                raise ModelError(f"vhc.polynomials.{j}: expected a non-empty list of finite numbers")
            coeffs[i, : c.size] = c
        if eliminated is None:
            target = np.zeros(degree + 1)
            target[1] = 1.0
            mismatch = float(np.max(np.abs(w @ coeffs - target)))
            scale = max(1.0, float(np.max(np.abs(coeffs)))) * max(1.0, float(np.max(np.abs(w))))
            if mismatch > _IDENTITY_RTOL * scale:
                raise ModelError(
                    f"vhc.polynomials: sum_j w_j Phi_j(theta) differs from theta = {generator} by {mismatch:.3g}"
                    " in its coefficients; give every joint but one (derived) or consistent polynomials"
                )
        return VirtualConstraint(names, generator, coeffs, None if weights is None else w, eliminated)

    def __post_init__(self) -> None:
        names = tuple(self.joint_names)
        w = (
            _weight_vector(names, self.generator, None)
            if self.weights is None
            else np.asarray(self.weights, float)
        )
        if w.shape != (len(names),) or not np.all(np.isfinite(w)) or not np.any(w != 0.0):
            raise ModelError(f"vhc.generator_weights: expected {len(names)} finite weights, not all zero")
        elim = self.eliminated
        if elim is None:
            elim = self.generator if self.weights is None else names[_largest_last(np.abs(w))]
        if elim not in names or w[names.index(elim)] == 0.0:
            raise ModelError(f"vhc: the eliminated joint {elim!r} must be a joint with a non-zero weight")
        e = names.index(elim)
        c = np.array(self.coefficients, float)
        if c.ndim != 2 or c.shape[0] != len(names) or c.shape[1] < 2:
            raise ModelError(f"vhc: coefficients must be ({len(names)}, >= 2), got {c.shape}")
        rest = np.delete(np.arange(len(names)), e)
        row = np.zeros(c.shape[1])
        row[1] = 1.0
        if np.any(w[rest] != 0.0):
            row = row - w[rest] @ c[rest]
        c[e] = row / w[e]  # w^T Phi = theta exactly (for a joint generator: [0, 1, 0, ...])
        derivs = [c]
        for _ in range(3):
            d = derivs[-1][:, 1:] * np.arange(1, derivs[-1].shape[1])
            derivs.append(d if d.shape[1] else np.zeros((c.shape[0], 1)))
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "coefficients", c)
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "eliminated", elim)
        object.__setattr__(self, "_derivatives", tuple(derivs))

    @property
    def theta_weights(self) -> np.ndarray:
        """``w`` (n,): ``theta = w^T q`` [-]."""
        assert self.weights is not None  # set by __post_init__
        return self.weights

    @property
    def is_joint_generator(self) -> bool:
        """True when theta is one joint's own coordinate (``w`` the unit vector of ``generator``)."""
        return (
            self.generator in self.joint_names
            and self.eliminated == self.generator
            and bool(
                np.count_nonzero(self.theta_weights) == 1 and self.theta_weights[self.eliminated_index] == 1.0
            )
        )

    @property
    def eliminated_index(self) -> int:
        """Index of the eliminated joint (the generator itself for a joint generator)."""
        assert self.eliminated is not None  # set by __post_init__
        return self.joint_names.index(self.eliminated)

    @property
    def generator_index(self) -> int:
        """Index of the generator joint.

        Raises:
            ModelError: theta is a combination of joints (use :meth:`theta`).
        """
        if not self.is_joint_generator:
            raise ModelError(
                f"vhc: the generator {self.generator!r} is a combination of joints, not one joint"
            )
        return self.eliminated_index

    @property
    def other_indices(self) -> tuple[int, ...]:
        """The joints of the transverse coordinates ``y`` (every joint but the eliminated one), in model order."""
        e = self.eliminated_index
        return tuple(i for i in range(len(self.joint_names)) if i != e)

    def theta(self, q: np.ndarray) -> np.ndarray | float:
        """``theta = w^T q`` of joint values ``q`` (..., n) (or of rates: ``thetad = w^T qd``) [rad, rad/s]."""
        x = np.asarray(q, float)
        if self.is_joint_generator:
            out = x[..., self.eliminated_index]
        else:
            out = x @ self.theta_weights
        return float(out) if np.ndim(out) == 0 else out

    def embedding(self) -> np.ndarray:
        """``E`` (n, n-1): ``q = Phi(theta) + E y`` with ``w^T E = 0`` and ``E[O] = I`` (O = :attr:`other_indices`)."""
        n, e = len(self.joint_names), self.eliminated_index
        others = list(self.other_indices)
        emb = np.eye(n)[:, others]
        w = self.theta_weights
        emb[e] = -w[others] / w[e]
        return emb

    def phi(self, theta: float, derivative: int = 0) -> np.ndarray:
        """``Phi`` (derivative 0), ``Phi'`` (1), ``Phi''`` (2) or the third derivative (3) at ``theta``, (n,)
        (eq. 4.33)."""
        if not 0 <= derivative <= 3:
            raise ValueError("derivative must be 0..3")
        c = self._derivatives[derivative]
        powers = [1.0]
        for _ in range(c.shape[1] - 1):
            powers.append(powers[-1] * float(theta))
        return c @ np.array(powers)

    def phi012(self, theta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Phi, Phi', Phi'')`` at ``theta``, each (n,): :meth:`phi` for derivatives 0, 1, 2 (the same
        numbers) with the powers of theta formed once."""
        c0, c1, c2 = self._derivatives[:3]  # type: ignore[attr-defined]
        powers = [1.0]
        th = float(theta)
        for _ in range(c0.shape[1] - 1):
            powers.append(powers[-1] * th)
        p = np.array(powers)
        return c0 @ p, c1 @ p[: c1.shape[1]], c2 @ p[: c2.shape[1]]

    def polynomials(self) -> dict[str, list[float]]:
        """``{joint: [c0, c1, ...]}``: every joint but the generator joint, or every joint for a combination
        generator (:meth:`from_polynomials` with :meth:`weights_by_joint` rebuilds the same constraint)."""
        skip = self.generator if self.is_joint_generator else None
        return {j: self.coefficients[i].tolist() for i, j in enumerate(self.joint_names) if j != skip}

    def weights_by_joint(self) -> dict[str, float]:
        """``{joint: w_j}`` of the joints in theta (non-zero weights only)."""
        return {j: float(v) for j, v in zip(self.joint_names, self.theta_weights, strict=True) if v != 0.0}


def _largest_last(values: np.ndarray) -> int:
    """Index of the largest value, the last of equal ones."""
    return int(len(values) - 1 - np.argmax(values[::-1]))


def _weight_vector(names: tuple[str, ...], generator: str, weights: Mapping[str, float] | None) -> np.ndarray:
    w = np.zeros(len(names))
    if weights is None:
        if generator not in names:
            raise ModelError(
                f"vhc.generator: {generator!r} is not a joint of the model ({', '.join(names)}); a combination"
                " of joints needs its weights (vhc.generator_weights)"
            )
        w[names.index(generator)] = 1.0
        return w
    unknown = sorted(set(weights) - set(names))
    if unknown:
        raise ModelError(
            f"vhc.generator_weights: {', '.join(unknown)} not joints of the model ({', '.join(names)})"
        )
    for j, v in weights.items():
        try:
            x = float(v)
        except (TypeError, ValueError):
            x = float("nan")
        if not np.isfinite(x) or isinstance(v, bool):
            raise ModelError(f"vhc.generator_weights.{j}: expected a finite number, got {v!r}")
        w[names.index(j)] = x
    if not np.any(w != 0.0):
        raise ModelError("vhc.generator_weights: every weight is 0; theta = w^T q needs a non-zero weight")
    if generator in names and not (np.count_nonzero(w) == 1 and w[names.index(generator)] == 1.0):
        raise ModelError(
            f"vhc.generator: {generator!r} names a joint but its weights are {dict(weights)}; name a combination"
            " differently (e.g. thigh)"
        )
    return w


@dataclass(frozen=True, eq=False)
class ReducedDynamics:
    """``alpha thetadd + beta thetad^2 + gamma = 0`` of ``model`` under ``vhc`` (eq. 4.38-4.39)."""

    model: PlanarModel
    vhc: VirtualConstraint

    def coefficients(self, theta: float) -> tuple[float, float, float]:
        """``(alpha, beta, gamma)`` at ``theta`` (eq. 4.38).

        The last evaluation is remembered: the orbit's state and the transverse linearisation ask for the same
        theta one after the other (one crba, one rnea and one gravity call saved each time, same numbers)."""
        th = float(theta)
        last = self.__dict__.get("_last_coefficients")
        if last is not None and last[0] == th and math.copysign(1.0, last[0]) == math.copysign(1.0, th):
            return last[1]  # type: ignore[no-any-return]
        m = self.model
        q, dq, ddq = self.vhc.phi012(theta)
        p = m.passive_index
        gravity = m.G(q)[p]
        alpha = float(m.M(q)[p] @ dq)
        beta = float(m.inverse_dynamics(q, dq, ddq)[p] - gravity)
        out = (alpha, beta, float(gravity))
        self.__dict__["_last_coefficients"] = (th, out)  # frozen dataclass: a memo, not a field
        return out

    def alpha(self, theta: float) -> float:
        """alpha(theta) of the reduced dynamics ``alpha thetadd + beta thetad^2 + gamma = 0`` (eq. 4.38)."""
        q = self.vhc.phi(theta)
        return float(self.model.M(q)[self.model.passive_index] @ self.vhc.phi(theta, 1))

    def beta(self, theta: float) -> float:
        """beta(theta) of the reduced dynamics (eq. 4.38)."""
        return self.coefficients(theta)[1]

    def gamma(self, theta: float) -> float:
        """gamma(theta) of the reduced dynamics (eq. 4.38)."""
        return self.coefficients(theta)[2]

    def thetaddot(self, theta: float, thetadot: float) -> float:
        """``thetadd = -(beta thetad^2 + gamma) / alpha`` (eq. 4.39); inf where alpha = 0."""
        a, b, g = self.coefficients(theta)
        return -(b * thetadot**2 + g) / a if a != 0.0 else float("inf")

    def full_state(self, theta: float, thetadot: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q, qd) = (Phi(theta), Phi'(theta) thetad)`` on the constraint."""
        return self.vhc.phi(theta), self.vhc.phi(theta, 1) * thetadot


def reduced_dynamics(model: PlanarModel, vhc: VirtualConstraint) -> ReducedDynamics:
    """Reduced dynamics of ``model`` under ``vhc`` (checks that both name the same joints)."""
    if tuple(vhc.joint_names) != model.joint_names:
        raise ModelError(
            f"vhc joints ({', '.join(vhc.joint_names)}) differ from the model's ({', '.join(model.joint_names)})"
        )
    return ReducedDynamics(model, vhc)
