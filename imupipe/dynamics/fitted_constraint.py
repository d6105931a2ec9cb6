"""The VHC fitted from a recording as the constraint of a planar model (seed 004 §4.3: q = Phi(theta)).

The vhc stage fits each coordinate against the motion generator theta, per phase and pooled per kind
(:class:`imupipe.vhc.fit.VhcResult`); the controller needs the pooled fit of one kind over exactly the model's
joints, as a :class:`~imupipe.dynamics.reduced.VirtualConstraint`. theta is a model joint, or a combination of the
joints ``theta = w^T q`` (a segment angle such as the thigh's, ``vhc.json`` ``generator_weights``), whose joint
functions the fit keeps consistent (``sum_j w_j Phi_j(theta) = theta``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from imupipe.dynamics.reduced import VirtualConstraint
from imupipe.errors import ModelError
from imupipe.motion.generator import combination_formula
from imupipe.vhc.fit import VhcResult


@dataclass(frozen=True, eq=False)
class FittedConstraint:
    """The pooled fit of one kind of phase as the model's constraint.

    Attributes:
        constraint: q = Phi(theta) over the model's joints (held joints constant).
        theta_range: The fitted range of the generator theta [rad], ``(lo, hi)`` as the fit gives it.
    """

    constraint: VirtualConstraint
    theta_range: tuple[float, float]


def joint_constraint(
    vhc: VhcResult, joint_names: Iterable[str], kind: str, held: Mapping[str, float] | None = None
) -> FittedConstraint:
    """The pooled ``kind`` fit over the model's joints as a constraint, and its theta range.

    Args:
        vhc: The fitted constraints (``pooled`` per kind, ``generator``, ``weights``).
        joint_names: The model's joints, in order.
        kind: The phase kind the controller drives (``control.phase``: ``sit_to_stand`` or ``stand_to_sit``).
        held: Joints held constant (:func:`imupipe.dynamics.driven_angles.model_angles`) -> value [rad]:
            constants, not fits.

    Returns:
        The constraint and its theta range.

    Raises:
        ModelError: No phase of that kind, a joint without a constraint, a held joint inside theta, or a
            generator that is neither a joint nor a combination of the model's joints.
    """
    held = held or {}
    pooled = next((p for p in vhc.pooled if p.kind == kind), None)
    if pooled is None:
        raise ModelError(f"control.phase: no {kind} phase was found (phases.json); choose the other kind")
    joints = list(joint_names)
    coef = {**pooled.coefficients(), **{j: [v] for j, v in held.items()}}
    weights = {j: w for j, w in vhc.weights.items() if w != 0.0}
    theta_range = (float(pooled.theta_range[0]), float(pooled.theta_range[1]))
    if vhc.generator in joints:
        missing = [j for j in joints if j != vhc.generator and j not in coef]
        if missing:
            raise ModelError(f"control: the VHC has no constraint for joint(s) {missing} of the model")
        polys = {j: coef[j] for j in joints if j != vhc.generator}
        return FittedConstraint(VirtualConstraint.from_polynomials(joints, vhc.generator, polys), theta_range)
    if not weights or not set(weights) <= set(joints):
        raise ModelError(
            f"control: the VHC generator {vhc.generator!r} is neither a joint of the model ({', '.join(joints)})"
            f" nor a combination of them (generator_weights {weights}); set motion.generator to a joint or a"
            " segment of the chain"
        )
    inside = [j for j in held if j in weights]
    if inside:
        raise ModelError(
            f"control: the generator {vhc.generator} = {combination_formula(weights)} moves the held joint(s)"
            f" {inside} (not measured); choose a generator without them"
        )
    missing = [j for j in joints if j not in coef]
    if missing:
        raise ModelError(f"control: the VHC has no constraint for joint(s) {missing} of the model")
    polys = {j: coef[j] for j in joints}
    constraint = VirtualConstraint.from_polynomials(joints, vhc.generator, polys, weights)
    return FittedConstraint(constraint, theta_range)
