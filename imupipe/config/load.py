"""Load a config: defaults < TOML file < ``--set a.b=value`` overrides, validated, paths resolved.

Errors are :class:`~imupipe.errors.ConfigError` with one line naming the file (or ``--set``) and the key path,
e.g. ``config.toml: unknown key 'vhc.degre'``.
"""

from __future__ import annotations

import copy
import hashlib
import json
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import tomli_w
from pydantic import BaseModel, ValidationError

from imupipe.config.schema import Config
from imupipe.errors import ConfigError

_Model = TypeVar("_Model", bound=BaseModel)

#: Config keys holding paths, resolved against the folder of the file that names them.
PATH_KEYS: tuple[tuple[str, ...], ...] = (
    ("input", "path"),
    ("input", "mapping_xml"),
    ("calibration", "trial"),
    ("model", "urdf"),
)


def _loc(loc: Iterable[int | str]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def format_validation_error(source: str, err: ValidationError) -> str:
    """One line per pydantic error, joined: ``source: unknown key 'a.b'`` or ``source: key 'a.b': why``."""
    parts = []
    for e in err.errors():
        loc = _loc(e["loc"])
        if e["type"] == "extra_forbidden":
            parts.append(f"unknown key '{loc}'")
        elif e["type"] == "missing":
            parts.append(f"missing key '{loc}'")
        else:
            parts.append(f"key '{loc}': {e['msg']} (got {e.get('input')!r})")
    return f"{source}: " + "; ".join(parts)


def validate_section(model: type[_Model], data: Mapping[str, Any], source: str) -> _Model:
    """Validate a plain dict against ``model`` (the run's :class:`Config`, a control spec); ``source`` names the
    file in the error.

    Raises:
        ConfigError: One line naming ``source`` and every bad key path.
    """
    try:
        return model.model_validate(dict(data))
    except ValidationError as err:
        raise ConfigError(format_validation_error(source, err)) from err


def validate(data: Mapping[str, Any], source: str) -> Config:
    """Validate a plain dict against the run's schema; ``source`` names the file in the error."""
    return validate_section(Config, data, source)


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file; a missing, unreadable or malformed file is a :class:`ConfigError` naming it."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise ConfigError(f"{p}: no such config file") from err
    except (IsADirectoryError, UnicodeDecodeError) as err:
        raise ConfigError(f"{p}: not a readable TOML text file") from err
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{p}: invalid TOML: {err}") from err


def parse_override(item: str) -> tuple[tuple[str, ...], Any]:
    """``"vhc.degree=5"`` -> (("vhc", "degree"), 5). Values are TOML literals: a string is quoted
    (``fusion.mode="6axis"``); a bare word is refused with the quoted form to type, never guessed.

    Raises:
        ConfigError: No ``=``, an empty key part, or a value that is not one TOML literal.
    """
    key, sep, raw = item.partition("=")
    key = key.strip()
    if not sep or not key or any(not k for k in key.split(".")):
        raise ConfigError(f"--set {item!r}: expected key.path=value, e.g. vhc.degree=5")
    raw = raw.strip()
    try:
        parsed = tomllib.loads(f"v = {raw}")
    except tomllib.TOMLDecodeError:
        parsed = {}
    if list(parsed) != ["v"]:
        quoted = raw.replace("\\", "\\\\").replace('"', '\\"')
        raise ConfigError(
            f"--set {item!r}: {raw!r} is not a TOML literal (a number, true/false, a list, or a quoted string); "
            f"for a string quote it: --set '{key}=\"{quoted}\"'"
        )
    return tuple(key.split(".")), parsed["v"]


def apply_overrides(data: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A deep copy of ``data`` with each ``key.path=value`` override (a TOML literal, :func:`parse_override`) applied."""
    out = copy.deepcopy(data)
    for item in overrides:
        keys, value = parse_override(item)
        node = out
        for k in keys[:-1]:
            child = node.setdefault(k, {})
            if not isinstance(child, dict):
                raise ConfigError(f"--set {item!r}: '{k}' is a value, not a section")
            node = child
        node[keys[-1]] = value
    return out


def _resolve_paths(data: dict[str, Any], base: Path) -> dict[str, Any]:
    out = copy.deepcopy(data)
    for section, key in PATH_KEYS:
        sec = out.get(section)
        if not isinstance(sec, dict) or sec.get(key) in (None, ""):
            continue
        val = sec[key]
        if isinstance(val, list):
            sec[key] = [str((base / v).resolve()) if isinstance(v, str) else v for v in val]
        elif isinstance(val, str):
            sec[key] = str((base / val).resolve())
    return out


def load_config(path: str | Path | None, overrides: Iterable[str] = ()) -> Config:
    """Defaults < file < overrides. Relative paths in the file resolve against its folder, in ``--set`` against
    the working directory. The returned config holds absolute paths."""
    overrides = list(overrides)
    if path is None:
        data: dict[str, Any] = {}
    else:
        p = Path(path)
        data = _resolve_paths(read_toml(p), p.resolve().parent)
        validate(data, str(path))
    if overrides:
        only = _resolve_paths(apply_overrides({}, overrides), Path.cwd())
        data = copy.deepcopy(data)
        _deep_merge(data, only)
        validate(data, "--set")
    return validate(data, str(path) if path is not None else "defaults")


def _deep_merge(dst: dict[str, Any], src: Mapping[str, Any]) -> None:
    for k, v in src.items():
        if isinstance(v, Mapping) and isinstance(dst.get(k), dict):
            _deep_merge(dst[k], v)
        else:
            dst[k] = copy.deepcopy(v)


def to_plain(cfg: Config) -> dict[str, Any]:
    """JSON/TOML-ready dict (None values dropped: TOML has no null, and None is every such field's default)."""
    return cfg.model_dump(mode="json", exclude_none=True)


def to_toml(cfg: Config) -> str:
    """The resolved config as TOML text (every key, paths absolute)."""
    return tomli_w.dumps(to_plain(cfg))


def canonical_json(obj: Any) -> str:
    """Sorted, compact, strict JSON of ``obj``: the text the config and stage hashes are taken of."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_hash(cfg: Config) -> str:
    """sha256 of the canonical JSON of the resolved config."""
    return hashlib.sha256(canonical_json(cfg.model_dump(mode="json")).encode()).hexdigest()


def section_hash(cfg: Config, sections: Iterable[str]) -> str:
    """sha256 (hex) of the canonical JSON of the named sections of ``cfg``: a stage's config slice key."""
    dump = cfg.model_dump(mode="json")
    return hashlib.sha256(canonical_json({s: dump[s] for s in sections}).encode()).hexdigest()
