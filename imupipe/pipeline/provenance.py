"""What produced a result folder: ``config.resolved.toml`` and ``provenance.json``.

``provenance.json`` holds the config hash (sha256 of the canonical JSON of the resolved config), the sha256 of
every input file, the versions of the packages that shaped the numbers, the command line and the timings.
``imupipe run DIR/config.resolved.toml`` reproduces the run.
"""

from __future__ import annotations

import platform
import sys
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from imupipe import __version__
from imupipe.config import Config, config_hash, to_toml
from imupipe.io.atomic import write_json, write_text

RESOLVED = "config.resolved.toml"
PROVENANCE = "provenance.json"
PACKAGES = (
    "numpy",
    "scipy",
    "pandas",
    "pydantic",
    "pin",
    "casadi",
    "filterpy",
    "numba",
    "matplotlib",
    "rerun-sdk",
    "dask",
    "distributed",
)


def package_versions() -> dict[str, str]:
    """Versions of imupipe, Python and the scientific packages a result depends on."""
    out = {"imupipe": __version__, "python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def resolved_header() -> str:
    """The comment block at the top of ``config.resolved.toml``."""
    return (
        "# The resolved config of this run (defaults < file < --set, paths absolute).\n"
        "# `imupipe run <this file> -o DIR` reproduces it.\n"
    )


def write_resolved_config(out_dir: Path, cfg: Config) -> None:
    """Write ``config.resolved.toml`` (atomically)."""
    write_text(out_dir / RESOLVED, resolved_header() + to_toml(cfg))


def write_provenance(
    out_dir: Path,
    cfg: Config,
    input_sha256: dict[str, str],
    timings_s: dict[str, float],
    argv: Sequence[str] | None,
) -> dict[str, Any]:
    """Write ``provenance.json``: config hash, input sha256, package versions, timings [s], argv; return it."""
    doc = {
        "config_hash": config_hash(cfg),
        "config_file": RESOLVED,
        "inputs_sha256": dict(sorted(input_sha256.items())),
        "packages": package_versions(),
        "argv": list(argv) if argv is not None else list(sys.argv),
        "platform": platform.platform(),
        "timings_s": timings_s,
    }
    write_json(out_dir / PROVENANCE, doc)
    return doc
