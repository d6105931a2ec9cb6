"""Stage 6, model: the planar model the controller is built for (built-in human4 or a URDF) -> model.urdf."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from imupipe.config import Config
from imupipe.pipeline.base import NoInputs, Stage, StageResult, files_of
from imupipe.report.summaries import ModelSummary

if TYPE_CHECKING:
    from imupipe.dynamics.model import PlanarModel

OUTPUT = "model.urdf"


def input_files(cfg: Config) -> list[Path]:
    """The URDF's file (hashed into the cache key), when the model is one."""
    return files_of(cfg.model.urdf) if cfg.model.urdf else []


def build_model(cfg: Config, out_dir: Path | None) -> tuple[PlanarModel, tuple[str, ...]]:
    """The :class:`~imupipe.dynamics.model.PlanarModel` of ``cfg.model``; with ``out_dir`` the human4 URDF too."""
    from imupipe.dynamics.urdf import build_human4, export_urdf, load_urdf

    m = cfg.model
    if m.urdf:
        return load_urdf(m.urdf, passive_joint=m.passive_joint), ()
    h = m.human
    model = build_human4(h.height_m, h.mass_kg, preset=h.preset, passive_joint=m.passive_joint)
    if out_dir is None:
        return model, ()
    from imupipe.dynamics.anthropometry import human4_chain, human4_params

    export_urdf(human4_chain(human4_params(h.height_m, h.mass_kg, preset=h.preset)), out_dir / OUTPUT)
    return model, (OUTPUT,)


def run(inputs: NoInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Build the model (and write its URDF when it is the built-in one)."""
    model, outputs = build_model(cfg, out_dir)
    names = tuple(model.pin_model.names[1:])
    summary = ModelSummary(cfg.model.urdf or cfg.model.builtin, names, cfg.model.passive_joint)
    return StageResult(artifact=model, summary=summary, outputs=outputs)


STAGE = Stage(
    name="model",
    description="Build the planar model (human4 or a URDF), export it as URDF",
    version=3,
    sections=("model",),
    needs=(),
    inputs=NoInputs,
    summary_type=ModelSummary,
    run=run,
    input_files=input_files,
)
