"""Shared pieces of the config schema: the frozen, extra-forbidding base section and common types."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

from imupipe.constants import RAD_PER_DEG

_DEG = RAD_PER_DEG  # FusionConfig's name (issue 12 owns that section): radians per degree
Segment = Literal["shank", "thigh", "trunk", "arm"]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def signature_default(func: Callable[..., Any], name: str) -> Any:
    """The default of the library function's parameter ``name``: a config field reads it, never copies it.

    Raises:
        TypeError: ``name`` has no default in ``func``'s signature (the schema and the library disagree).
    """
    default = inspect.signature(func).parameters[name].default
    if default is inspect.Parameter.empty:
        raise TypeError(f"{func.__qualname__}({name}) has no default: the config schema needs one of its own")
    return default
