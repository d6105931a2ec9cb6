"""Stage 8, simulation: the closed loop of the full nonlinear model from a perturbed start -> simulation.json.

A closed loop that leaves the orbit does not fail the run: ``simulation.json`` then says ``"status":
"diverged"`` with the reason, the time and the distance (a finding about the controller, not bad input)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from imupipe.config import Config
from imupipe.io.atomic import write_json
from imupipe.pipeline import control_chain
from imupipe.pipeline.artifacts import SimulationArtifact
from imupipe.pipeline.base import Stage, StageResult
from imupipe.report.summaries import SimulationSummary

OUTPUT = "simulation.json"


@dataclass(frozen=True)
class SimulationInputs:
    """The controller."""

    control: control_chain.ControlArtifact


def run(inputs: SimulationInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Simulate the closed loop from a perturbed start; write simulation.json (completed or diverged)."""
    s = cfg.simulation
    result, doc = control_chain.simulate(
        inputs.control,
        periods=s.periods,
        perturbation_rad=s.perturbation_rad,
        mass_mismatch=s.mass_mismatch,
        seed=s.seed,
        control_rate_hz=s.control_rate_hz,
        mode=s.mode,
        hold_compensation=s.hold_compensation,
        mass_estimate_time_constant_s=s.mass_estimate_time_constant_s,
        body_mass_kg=None if cfg.model.urdf else cfg.model.human.mass_kg,
        allow_divergence=True,
    )
    write_json(out_dir / OUTPUT, doc)
    artifact = SimulationArtifact(str(doc["status"]), str(doc.get("reason") or ""), result)
    return StageResult(artifact, SimulationSummary.from_simulation_json(doc), outputs=(OUTPUT,))


def log(rec: Any, artifact: SimulationArtifact, cfg: Config) -> None:
    """The distance to the orbit, the torques and the simulated stick figure (nothing before a first sample)."""
    control_chain.log_simulation_result(rec, artifact.result)


STAGE = Stage(
    name="simulation",
    description="Simulate the closed loop of the full nonlinear model (perturbed start, optional mass mismatch)",
    version=4,
    sections=("simulation", "model"),
    needs=("control",),
    inputs=SimulationInputs,
    summary_type=SimulationSummary,
    run=run,
    log=log,
)
