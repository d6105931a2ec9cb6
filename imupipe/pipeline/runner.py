"""Run the stages in order: caching by content, rerun logging, timings, ``summary.json`` and provenance.

A stage that fails on bad input (an ImupipeError) reports ``failed`` and the stages that need it ``skipped``;
any other exception (an ImportError included) is a bug and ends the run with it (``imupipe`` exits 1 with the
traceback). ``stop_after`` ends the run after that stage; ``force`` ignores the cache. The result folder's
lock, stale files and ``manifest.json`` are :mod:`imupipe.pipeline.folder`'s.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from imupipe import __version__
from imupipe.config import Config, config_hash
from imupipe.errors import ConfigError, ImupipeError, InputFormatError, OutputError
from imupipe.io.atomic import ensure_dir, remove_leftovers, write_json
from imupipe.pipeline import STAGE_NAMES, Stage, stages
from imupipe.pipeline.base import input_changed, input_sha256
from imupipe.pipeline.cache import StageCache, remove_outputs, stage_key
from imupipe.pipeline.folder import (
    RRD,
    RUN_FILES,
    SUMMARY,
    folder_lock,
    mark_incomplete,
    read_manifest,
    remove_stale,
    write_manifest,
)
from imupipe.pipeline.provenance import write_provenance, write_resolved_config
from imupipe.report.status import StageReport, StageStatus, Summary


@dataclass(frozen=True)
class StageRecord:
    """How one stage went (:class:`~imupipe.report.status.StageStatus`), how long it took and what it wrote.

    Attributes:
        name, description: The stage's.
        status: ``ran``, ``cached``, ``failed`` (an ImupipeError: bad input or an impossible request, ``reason``
            holds its one line), ``skipped`` (an upstream stage gave nothing), ``not run`` (after
            ``--stop-after``) or ``disabled`` (by the config).
        seconds: Wall time [s] (0 unless it ran or came from the cache).
        reason: Why it failed, was skipped, disabled or not run.
        summary: Its typed summary (None unless it ran or came from the cache).
        outputs: Files written, relative to the result folder.
    """

    name: str
    description: str
    status: StageStatus
    seconds: float = 0.0
    reason: str = ""
    summary: Summary | None = None
    outputs: tuple[str, ...] = ()

    def report(self) -> StageReport:
        """The record as the report and ``summary.json`` read it."""
        return StageReport(self.name, self.description, self.status, self.reason, self.summary)


@dataclass(frozen=True)
class RunOutcome:
    """What a run did: its folder, each stage's record, and ``summary.json`` as written."""

    out_dir: Path
    records: tuple[StageRecord, ...]
    summary: dict[str, Any]

    @property
    def failed(self) -> list[StageRecord]:
        """The stages that failed (an ImupipeError), in order."""
        return [r for r in self.records if r.status is StageStatus.FAILED]

    def status(self, name: str) -> StageStatus:
        """How the stage ``name`` went."""
        return next(r.status for r in self.records if r.name == name)


def _check_dirs(cfg: Config, out_dir: Path) -> None:
    """Refuse a run without ``input.path`` or whose result folder cannot be used, before anything runs."""
    if not cfg.input.path:
        raise ConfigError(
            "config: key 'input.path' is required (a folder of exports, a list of files or an .mvnx)"
        )
    paths = cfg.input.path if isinstance(cfg.input.path, list) else [cfg.input.path]
    out = out_dir.resolve()
    for p in paths:
        if p and Path(p).is_dir() and out.is_relative_to(Path(p).resolve()):
            raise ConfigError(f"-o {out_dir}: the result folder must not be inside the input folder {p}")


def run_pipeline(
    cfg: Config,
    out_dir: str | Path,
    *,
    stop_after: str | None = None,
    force: bool = False,
    argv: Sequence[str] | None = None,
    echo: Callable[[str], None] | None = None,
) -> RunOutcome:
    """Run every stage (up to ``stop_after``) into ``out_dir``; return what happened.

    The folder is locked for the run, marked incomplete by the first write and complete by the last
    (``manifest.json``), and the outputs of stages whose inputs changed are removed before the first stage
    writes (:mod:`imupipe.pipeline.folder`). A stage that fails on bad input is recorded and the run goes on;
    an interrupt, or a file that cannot be written, ends the run at once (the folder then says it is
    incomplete, and a run with the same config finishes it).

    Raises:
        ConfigError: ``stop_after`` is no stage, ``input.path`` is missing or the folder is inside the input.
        OutputError: the folder or one of its files cannot be written, or another run holds the folder.
        KeyboardInterrupt: Ctrl-C or SIGTERM (nothing interrupted is cached).
    """
    if stop_after is not None and stop_after not in STAGE_NAMES:
        raise ConfigError(
            f"--stop-after: unknown stage {stop_after!r} (expected one of {', '.join(STAGE_NAMES)})"
        )
    out = Path(out_dir)
    _check_dirs(cfg, out)
    ensure_dir(out)
    with folder_lock(out):
        return _run_locked(cfg, out, stop_after, force, argv, echo or (lambda _msg: None))


@dataclass
class _Run:
    """What the stages of one run hand on: artifacts and keys of the stages that ran, records so far."""

    cfg: Config
    out: Path
    cache: StageCache
    dump: dict[str, Any]
    force: bool
    say: Callable[[str], None]
    rec: Any = None
    artifacts: dict[str, Any] = field(default_factory=dict)
    keys: dict[str, str] = field(default_factory=dict)
    records: list[StageRecord] = field(default_factory=list)
    input_sha: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def _run_locked(
    cfg: Config,
    out: Path,
    stop_after: str | None,
    force: bool,
    argv: Sequence[str] | None,
    say: Callable[[str], None],
) -> RunOutcome:
    """The run with the result folder's lock held: every stage in order, then summary.json and the manifest."""
    t_start = time.perf_counter()
    chash = config_hash(cfg)
    remove_leftovers(out)
    previous = read_manifest(out)
    if previous is not None and previous.get("complete") is False:
        say(f"  {out} is incomplete (an earlier run did not finish): finishing it")
    mark_incomplete(out, chash)
    cache = StageCache.open(out)
    expected = expected_keys(cfg)
    remove_stale(out, cache, expected, previous, chash)
    run = _Run(cfg, out, cache, cfg.model_dump(mode="json"), force, say, rec=_open_recording(cfg))
    _run_stages(run, stop_after)
    cache.save()
    records = run.records
    timings = {r.name: round(r.seconds, 4) for r in records if r.status.produced}
    if run.rec is not None:
        t0 = time.perf_counter()
        _save_recording(run, out / RRD)
        timings["viz"] = round(time.perf_counter() - t0, 4)
    timings["total"] = round(time.perf_counter() - t_start, 4)
    write_resolved_config(out, cfg)
    summary = _summary(cfg, records, timings, run.warnings)
    write_json(out / SUMMARY, summary)
    write_provenance(out, cfg, run.input_sha, timings, argv)
    write_manifest(
        out,
        config_hash=chash,
        stop_after=stop_after,
        stages={r.name: _manifest_entry(r, cache, expected) for r in records},
        files=[f for f in RUN_FILES if (out / f).is_file()],
    )
    return RunOutcome(out_dir=out, records=tuple(records), summary=summary)


def _run_stages(run: _Run, stop_after: str | None) -> None:
    """Every stage in order (those after ``stop_after``: not run)."""
    stopped = False
    plan_stages = stages()
    for i, stage in enumerate(plan_stages):
        _release(run.artifacts, plan_stages[i:])
        if stopped:
            run.records.append(
                StageRecord(
                    stage.name, stage.description, StageStatus.NOT_RUN, reason=f"--stop-after {stop_after}"
                )
            )
            continue
        stopped = stage.name == stop_after
        run.records.append(_run_stage(run, stage))


def _run_stage(run: _Run, stage: Stage) -> StageRecord:
    """One stage: skipped, from the cache, or run (and cached); its record."""
    name, cache, say = stage.name, run.cache, run.say
    absent = [n for n in stage.needs if n not in run.artifacts]
    off = stage.enabled(run.cfg)
    if off or absent:
        status = StageStatus.DISABLED if off else StageStatus.SKIPPED
        why = off or f"needs {', '.join(absent)}"
        say(f"  {name:<11} {status}: {why}")
        cache.discard(name)  # its files were written for another run
        return StageRecord(name, stage.description, status, reason=why)
    files = {str(p): input_sha256(p) for p in stage.input_files(run.cfg)}
    run.input_sha.update(files)
    key = _key(stage, run.dump, run.keys, files)
    t0 = time.perf_counter()
    result = None if run.force else cache.lookup(name, key)
    if result is not None and not stage.accepts(result):
        result = None  # a pickle of an older summary type: recompute
    status = StageStatus.CACHED if result is not None else StageStatus.RAN
    if result is None:
        extra = {"records": tuple(r.report() for r in run.records)} if "records" in stage.run_inputs else {}
        inputs = stage.make_inputs(run.artifacts, **extra)
        try:
            result = stage.run(inputs, run.cfg, run.out)
        except OutputError:  # the disk, not the data: no later stage could write either
            raise
        except ImupipeError as err:
            return _failed(run, stage, err)
        changed = _changed_input(files)
        if changed is not None:  # the stage read part of a file still being written: not a result
            remove_outputs(run.out, result.outputs)
            return _failed(
                run,
                stage,
                InputFormatError(
                    f"{changed}: changed while the {name} stage read it (is it still being written?);"
                    " run again once the file is complete"
                ),
            )
        cache.store(name, key, result)
        cache.save()
    seconds = time.perf_counter() - t0
    run.artifacts[name] = result.artifact
    run.keys[name] = key
    if run.rec is not None and stage.log is not None:
        try:
            stage.log(run.rec, result.artifact, run.cfg)
        except Exception as err:  # the recording is an aid: never lose a run's numbers over it
            run.warnings.append(f"rerun logging of {name} failed: {type(err).__name__}: {err}")
    say(f"  {name:<11} {status} in {seconds:.2f} s")
    return StageRecord(name, stage.description, status, seconds, "", result.summary, result.outputs)


def _failed(run: _Run, stage: Stage, err: ImupipeError) -> StageRecord:
    """Say that ``stage`` failed, drop its cache entry, record it ``FAILED`` with the error's line."""
    run.say(f"  {stage.name:<11} failed: {err}")
    run.cache.discard(stage.name)
    return StageRecord(stage.name, stage.description, StageStatus.FAILED, reason=str(err))


def _changed_input(files: dict[str, str]) -> str | None:
    """The first input file whose content is not the one hashed before the stage read it, or None."""
    for path, digest in files.items():
        if not Path(path).is_file() or input_changed(path, digest):
            return path
    return None


def _manifest_entry(r: StageRecord, cache: StageCache, expected: dict[str, str | None]) -> dict[str, Any]:
    """One stage's manifest entry: its status, its cache key and whether its files in the folder are kept."""
    key = cache.key(r.name)
    kept = r.status.produced or (r.status is StageStatus.NOT_RUN and key == expected.get(r.name))
    return {
        "status": r.status.value,
        "key": key if kept else None,
        "outputs": cache.outputs(r.name) if kept else {},
    }


def _key(stage: Stage, dump: dict[str, Any], keys: dict[str, str], files: dict[str, str]) -> str:
    """A stage's cache key from the keys of the stages before it (a stage that reads the run's records, the
    report: all of them)."""
    upstream = dict(keys) if stage.run_inputs else stage.upstream(keys)
    return stage_key(stage.name, stage.version, {s: dump[s] for s in stage.sections}, upstream, files)


def _release(artifacts: dict[str, Any], remaining: Sequence[Any]) -> None:
    """Drop the artifacts no remaining stage reads (an hour-long trial's streams and orientations are ~300 MB)."""
    wanted = {n for s in remaining for n in (*s.needs, *s.optional)}
    for name in [n for n in artifacts if n not in wanted]:
        del artifacts[name]


def stage_keys(cfg: Config) -> dict[str, str]:
    """Every stage's cache key, before anything runs: its config slice, version, the outside files it reads
    and the keys of the stages it needs (so a change propagates exactly to the stages downstream of it)."""
    dump = cfg.model_dump(mode="json")
    keys: dict[str, str] = {}
    for stage in stages():
        files = {str(p): input_sha256(p) for p in stage.input_files(cfg)}
        keys[stage.name] = _key(stage, dump, keys, files)
    return keys


def expected_keys(cfg: Config) -> dict[str, str | None]:
    """The key each stage will have when every stage that can run does; None for a stage that will not run
    (disabled, or it needs such a stage). A recorded output under another key is stale."""
    dump = cfg.model_dump(mode="json")
    keys: dict[str, str] = {}
    out: dict[str, str | None] = {}
    for stage in stages():
        if stage.enabled(cfg) or any(n not in keys for n in stage.needs):
            out[stage.name] = None
            continue
        files = {str(p): input_sha256(p) for p in stage.input_files(cfg)}
        keys[stage.name] = _key(stage, dump, keys, files)
        out[stage.name] = keys[stage.name]
    return out


def _summary(
    cfg: Config, records: list[StageRecord], timings: dict[str, float], warnings: list[str]
) -> dict[str, Any]:
    """``summary.json``: every stage's typed summary as JSON, the outputs, the failures, timings, warnings."""
    return {
        "imupipe_version": __version__,
        "config_hash": config_hash(cfg),
        "stages": {r.name: r.report().to_json() for r in records},
        "stage_order": [r.name for r in records],
        "outputs": sorted({o for r in records for o in r.outputs}),
        "cached": [r.name for r in records if r.status is StageStatus.CACHED],
        # kept for scripts that read it: a stage whose library is missing is an internal error, never a status
        "missing": [],
        "failed": {r.name: r.reason for r in records if r.status is StageStatus.FAILED},
        "timings_s": timings,
        # the run's own warnings, then each stage's (ingest: file/frame disagreements; fusion: data quality)
        "warnings": warnings
        + [f"{r.name}: {w}" for r in records if r.summary is not None for w in r.summary.warnings],
    }


def _open_recording(cfg: Config) -> Any:
    """The rerun recording stream of ``[viz]`` (None when visualisation is off)."""
    if not cfg.viz.enabled:
        return None
    from imupipe.viz.recording import new_recording

    return new_recording(config_hash(cfg)[:16])


def _save_recording(run: _Run, path: Path) -> None:
    """Save the recording; when rerun cannot encode it in time, say so in the warnings and keep the numbers."""
    from imupipe.viz.recording import RecordingTimeout, save_recording

    try:
        save_recording(run.rec, path)
    except RecordingTimeout as err:
        run.warnings.append(str(err))
        remove_outputs(run.out, [path.name])
