"""The documented config template, generated from the schema (never written by hand)."""

from __future__ import annotations

from typing import Any

import tomli_w
from pydantic import BaseModel

from imupipe.config.schema import Config


def _toml_value(value: Any) -> str:
    """A one-line TOML literal (arrays and inline tables on one line)."""
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    return tomli_w.dumps({"v": value}).split("=", 1)[1].strip()


def _section_lines(model: type[BaseModel], prefix: str) -> list[str]:
    lines = [f"[{prefix}]"]
    doc = (model.__doc__ or "").strip().splitlines()
    if doc:
        lines.insert(0, f"# {doc[0]}")
    nested: list[tuple[str, type[BaseModel]]] = []
    for name, field in model.model_fields.items():
        default = field.get_default(call_default_factory=True)
        if isinstance(default, BaseModel):
            nested.append((name, type(default)))
            continue
        lines.append(f"# {field.description}")
        example = field.examples[0] if field.examples else None
        if default is None or (isinstance(default, dict | list) and not default):
            lines.append(f"# {name} = {_toml_value(example)}")
        else:
            if isinstance(default, tuple):
                default = list(default)
            lines.append(f"{name} = {_toml_value(default)}")
    out = lines
    for name, sub in nested:
        out += ["", *_section_lines(sub, f"{prefix}.{name}")]
    return out


def config_template() -> str:
    """Every section and field of :class:`Config` with its description; unset optional fields commented out."""
    out = [
        "# imupipe config (generated from the schema by `imupipe config init`).",
        "# Units in brackets; relative paths resolve against this file's folder.",
    ]
    for name, field in Config.model_fields.items():
        default = field.get_default(call_default_factory=True)
        assert isinstance(default, BaseModel)
        out += ["", *_section_lines(type(default), name)]
    return "\n".join(out) + "\n"
