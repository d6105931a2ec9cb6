"""Config section -> library parameter object, by field name (the config mirrors the library's units).

The schema reads its defaults from these classes (``imupipe/config/``), and the stages build them here: each
parameter has one default and one name, and no stage copies a section field by field.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from pydantic import BaseModel

from imupipe.config import Config
from imupipe.motion.generator import GeneratorParams

T = TypeVar("T")


def params_from(section: BaseModel, cls: type[T], **extra: Any) -> T:
    """Build ``cls`` from every field of ``section`` plus ``extra``; a config field the class lacks is a bug.

    Args:
        section: A config section whose fields are all fields of ``cls`` (same names, same units).
        cls: The library's frozen parameter dataclass.
        **extra: Fields of ``cls`` from elsewhere in the config.

    Raises:
        TypeError: ``section`` or ``extra`` holds a field ``cls`` does not have (the schema and the library
            disagree: a bug, not bad input).
    """
    names = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    values = {**section.model_dump(), **extra}
    unknown = sorted(set(values) - names)
    if unknown:
        raise TypeError(f"{cls.__name__} has no field(s) {unknown}: config schema and library disagree")
    return cls(**values)


def select_params(section: BaseModel, cls: type[T], prefix: str = "") -> T:
    """Build ``cls`` from the fields ``prefix + name`` of ``section``, one per field of ``cls``.

    For a section that holds several library objects (``[control]``: the orbit's start, the ``feasible_*``
    settings): ``select_params(cfg.control, FeasibleSettings, "feasible_")``.

    Raises:
        TypeError: a field of ``cls`` has no ``prefix + name`` in ``section`` (a bug of the schema).
    """
    missing = [f.name for f in dataclasses.fields(cls) if prefix + f.name not in type(section).model_fields]  # type: ignore[arg-type]
    if missing:
        raise TypeError(f"{type(section).__name__} lacks {[prefix + m for m in missing]} for {cls.__name__}")
    return cls(**{f.name: getattr(section, prefix + f.name) for f in dataclasses.fields(cls)})  # type: ignore[arg-type]


def generator_params(cfg: Config) -> GeneratorParams:
    """The generator choice's settings: its ``[motion]`` keys and the ``[vhc]`` degree that ranks candidates."""
    names = {f.name for f in dataclasses.fields(GeneratorParams)}
    keys = {k: v for k, v in cfg.motion.model_dump().items() if k in names}
    return GeneratorParams(**keys, degree=cfg.vhc.degree)
