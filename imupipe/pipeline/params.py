"""Config section -> library parameter object, by field name (the config mirrors the library's units)."""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from pydantic import BaseModel

T = TypeVar("T")


def params_from(section: BaseModel, cls: type[T], **extra: Any) -> T:
    """Build ``cls`` from every field of ``section`` plus ``extra``; a config field the class lacks is a bug."""
    names = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    values = {**section.model_dump(), **extra}
    unknown = sorted(set(values) - names)
    if unknown:
        raise TypeError(f"{cls.__name__} has no field(s) {unknown}: config schema and library disagree")
    return cls(**values)
