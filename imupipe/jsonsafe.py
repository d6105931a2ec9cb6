"""Strict-JSON values: result files are written with ``allow_nan=False``, so a diagnostic that can be undefined
(a height change over a movement too long to trust, an empty residual) must say so as ``null``."""

from __future__ import annotations

from typing import Any

import numpy as np


def json_ready(obj: Any) -> Any:
    """NaN / inf -> None and numpy scalars -> float, recursively through dicts, lists and tuples."""
    if isinstance(obj, dict):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_ready(v) for v in obj]
    if isinstance(obj, float | np.floating):
        return float(obj) if np.isfinite(obj) else None
    return obj
