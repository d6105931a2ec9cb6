"""Planar models (Pinocchio), reduced dynamics under virtual holonomic constraints, closed orbits and the
transverse linearisation of seed 004 chapter 4.

Build a problem, then solve it::

    model = build_human4(1.80, 80.0)                       # or load_urdf(path, passive_joint=...)
    vhc = VirtualConstraint.from_polynomials(model.joint_names, "ankle", {"knee": [...], ...})
    reduced = reduced_dynamics(model, vhc)                 # alpha, beta, gamma (eq. 4.38)
    orbit = integrate_orbit(reduced, theta0, thetadot0)    # Orbit: periodic or finite (eq. 4.39-4.44)
    system = transverse_linearisation(model, vhc, orbit)   # A(t), B(t), x_perp, u = K^-1 (v - R) (eq. 4.55-4.64)
"""

from .anthropometry import ExoParams, ExoSegment, HumanParams, SegmentParams, human4_chain, human4_params
from .chain import ChainParams, LinkParams, build_pinocchio_model, cart_pendulum_chain
from .floquet import linear_monodromy, nonlinear_monodromy, nontrivial_multipliers
from .integral import IntegralOfMotion, integral_of_motion, phase_portrait
from .model import PlanarModel
from .orbit import Orbit, integrate_orbit
from .reduced import ReducedDynamics, VirtualConstraint, reduced_dynamics
from .transverse import TransverseSystem, transverse_linearisation
from .urdf import build_human4, chain_to_urdf_string, export_urdf, load_urdf, model_from_chain

__all__ = [
    "ChainParams",
    "ExoParams",
    "ExoSegment",
    "HumanParams",
    "IntegralOfMotion",
    "LinkParams",
    "Orbit",
    "PlanarModel",
    "ReducedDynamics",
    "SegmentParams",
    "TransverseSystem",
    "VirtualConstraint",
    "build_human4",
    "build_pinocchio_model",
    "cart_pendulum_chain",
    "chain_to_urdf_string",
    "export_urdf",
    "human4_chain",
    "human4_params",
    "integral_of_motion",
    "integrate_orbit",
    "linear_monodromy",
    "load_urdf",
    "model_from_chain",
    "nonlinear_monodromy",
    "nontrivial_multipliers",
    "phase_portrait",
    "reduced_dynamics",
    "transverse_linearisation",
]
