"""What a pipeline stage is: a name, a one-line description, its config slice, its typed inputs, and ``run``.

A stage's ``run(inputs, cfg, out_dir)`` receives its ``inputs``: a frozen dataclass whose fields are the
artifacts of the stages it ``needs`` (and, defaulting to None, its ``optional`` ones), named after them. It calls
one or two library functions, writes its result files atomically into ``out_dir`` and returns a
:class:`StageResult` with its typed summary (:mod:`imupipe.report.summaries`). Logging to rerun is the separate
``log(rec, artifact, cfg)`` so that a stage restored from the cache still appears in the run's recording.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from imupipe.config import Config
from imupipe.report.status import Summary


@dataclass(frozen=True)
class StageResult:
    """What a stage hands on.

    Attributes:
        artifact: The in-memory result the next stages read (pickled into the stage cache).
        summary: What it found, typed (its ``to_json()`` is the stage's entry in ``summary.json``).
        outputs: Files written, relative to the result folder.
    """

    artifact: Any
    summary: Summary
    outputs: tuple[str, ...] = ()


RunFn = Callable[[Any, Config, Path], StageResult]
LogFn = Callable[[Any, Any, Config], None]


@dataclass(frozen=True)
class NoInputs:
    """The inputs of a stage that reads no other stage's artifact."""


@dataclass(frozen=True)
class Stage:
    """One step of the pipeline.

    Attributes:
        name: Contract name (``ingest``, ``fusion``, ...), used by ``--stop-after``.
        description: One line for ``--help`` and the report.
        version: Bump when the stage's code changes its outputs or its artifact: part of the cache key.
        sections: Config sections the stage reads (its slice; part of the cache key).
        needs: Upstream stages whose artifacts ``run`` reads (the required fields of ``inputs``).
        inputs: The frozen dataclass ``run`` receives: one field per upstream stage, named after it (``optional``
            ones default to None), and the ``run_inputs`` fields.
        summary_type: The type of the summary ``run`` returns (a cache entry of another type is recomputed).
        run: The stage body.
        log: Optional rerun logging of the artifact.
        input_files: Files the stage reads from outside the result folder (hashed into the cache key).
        enabled: None when the config asks for the stage, else the reason it is disabled.
        optional: Upstream stages whose artifacts ``run`` reads when they ran (None in ``inputs`` when they
            were disabled, skipped or failed; the cache key says which).
        run_inputs: Fields of ``inputs`` the runner fills from the run itself (the report's ``records``: how
            every stage before it went); their cache key is every stage's.
    """

    name: str
    description: str
    version: int
    sections: tuple[str, ...]
    needs: tuple[str, ...]
    inputs: type
    summary_type: type[Summary]
    run: RunFn
    log: LogFn | None = None
    input_files: Callable[[Config], list[Path]] = lambda cfg: []
    enabled: Callable[[Config], str | None] = lambda cfg: None
    optional: tuple[str, ...] = ()
    run_inputs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        """Refuse a stage whose inputs dataclass does not match its ``needs``, ``run_inputs`` and ``optional``."""
        required, defaulted = input_fields(self.inputs)
        if set(required) != {*self.needs, *self.run_inputs} or set(defaulted) != set(self.optional):
            raise TypeError(
                f"stage {self.name}: {self.inputs.__name__} has fields {required} + optional {defaulted}, the"
                f" stage declares needs {self.needs} + {self.run_inputs}, optional {self.optional}"
            )

    def upstream(self, keys: dict[str, str]) -> dict[str, str]:
        """The upstream part of the cache key from the keys of the stages that ran (optional ones: or absent)."""
        out = {n: keys[n] for n in self.needs}
        out.update({n: keys.get(n, "absent") for n in self.optional})
        return out

    def make_inputs(self, artifacts: Mapping[str, Any], **extra: Any) -> Any:
        """``inputs`` from the artifacts of the stages that ran (every one of ``needs`` must be there; an
        ``optional`` one that did not run is None) and ``extra`` fields."""
        present = {n: artifacts[n] for n in (*self.needs, *self.optional) if n in artifacts}
        return self.inputs(**present, **extra)

    def accepts(self, result: StageResult) -> bool:
        """Whether a cached result has the summary type this stage returns (an older pickle is recomputed)."""
        return isinstance(result.summary, self.summary_type)


def input_fields(inputs: type) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The required and the defaulted field names of an inputs dataclass (its needs and its optional ones)."""
    fields = dataclasses.fields(inputs)
    required = tuple(f.name for f in fields if f.default is dataclasses.MISSING)
    return required, tuple(f.name for f in fields if f.default is not dataclasses.MISSING)


def sha256_file(path: str | Path) -> str:
    """The sha256 of a file's bytes (hex), read in 1 MiB blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


#: A file changed less than this long before it was hashed is hashed again each time [ns]: file times come from a
#: coarse clock (a few ms), so a rewrite of the same size in the same tick would keep the stamp (git's "racily
#: clean" entries).
_RACY_NS = 1_000_000_000

#: File identity (inode, size [bytes], mtime and ctime [ns]) -> its sha256, for the inputs this process hashed.
_INPUT_DIGESTS: dict[str, tuple[tuple[int, int, int, int], str]] = {}


def file_stamp(path: str | Path) -> tuple[int, int, int, int]:
    """What changes when a file is written, replaced or appended to: (inode, size [bytes], mtime [ns], ctime [ns]).
    no ordinary tool sets ctime back, so an unchanged stamp is unchanged content short of a disk fault."""
    st = os.stat(path)
    return st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns


def input_sha256(path: str | Path) -> str:
    """:func:`sha256_file` of an input file, hashed once per process while its :func:`file_stamp` stays the same.

    A run hashes its inputs for the expected cache keys, for each stage's key and for the provenance: an hour of
    four sensors is ~190 MB, ~0.15 s a pass. A file whose stamp changed is hashed again."""
    key = str(path)
    stamp = file_stamp(path)
    known = _INPUT_DIGESTS.get(key)
    if known is not None and known[0] == stamp:
        return known[1]
    digest = sha256_file(path)
    settled = time.time_ns() - max(stamp[2], stamp[3]) > _RACY_NS
    if settled and file_stamp(path) == stamp:  # not written while hashed: the digest is that stamp's content
        _INPUT_DIGESTS[key] = (stamp, digest)
    return digest


def input_changed(path: str | Path, digest: str) -> bool:
    """Whether an input file no longer has ``digest`` (gone, or other bytes): re-hashed only when its
    :func:`file_stamp` differs from the one it was hashed with (a touch that keeps the bytes is no change)."""
    try:
        return input_sha256(path) != digest
    except OSError:
        return True


def files_of(path: str | Path) -> list[Path]:
    """The files an input path stands for: itself, or the visible regular files of a folder (recursively)."""
    p = Path(path)
    if p.is_dir():
        return sorted(
            f for f in p.rglob("*") if f.is_file() and not any(s.startswith(".") for s in f.parts[-1:])
        )
    return [p] if p.is_file() else []
