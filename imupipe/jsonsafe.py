"""Strict-JSON values: result files are written with ``allow_nan=False``, so a diagnostic that can be undefined
(a height change over a movement too long to trust, an empty residual) must say so as ``null``."""

from __future__ import annotations

import math
from typing import Any


def json_ready(obj: Any) -> Any:
    """JSON-ready copy: dicts (keys as strings), lists and tuples recursively, objects with ``to_dict``
    expanded, numpy scalars and arrays to Python values and lists, NaN and infinities to None, any other object
    as its ``str``."""
    if isinstance(obj, dict):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_ready(v) for v in obj]
    if hasattr(obj, "to_dict"):
        return json_ready(obj.to_dict())
    if hasattr(obj, "tolist"):
        return json_ready(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, int | float | str | bool) or obj is None:
        return obj
    return str(obj)


def finite_or_none(x: Any) -> float | None:
    """``float(x)``, or None (JSON null) where it is NaN or infinite.

    Args:
        x: A number (Python or numpy scalar).
    """
    x = float(x)
    return x if math.isfinite(x) else None


def finite_range(values: Any) -> list[float | None]:
    """``[min, max]`` over the finite values, ``[None, None]`` when there is none.

    Args:
        values: Any array-like of numbers (NaN where missing).
    """
    import numpy as np

    a = np.asarray(values, dtype=float)
    if not np.isfinite(a).any():
        return [None, None]
    return [finite_or_none(np.nanmin(a)), finite_or_none(np.nanmax(a))]
