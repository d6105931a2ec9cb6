"""The files around a Motion-BIDS ``*_motion.tsv``: where it is, its ``*_channels.tsv`` (one
:class:`MotionChannel` per column) and its ``*_motion.json`` (``SamplingFrequency``). Read by
:mod:`~imupipe.io.bids_read`.
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from imupipe.errors import InputFormatError

__all__ = ["MotionChannel", "find_motion_tsv", "read_channels", "read_sidecar", "sibling"]

_REQUIRED = ("name", "component", "type", "tracked_point", "units")


@dataclass(frozen=True)
class MotionChannel:
    """One row of ``*_channels.tsv``."""

    name: str
    type: str
    component: str
    tracked_point: str
    units: str


def sibling(motion_tsv: Path, suffix: str) -> Path:
    """The sidecar ``<stem>_channels.tsv`` / ``<stem>_motion.json`` of a ``<stem>_motion.tsv[.gz]``."""
    name = motion_tsv.name
    stem = name[: -len("_motion.tsv.gz")] if name.endswith(".tsv.gz") else name[: -len("_motion.tsv")]
    return motion_tsv.with_name(stem + suffix)


def find_motion_tsv(source: str | os.PathLike[str]) -> Path:
    """The ``*_motion.tsv`` of ``source``: the file itself, or the only one in a folder (searched recursively,
    ``derivatives/`` left out).

    Raises:
        InputFormatError: None, or several in the folder (listing them: pass one).
    """
    p = Path(source)
    if p.is_file():
        return p
    if not p.is_dir():
        raise InputFormatError(f"{p}: no such file or folder")
    found = sorted(
        f
        for f in p.rglob("*_motion.tsv*")
        if f.name.endswith((".tsv", ".tsv.gz")) and "derivatives" not in f.parts
    )
    if not found:
        raise InputFormatError(f"{p}: no *_motion.tsv (a Motion-BIDS recording) in this folder")
    if len(found) > 1:
        shown = ", ".join(str(f.relative_to(p)) for f in found[:3]) + (" ..." if len(found) > 3 else "")
        raise InputFormatError(
            f"{p}: {len(found)} Motion-BIDS recordings ({shown}); set input.path to one of them"
        )
    return found[0]


def read_channels(path: Path) -> tuple[MotionChannel, ...]:
    """The rows of a ``*_channels.tsv``.

    Raises:
        InputFormatError: A missing or unreadable file, no header row, a required column missing, a row with
            another field count than the header (naming the line).
    """
    if not path.is_file():
        raise InputFormatError(f"{path}: no such file (every *_motion.tsv needs its *_channels.tsv)")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as err:
        raise InputFormatError(f"{path}: not a readable UTF-8 text file ({err})") from err
    rows = [r for r in csv.reader(io.StringIO(text), delimiter="\t") if any(c.strip() for c in r)]
    if not rows:
        raise InputFormatError(f"{path}: empty, expected a header row {' '.join(_REQUIRED)}")
    head = [c.strip() for c in rows[0]]
    missing = [c for c in _REQUIRED if c not in head]
    if missing:
        raise InputFormatError(f"{path}: line 1: no column {missing[0]!r} (required: {', '.join(_REQUIRED)})")
    out = []
    for line_no, row in enumerate(rows[1:], start=2):
        if len(row) != len(head):
            raise InputFormatError(
                f"{path}: line {line_no}: {len(row)} TAB-separated fields, expected {len(head)}"
            )
        cell = dict(zip(head, (c.strip() for c in row), strict=True))
        out.append(
            MotionChannel(
                cell["name"], cell["type"].upper(), cell["component"], cell["tracked_point"], cell["units"]
            )
        )
    return tuple(out)


def read_sidecar(path: Path) -> tuple[dict[str, object], float]:
    """A ``*_motion.json`` and its ``SamplingFrequency`` [Hz].

    Raises:
        InputFormatError: A missing file, invalid JSON, not an object, no positive ``SamplingFrequency``.
    """
    if not path.is_file():
        raise InputFormatError(f"{path}: no such file (every *_motion.tsv needs its *_motion.json)")
    try:
        sidecar = json.loads(path.read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputFormatError(f"{path}: not valid JSON ({err})") from err
    if not isinstance(sidecar, dict):
        raise InputFormatError(f"{path}: expected a JSON object")
    rate = sidecar.get("SamplingFrequency")
    if not isinstance(rate, int | float) or isinstance(rate, bool) or not np.isfinite(rate) or rate <= 0:
        raise InputFormatError(
            f"{path}: key 'SamplingFrequency' must be a positive number [Hz], got {rate!r}"
        )
    return sidecar, float(rate)
