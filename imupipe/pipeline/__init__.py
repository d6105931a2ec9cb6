"""The pipeline layer: one module per stage, in order, plus the runner, provenance and batch.

``ls imupipe/pipeline`` reads like the pipeline: ``_01_ingest`` ... ``_10_report``.
"""

from __future__ import annotations

import importlib

from imupipe.pipeline.base import Stage, StageResult

#: The contract's stages, in order (``--stop-after`` takes one of these names).
STAGE_NAMES: tuple[str, ...] = (
    "ingest",
    "fusion",
    "angles",
    "motion",
    "vhc",
    "model",
    "control",
    "simulation",
    "interaction",
    "report",
)
_MODULES = {name: f"imupipe.pipeline._{i:02d}_{name}" for i, name in enumerate(STAGE_NAMES, start=1)}


def stages() -> list[Stage]:
    """Every stage, in order (imports each stage module; their library imports stay lazy)."""
    return [importlib.import_module(_MODULES[name]).STAGE for name in STAGE_NAMES]


__all__ = ["STAGE_NAMES", "Stage", "StageResult", "stages"]
