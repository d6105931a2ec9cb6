"""Shared pieces of the config schema: the frozen, extra-forbidding base section and common types."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict

_DEG = math.pi / 180.0
Segment = Literal["shank", "thigh", "trunk", "arm"]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
