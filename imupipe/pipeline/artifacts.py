"""What the stages hand on to each other, where it is not a library result as it stands.

The ingest, fusion, angles and model stages hand on a library result (:class:`~imupipe.io.streams.SyncedTrial`,
:class:`~imupipe.fusion.FusionResult`, :class:`~imupipe.kinematics.AnglesResult`,
:class:`~imupipe.dynamics.PlanarModel`); the control stage its
:class:`~imupipe.pipeline.control_chain.ControlArtifact`, the interaction stage an
:class:`~imupipe.balance.interaction.InteractionArtifact`. The others are here, so that a stage reads another's
artifact without importing the other stage.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from imupipe.motion.generator import GeneratorChoice
    from imupipe.motion.phases import PhasesResult
    from imupipe.simulation.closed_loop import ClosedLoopResult
    from imupipe.vhc.fit import VhcResult
    from imupipe.viz.log import VhcPhaseSeries


@dataclass(frozen=True)
class MotionArtifact:
    """The motion stage's result.

    Attributes:
        phases: Phases, repetitions and clinical figures (``phases.json``).
        choice: The motion generator and its monotone theta per transition (``generator.json``).
    """

    phases: PhasesResult
    choice: GeneratorChoice


@dataclass(frozen=True)
class VhcArtifact:
    """The vhc stage's result.

    Attributes:
        result: The fitted constraints (``vhc.json``).
        series: Per transition phase, the samples and the fit the rerun recording shows.
    """

    result: VhcResult
    series: tuple[VhcPhaseSeries, ...] = ()


@dataclass(frozen=True)
class SimulationArtifact:
    """The simulation stage's result.

    Attributes:
        status: ``simulation.json`` ``status``: ``completed`` or ``diverged``.
        reason: Why it diverged (empty when it completed).
        result: The closed loop's samples (up to the divergence); None when it diverged before its first one.
    """

    status: str
    reason: str
    result: ClosedLoopResult | None
