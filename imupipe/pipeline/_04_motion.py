"""Stage 4, motion: phases (stand-to-sit, sit-to-stand) with the body's events of every repetition, the clinical
figures, and the monotone motion generator theta."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from imupipe.config import Config
from imupipe.io.atomic import write_json
from imupipe.pipeline.artifacts import MotionArtifact
from imupipe.pipeline.base import Stage, StageResult
from imupipe.pipeline.params import generator_params
from imupipe.report.summaries import MotionSummary

if TYPE_CHECKING:
    from imupipe.kinematics import AnglesResult
    from imupipe.motion.params import PhaseParams

PHASES = "phases.json"
GENERATOR = "generator.json"
#: ``[motion]`` keys that belong to the generator choice, not to the phases.
GENERATOR_KEYS = ("generator", "reversal_k", "min_snr")


@dataclass(frozen=True)
class MotionInputs:
    """The angles."""

    angles: AnglesResult


def phase_params(cfg: Config) -> PhaseParams:
    """The library's phase settings from ``[motion]`` and the body height of ``[model.human]``."""
    from imupipe.motion.params import PhaseParams

    keys = {k: v for k, v in cfg.motion.model_dump().items() if k not in GENERATOR_KEYS}
    return PhaseParams(**keys, height_m=cfg.model.human.height_m)


def run(inputs: MotionInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Detect the phases, choose the generator, write phases.json and generator.json."""
    from imupipe.errors import MotionGeneratorError
    from imupipe.motion.generator import choose_generator
    from imupipe.motion.phases import detect_phases

    m = cfg.motion
    t, q, qd, q_std = inputs.angles.available_series()
    phases = detect_phases(t, q, qd, params=phase_params(cfg))
    write_json(out_dir / PHASES, phases.to_json())
    if not phases.transitions:
        raise MotionGeneratorError(
            f"no transition phase (stand-to-sit or sit-to-stand) in the record: {phases.reason} (see {PHASES})"
        )
    gen_params = generator_params(cfg)
    choice = choose_generator(t, q, q_std, phases.transitions, generator=m.generator, params=gen_params)
    if any(
        choice.phase_trims()
    ):  # the sit-downs' overshoot cut off by the generator, on record in both files
        write_json(out_dir / PHASES, phases.to_json(generator_trims=choice.phase_trims()))
    write_json(out_dir / GENERATOR, choice.to_json())
    summary = MotionSummary.from_results(phases, choice)
    return StageResult(artifact=MotionArtifact(phases, choice), summary=summary, outputs=(PHASES, GENERATOR))


STAGE = Stage(
    name="motion",
    description="Find the stand-to-sit / sit-to-stand phases, their body events and a monotone motion generator",
    version=4,
    sections=("motion", "vhc", "model"),
    needs=("angles",),
    inputs=MotionInputs,
    summary_type=MotionSummary,
    run=run,
)
