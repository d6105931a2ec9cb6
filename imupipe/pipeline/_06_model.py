"""Stage 6, model: the planar model the controller is built for (built-in human4 or a URDF) -> model.urdf."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from imupipe.config import Config
from imupipe.pipeline.base import Stage, StageResult, files_of

OUTPUT = "model.urdf"


def input_files(cfg: Config) -> list[Path]:
    return files_of(cfg.model.urdf) if cfg.model.urdf else []


def build_model(cfg: Config, out_dir: Path | None) -> tuple[Any, tuple[str, ...]]:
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


def run(inputs: dict[str, Any], cfg: Config, out_dir: Path) -> StageResult:
    model, outputs = build_model(cfg, out_dir)
    names = list(model.pin_model.names[1:])
    summary = {
        "headline": {
            "model": cfg.model.urdf or cfg.model.builtin,
            "joints": len(names),
            "passive": cfg.model.passive_joint,
        },
        "joints": names,
    }
    return StageResult(artifact=model, summary=summary, outputs=outputs)


STAGE = Stage(
    name="model",
    description="Build the planar model (human4 or a URDF), export it as URDF",
    version=3,
    sections=("model",),
    needs=(),
    library=(("imupipe.dynamics.urdf", "build_human4"), ("imupipe.dynamics.urdf", "load_urdf")),
    run=run,
    input_files=input_files,
)
