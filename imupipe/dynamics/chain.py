"""Parameters of a planar serial chain and the Pinocchio model built from them.

A chain is an ordered tuple of links, each moved by one joint relative to its parent (the previous link; the
first link's parent is the fixed world). A link's frame is its joint's frame (the URDF convention): the joint
origin is given in the parent link's frame, the centre of mass and inertia in the link's own frame. Revolute
joints rotate about a common axis (the plane normal, by default +y = the contract's mediolateral axis pointing
left); prismatic joints translate along a direction in the plane.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
import pinocchio as pin

from imupipe.conventions import GRAVITY_IN_WORLD_MPS2
from imupipe.errors import ModelError

JointType = Literal["revolute", "prismatic"]


@dataclass(frozen=True)
class LinkParams:
    """One rigid link and the joint that moves it.

    Attributes:
        name: Link (body) name.
        joint_name: Name of the joint moving the link relative to its parent.
        joint_type: ``"revolute"`` (angle in [rad]) or ``"prismatic"`` (displacement in [m]).
        origin_in_parent_m: Joint origin in the parent link's frame (world for the first link) [m], (3,).
        axis_in_link: Joint axis (unit) in the link's frame, (3,).
        mass_kg: Link mass [kg].
        com_in_link_m: Centre of mass in the link's frame [m], (3,).
        inertia_about_com_kgm2: Diagonal (ixx, iyy, izz) of the inertia about the CoM, link axes [kg m^2].
    """

    name: str
    joint_name: str
    joint_type: JointType
    origin_in_parent_m: tuple[float, float, float]
    axis_in_link: tuple[float, float, float]
    mass_kg: float
    com_in_link_m: tuple[float, float, float]
    inertia_about_com_kgm2: tuple[float, float, float]

    def with_added_mass(
        self, mass_kg: float, com_in_link_m: tuple[float, float, float], iyy_about_own_com_kgm2: float
    ) -> LinkParams:
        """This link with a rigidly attached extra body (e.g. an exoskeleton segment) merged into it.

        The combined CoM is the mass-weighted mean; the combined inertia follows the parallel-axis theorem.
        The extra body's inertia about its own CoM is given about the link's y axis only (isotropic guess for
        ixx, izz), which is the only component a planar model about y uses.
        """
        if mass_kg < 0.0:
            raise ModelError(f"link {self.name!r}: added mass must be >= 0 kg, got {mass_kg}")
        m1, m2 = self.mass_kg, float(mass_kg)
        total = m1 + m2
        if total <= 0.0:
            return self
        c1, c2 = np.asarray(self.com_in_link_m, float), np.asarray(com_in_link_m, float)
        com = (m1 * c1 + m2 * c2) / total

        def shifted(c: np.ndarray, m: float) -> np.ndarray:
            d = c - com
            return m * np.array([d[1] ** 2 + d[2] ** 2, d[0] ** 2 + d[2] ** 2, d[0] ** 2 + d[1] ** 2])

        inertia = (
            np.asarray(self.inertia_about_com_kgm2, float)
            + np.full(3, float(iyy_about_own_com_kgm2))
            + shifted(c1, m1)
            + shifted(c2, m2)
        )
        return replace(
            self,
            mass_kg=total,
            com_in_link_m=(float(com[0]), float(com[1]), float(com[2])),
            inertia_about_com_kgm2=(float(inertia[0]), float(inertia[1]), float(inertia[2])),
        )


@dataclass(frozen=True)
class ChainParams:
    """A planar serial chain from a fixed base.

    Attributes:
        name: Robot name (URDF ``<robot name>``).
        links: Links from the base outwards.
        base_link: Name of the fixed base link (world/foot).
    """

    name: str
    links: tuple[LinkParams, ...]
    base_link: str = "base"

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names from the base link to the tip."""
        return tuple(link.joint_name for link in self.links)


def build_pinocchio_model(chain: ChainParams) -> pin.Model:
    """Pinocchio model of ``chain`` (one 1-DoF joint per link, gravity from :mod:`imupipe.conventions`)."""
    model = pin.Model()
    model.name = chain.name
    model.gravity = pin.Motion(np.asarray(GRAVITY_IN_WORLD_MPS2, float), np.zeros(3))
    parent = 0
    for link in chain.links:
        axis = np.asarray(link.axis_in_link, float)
        norm = np.linalg.norm(axis)
        if norm < 1e-12:
            raise ModelError(f"joint {link.joint_name!r}: zero axis")
        axis = axis / norm
        joint: object
        if link.joint_type == "revolute":
            joint = pin.JointModelRevoluteUnaligned(axis)
        elif link.joint_type == "prismatic":
            joint = pin.JointModelPrismaticUnaligned(axis)
        else:
            raise ModelError(f"joint {link.joint_name!r}: type must be revolute or prismatic")
        placement = pin.SE3(np.eye(3), np.asarray(link.origin_in_parent_m, float))
        jid = model.addJoint(parent, joint, placement, link.joint_name)
        inertia = pin.Inertia(
            float(link.mass_kg), np.asarray(link.com_in_link_m, float), np.diag(link.inertia_about_com_kgm2)
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        model.addBodyFrame(link.name, jid, pin.SE3.Identity(), 0)
        parent = jid
    return model


def cart_pendulum_chain(
    cart_mass_kg: float = 1.0, pendulum_mass_kg: float = 1.0, length_m: float = 1.0
) -> ChainParams:
    """The cart-pendulum of seed 004 appendix C (eq. 3.9): a cart on x, a point mass on a massless rod.

    ``q = [cart, pendulum]``: cart position [m] along +x; pendulum angle [rad] from the upward vertical about
    +y, so the mass sits at ``(x + l sin(theta), l cos(theta))`` (seed eq. 3.3, 3.5: ``P = m g l cos(theta)``).
    """
    cart = LinkParams(
        "cart",
        "cart",
        "prismatic",
        (0.0, 0.0, 0.0),
        (1.0, 0.0, 0.0),
        cart_mass_kg,
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
    )
    pendulum = LinkParams(
        "pendulum_link",
        "pendulum",
        "revolute",
        (0.0, 0.0, 0.0),
        (0.0, 1.0, 0.0),
        pendulum_mass_kg,
        (0.0, 0.0, length_m),
        (0.0, 0.0, 0.0),
    )
    return ChainParams("cart_pendulum", (cart, pendulum), base_link="world")
