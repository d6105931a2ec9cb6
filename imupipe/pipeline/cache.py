"""Stage cache by content, kept in the result folder (``.cache/``).

A stage's key is the sha256 of: its name and version, the package version, its config slice, the keys of the
stages it needs, and the sha256 of every outside file it reads. A cached entry is used only when it has the
expected shape, the key matches, every output file it wrote is still there with the same sha256, and its
pickle (the artifact, then the summary) has the sha256 recorded beside it; anything else (a truncated, foreign or hand-edited entry of
any shape) is recomputed. :meth:`StageCache.discard` removes a stage's entry and the files it wrote.
"""

from __future__ import annotations

import hashlib
import json
import pickle
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

from imupipe import __version__
from imupipe.errors import OutputError
from imupipe.io.atomic import atomic_path, output_error, write_json
from imupipe.pipeline.base import StageResult, sha256_file
from imupipe.report.status import Summary

CACHE_DIR = ".cache"
MANIFEST = "manifest.json"


def stage_key(
    name: str, version: int, slice_: dict[str, Any], upstream: dict[str, str], inputs: dict[str, str]
) -> str:
    """sha256 (hex) of a stage's identity: name, version, config slice, upstream keys and input hashes."""
    doc = {
        "stage": name,
        "version": version,
        "imupipe": __version__,
        "config": slice_,
        "upstream": upstream,
        "inputs": inputs,
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _inside(rel: Any) -> bool:
    """A relative path that stays inside the result folder (never ``..``, absolute or empty)."""
    if not isinstance(rel, str) or not rel or "\\" in rel:
        return False
    p = PurePosixPath(rel)
    return not p.is_absolute() and ".." not in p.parts and p.parts[0] != CACHE_DIR


def valid_entry(entry: Any) -> bool:
    """The shape :meth:`StageCache.store` writes: key, pickled flag, pickle sha256, outputs."""
    if not isinstance(entry, dict):
        return False
    outputs = entry.get("outputs")
    return (
        isinstance(entry.get("key"), str)
        and isinstance(entry.get("pickled"), bool)
        and isinstance(outputs, dict)
        and all(_inside(k) and isinstance(v, str) for k, v in outputs.items())
        and (not entry["pickled"] or isinstance(entry.get("pickle_sha256"), str))
    )


@dataclass
class StageCache:
    """The manifest of one result folder; ``lookup`` / ``store`` / ``discard`` per stage."""

    out_dir: Path
    entries: dict[str, Any]

    @classmethod
    def open(cls, out_dir: Path) -> StageCache:
        """The cache of the result folder ``out_dir`` (empty when its manifest is missing or unreadable)."""
        path = out_dir / CACHE_DIR / MANIFEST
        try:
            entries = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            entries = {}
        if not isinstance(entries, dict):
            entries = {}
        return cls(out_dir=out_dir, entries={k: v for k, v in entries.items() if valid_entry(v)})

    def key(self, name: str) -> str | None:
        """The key the stage was cached under, or None."""
        entry = self.entries.get(name)
        return entry["key"] if entry is not None else None

    def outputs(self, name: str) -> dict[str, str]:
        """The files the cached stage wrote (relative path -> sha256); empty when it has no entry."""
        entry = self.entries.get(name)
        return dict(entry["outputs"]) if entry is not None else {}

    def _pickle(self, name: str) -> Path:
        return self.out_dir / CACHE_DIR / f"{name}.pkl"

    def lookup(self, name: str, key: str) -> StageResult | None:
        """The cached result of stage ``name`` under ``key``; None when missing, stale or damaged."""
        entry = self.entries.get(name)
        if entry is None or entry["key"] != key or not entry["pickled"]:
            return None
        for rel, digest in entry["outputs"].items():
            f = self.out_dir / rel
            if not f.is_file() or sha256_file(f) != digest:
                return None
        try:
            pkl = self._pickle(name)
            if sha256_file(pkl) != entry["pickle_sha256"]:
                return None
            with open(pkl, "rb") as stream:
                artifact, summary = pickle.load(stream), pickle.load(stream)
            if not isinstance(summary, Summary):  # a foreign pickle, or one from before typed summaries
                return None
        except Exception:  # a missing, truncated or foreign pickle: recompute
            return None
        return StageResult(artifact=artifact, summary=summary, outputs=tuple(entry["outputs"]))

    def store(self, name: str, key: str, result: StageResult) -> None:
        """Cache ``result`` of stage ``name`` under ``key`` (the files are checked by shape and sha256 on lookup)."""
        # the artifact, then the typed summary (its key order shapes the report; JSON would sort it): ``pickle.load``
        # of the file is the artifact alone. Streamed to the file through a hash: no second in-memory copy of an
        # hour-long artifact
        digest = hashlib.sha256()
        try:
            with atomic_path(self._pickle(name), durable=False) as tmp, open(tmp, "wb") as fh:
                sink = _HashingWriter(fh, digest)
                for x in (result.artifact, result.summary):
                    pickle.dump(x, sink, protocol=pickle.HIGHEST_PROTOCOL)
            data: bool | None = True
        except OutputError:  # the disk, not the artifact: no later write could succeed either
            raise
        except Exception:  # an artifact that cannot be pickled is simply not cached
            data = None
        self.entries[name] = {
            "key": key,
            "pickled": data is not None,
            "pickle_sha256": digest.hexdigest() if data is not None else None,  # checked on lookup
            "outputs": {rel: sha256_file(self.out_dir / rel) for rel in result.outputs},
        }

    def forget(self, name: str) -> None:
        """Drop the entry of stage ``name`` (its result is no longer valid)."""
        self.entries.pop(name, None)

    def discard(self, name: str, also: tuple[str, ...] = ()) -> list[str]:
        """Forget the stage and delete the files it wrote (its entry's outputs and ``also``, relative paths)
        and its pickle; return the relative paths deleted."""
        rels = [*self.outputs(name), *also]
        self.forget(name)
        removed = remove_outputs(self.out_dir, rels)
        _remove(self._pickle(name))
        return removed

    def save(self) -> None:
        """Write the cache manifest."""
        write_json(self.out_dir / CACHE_DIR / MANIFEST, self.entries, durable=False)


def remove_outputs(out_dir: Path, rels: Iterable[str]) -> list[str]:
    """Delete the files ``rels`` (relative paths inside ``out_dir``; others are ignored); return those deleted."""
    return [rel for rel in dict.fromkeys(rels) if _inside(rel) and _remove(out_dir / rel)]


def _remove(path: Path) -> bool:
    """Delete a file (never a folder); True when there was one."""
    try:
        if path.is_symlink() or path.is_file():
            path.unlink()
            return True
    except FileNotFoundError:
        return False
    except OSError as err:
        raise output_error(err, path, "cannot remove a stale file") from err
    return False


class _HashingWriter:
    """A binary file that also feeds what is written to a hash (pickle streams into it)."""

    def __init__(self, fh: Any, digest: Any) -> None:
        self._fh, self._digest = fh, digest

    def write(self, data: bytes) -> int:
        self._digest.update(data)
        return int(self._fh.write(data))
