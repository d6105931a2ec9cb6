"""`PlanarModel`: a planar serial chain with one passive joint, seed 004 eq. (4.10).

    M(q) qdd + C(q, qd) qd + G(q) = B u,     u in R^(n-1)

with ``q`` the joint coordinates in chain order (revolute [rad], prismatic [m]), ``B`` (n x (n-1)) the columns
of the identity at the actuated joints and ``B_perp = e_p^T`` (1 x n, ``B_perp B = 0``, eq. 4.35) at the passive
joint ``p``. ``C`` is Pinocchio's Coriolis matrix, for which ``Mdot - 2 C`` is skew-symmetric.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pinocchio as pin

from imupipe.errors import ModelError

#: Tolerance of the planarity checks (axis parallelism), dimensionless.
_AXIS_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class PlanarModel:
    """A planar serial chain (all joints 1-DoF) with exactly one passive joint.

    Attributes:
        pin_model: The Pinocchio model (fixed base, gravity along -z of the world).
        passive_joint: Name of the unactuated joint.
        plane_normal: Common rotation axis of the revolute joints, world frame, at ``q = 0`` (unit, (3,)).
    """

    pin_model: pin.Model
    passive_joint: str
    plane_normal: np.ndarray = field(init=False, repr=False)
    _data: pin.Data = field(init=False, repr=False)

    def __post_init__(self) -> None:
        model = self.pin_model
        names = tuple(model.names[1:])
        if model.njoints < 3:
            raise ModelError(f"model {model.name!r}: needs at least 2 joints, has {model.njoints - 1}")
        for jid in range(1, model.njoints):
            if model.parents[jid] != jid - 1:
                raise ModelError(
                    f"model {model.name!r}: joint {model.names[jid]!r} branches off {model.names[model.parents[jid]]!r};"
                    " only serial chains are supported"
                )
            joint = model.joints[jid]
            if joint.nq != 1 or joint.nv != 1:
                raise ModelError(
                    f"model {model.name!r}: joint {model.names[jid]!r} ({joint.shortname()}) is not 1-DoF with nq = nv = 1"
                )
        if self.passive_joint not in names:
            raise ModelError(
                f"passive joint {self.passive_joint!r} is not a joint of the model; joints: {', '.join(names)}"
            )
        data = model.createData()
        object.__setattr__(self, "_data", data)
        object.__setattr__(self, "plane_normal", _plane_normal(model, data))

    # ----- structure -------------------------------------------------------------------------------------------
    # The structure is fixed once built: read once (the dynamics terms ask for it at every evaluation).
    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in the order of ``q`` (the Pinocchio model's, universe excluded)."""
        return tuple(self.pin_model.names[1:])

    @property
    def n(self) -> int:
        """Number of degrees of freedom (nq = nv = n)."""
        return int(self.pin_model.nv)

    @cached_property
    def passive_index(self) -> int:
        """Index of the unactuated joint in ``q``."""
        return self.joint_names.index(self.passive_joint)

    @property
    def actuated_indices(self) -> tuple[int, ...]:
        """Indices of the actuated joints in ``q`` (every joint but the passive one), the order of ``u``."""
        return tuple(i for i in range(self.n) if i != self.passive_index)

    @property
    def B(self) -> np.ndarray:
        """Input matrix (n x (n-1)): generalized force ``B u`` from actuator efforts ``u`` (eq. 4.10)."""
        return np.eye(self.n)[:, list(self.actuated_indices)]

    @property
    def B_perp(self) -> np.ndarray:
        """Annihilator of ``B`` (1 x n): ``B_perp @ B = 0`` (eq. 4.35)."""
        return np.eye(self.n)[[self.passive_index], :]

    def index(self, joint: str) -> int:
        """Index of ``joint`` in ``q``.

        Raises:
            ModelError: ``joint`` is not a joint of the model (the message lists them).
        """
        if joint not in self.joint_names:
            raise ModelError(f"{joint!r} is not a joint of the model; joints: {', '.join(self.joint_names)}")
        return self.joint_names.index(joint)

    # ----- dynamics terms --------------------------------------------------------------------------------------
    def M(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix M(q) (n x n, symmetric positive definite)."""
        m = np.array(pin.crba(self.pin_model, self._data, np.asarray(q, float)))
        return _from_upper(m)

    def M_inverse(self, q: np.ndarray) -> np.ndarray:
        """M(q)^-1, the inverse mass matrix (n, n) (Pinocchio's ``computeMinverse``, its upper triangle mirrored)."""
        m = np.array(pin.computeMinverse(self.pin_model, self._data, np.asarray(q, float)))
        return _from_upper(m)

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis matrix C(q, qd) (n x n) with ``Mdot - 2 C`` skew-symmetric."""
        return np.array(
            pin.computeCoriolisMatrix(self.pin_model, self._data, np.asarray(q, float), np.asarray(qd, float))
        )

    def G(self, q: np.ndarray) -> np.ndarray:
        """Generalized gravity G(q) = dV/dq (n,)."""
        return np.array(pin.computeGeneralizedGravity(self.pin_model, self._data, np.asarray(q, float)))

    def nonlinear_effects(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, qd) qd + G(q) (n,)."""
        return np.array(
            pin.nonLinearEffects(self.pin_model, self._data, np.asarray(q, float), np.asarray(qd, float))
        )

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations qdd (n,) for generalized forces ``tau`` (n,) (ABA, eq. 4.11)."""
        return np.array(
            pin.aba(
                self.pin_model,
                self._data,
                np.asarray(q, float),
                np.asarray(qd, float),
                np.asarray(tau, float),
            )
        )

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Generalized forces M qdd + C qd + G (n,) (RNEA)."""
        return np.array(
            pin.rnea(
                self.pin_model,
                self._data,
                np.asarray(q, float),
                np.asarray(qd, float),
                np.asarray(qdd, float),
            )
        )

    def forward_dynamics_derivatives(
        self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Analytic (d qdd/dq, d qdd/dqd, d qdd/dtau), each n x n (Pinocchio computeABADerivatives)."""
        out = pin.computeABADerivatives(
            self.pin_model, self._data, np.asarray(q, float), np.asarray(qd, float), np.asarray(tau, float)
        )
        minv = np.array(out[2])
        return np.array(out[0]), np.array(out[1]), _from_upper(minv)

    def inverse_dynamics_derivatives(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Analytic (d tau/dq, d tau/dqd, d tau/dqdd = M), each n x n (Pinocchio computeRNEADerivatives)."""
        out = pin.computeRNEADerivatives(
            self.pin_model, self._data, np.asarray(q, float), np.asarray(qd, float), np.asarray(qdd, float)
        )
        m = np.array(out[2])
        return np.array(out[0]), np.array(out[1]), _from_upper(m)

    def potential_energy(self, q: np.ndarray) -> float:
        """Potential energy at ``q`` [J] (gravity along -z of the world)."""
        return float(pin.computePotentialEnergy(self.pin_model, self._data, np.asarray(q, float)))

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Kinetic energy ``qd^T M(q) qd / 2`` [J]."""
        return float(0.5 * np.asarray(qd) @ self.M(q) @ np.asarray(qd))

    def com_in_world_m(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass of the moving links in the world frame [m] (3,)."""
        return np.array(pin.centerOfMass(self.pin_model, self._data, np.asarray(q, float)))


_UPPER: dict[int, np.ndarray] = {}


def _from_upper(m: np.ndarray) -> np.ndarray:
    """The symmetric matrix whose upper triangle Pinocchio filled (crba, computeMinverse, the derivatives).

    Element for element ``triu(m) + triu(m, 1).T`` (each entry plus 0.0, so -0.0 becomes 0.0 as there), in two
    array operations: this runs at every evaluation of the dynamics."""
    n = m.shape[0]
    upper = _UPPER.get(n)
    if upper is None:
        upper = _UPPER.setdefault(n, np.triu(np.ones((n, n), dtype=bool)))
    return np.where(upper, m, m.T) + 0.0


def _plane_normal(model: pin.Model, data: pin.Data) -> np.ndarray:
    """Check planarity at the neutral configuration and return the revolute axis (world frame).

    Revolute joints must all rotate about one axis ``n``; prismatic joints must translate perpendicular to it.
    For a serial chain with parallel revolute axes this holds at every configuration.
    """
    q0 = pin.neutral(model)
    jac = np.array(pin.computeJointJacobians(model, data, q0))  # 6 x nv, world frame, [linear; angular]
    normal: np.ndarray | None = None
    for i in range(model.nv):
        angular = jac[3:, i]
        if np.linalg.norm(angular) > 0.5:
            axis = angular / np.linalg.norm(angular)
            if normal is None:
                normal = axis
            elif np.linalg.norm(np.cross(normal, axis)) > _AXIS_TOL:
                raise ModelError(
                    f"model {model.name!r}: joint {model.names[i + 1]!r} rotates about {np.round(axis, 6).tolist()},"
                    f" not parallel to {np.round(normal, 6).tolist()}; the model must be planar"
                )
    if normal is None:
        normal = np.array([0.0, 1.0, 0.0])
    if normal @ np.array([0.0, 1.0, 0.0]) < 0.0 and abs(normal[1]) > 0.5:
        normal = -normal
    for i in range(model.nv):
        if np.linalg.norm(jac[3:, i]) <= 0.5 and abs(jac[:3, i] @ normal) > _AXIS_TOL:
            raise ModelError(
                f"model {model.name!r}: prismatic joint {model.names[i + 1]!r} moves along"
                f" {np.round(jac[:3, i], 6).tolist()}, out of the plane with normal {np.round(normal, 6).tolist()}"
            )
    return normal
