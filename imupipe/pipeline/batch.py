"""``imupipe batch``: one task per recording, local processes (default) or a Dask distributed cluster.

Each task runs the whole pipeline into its own result folder (results on the shared filesystem) and returns a
small summary; ``batch_summary.json`` collects them in the order of the configs, so the numbers and the file do
not depend on ``-j`` or on the order in which tasks finish. ``-j 1`` runs in this process; ``-j N`` forks its
workers from a ``forkserver`` that imported the libraries once (see :func:`_worker_context`); the task function
is importable on every worker (``imupipe`` installed there, also for Dask).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from imupipe.errors import ConfigError, ImupipeError
from imupipe.io.atomic import write_json
from imupipe.threads import THREAD_VARIABLES, one_thread_unless_set

BATCH_SUMMARY = "batch_summary.json"
#: Headline numbers copied from each run's summary into the batch summary.
_KEEP = ("ingest", "fusion", "angles", "motion", "vhc", "control", "simulation", "interaction")


def run_names(configs: Sequence[Path]) -> list[str]:
    """Result-folder name of each config: its stem, or ``<parent>_<stem>`` when stems collide."""
    stems = [c.stem for c in configs]
    names = [
        s if stems.count(s) == 1 else f"{c.parent.name}_{s}" for c, s in zip(configs, stems, strict=True)
    ]
    seen: dict[str, int] = {}
    out = []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}_{seen[n]}")
    return out


def run_one(
    config: str,
    out_dir: str,
    overrides: Sequence[str] = (),
    force: bool = False,
    stop_after: str | None = None,
) -> dict[str, Any]:
    """One recording: load, run, return a small summary (never raises an ImupipeError: it is reported)."""
    from imupipe.config import load_config
    from imupipe.pipeline.runner import run_pipeline

    t0 = time.perf_counter()
    try:
        cfg = load_config(config, overrides)
        outcome = run_pipeline(
            cfg, out_dir, force=force, stop_after=stop_after, argv=["imupipe", "batch", config]
        )
    except ImupipeError as err:
        return {"status": "failed", "error": str(err), "seconds": round(time.perf_counter() - t0, 3)}
    except Exception as err:  # a bug in one run must not lose the others: recorded as an internal error
        reason = f"internal error: {type(err).__name__}: {' '.join(str(err).split())}"
        return {"status": "failed", "error": reason, "seconds": round(time.perf_counter() - t0, 3)}
    stages = outcome.summary["stages"]
    failed = outcome.failed
    return {
        "status": "failed" if failed else "ok",
        "error": f"stage {failed[0].name} failed: {failed[0].reason}" if failed else None,
        "seconds": round(time.perf_counter() - t0, 3),
        "peak_rss_mb": _peak_rss_mb(),
        "config_hash": outcome.summary["config_hash"],
        "missing": outcome.summary["missing"],
        "stages": {
            n: {"status": stages[n]["status"], **dict(stages[n].get("headline", {}))}
            for n in _KEEP
            if n in stages
        },
    }


def _peak_rss_mb() -> float | None:
    """Peak resident memory of this process so far [MiB] (pages shared with the forkserver counted in full)."""
    try:
        import resource
    except ImportError:  # not on Windows
        return None
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux, bytes on macOS
    return round(kib / (1024 * 1024 if sys.platform == "darwin" else 1024), 1)


def _progress(total: int) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc="batch", unit="run", leave=False)


def _local(
    tasks: list[tuple[str, str]],
    jobs: int,
    opts: tuple[list[str], bool, str | None],
    done: Callable[[int, dict[str, Any]], None],
    ctx: Any = None,
) -> None:
    """``-j 1`` (or a single task): in this process. ``-j N``: N workers forked from the preloaded forkserver."""
    if jobs == 1 or len(tasks) < 2:
        for i, (cfg, out) in enumerate(tasks):
            done(i, run_one(cfg, out, *opts))
        return
    ctx = ctx or _worker_context()
    # the initializer also serves under spawn, where the worker imports the libraries after it runs
    with ProcessPoolExecutor(min(jobs, len(tasks)), ctx, initializer=one_thread_unless_set) as pool:
        futures: dict[Future[dict[str, Any]], int] = {
            pool.submit(run_one, cfg, out, *opts): i for i, (cfg, out) in enumerate(tasks)
        }
        for fut in as_completed(futures):
            done(futures[fut], fut.result())


PRELOAD_MODULE = "imupipe.pipeline._batch_preload"


def _worker_context() -> Any:
    """``forkserver`` (POSIX): workers are forked from a server that imported the libraries once; else ``spawn``.

    The server is started here, with one thread per library in its environment (read when the libraries load,
    so it must be set before the server imports them; a value the user set is kept); the parent's environment is
    left as it was. The server only imports, and starts no Python or runtime thread (see
    :mod:`imupipe.pipeline._batch_preload`), so forking it is safe, unlike forking this process (tqdm's monitor,
    pyarrow's pool, rerun's runtime may run here). The server is per process and lives until it exits: a second
    batch in the same process forks at once; a server another caller started first is used as it is (its
    workers then import what they need themselves).
    """
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")  # workers then import the libraries themselves
    ctx = multiprocessing.get_context("forkserver")
    from multiprocessing import forkserver

    saved = {v: os.environ.get(v) for v in THREAD_VARIABLES}
    try:
        one_thread_unless_set()
        ctx.set_forkserver_preload([PRELOAD_MODULE])
        forkserver.ensure_running()  # a no-op when this process already started one
    finally:
        for v, old in saved.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old
    return ctx


def _dask(
    tasks: list[tuple[str, str]],
    scheduler: str,
    opts: tuple[list[str], bool, str | None],
    done: Callable[[int, dict[str, Any]], None],
) -> None:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError as err:
        raise ConfigError(
            "--scheduler: dask[distributed] is not installed (pip install 'imupipe[dask]')"
        ) from err
    cluster = (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True) if scheduler == "local" else None
    )
    try:
        client = Client(cluster if cluster is not None else scheduler, timeout="10s")
    except OSError as err:
        raise ConfigError(f"--scheduler {scheduler}: cannot connect ({err})") from err
    try:
        futures = [client.submit(run_one, cfg, out, *opts, pure=False) for cfg, out in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in dask_completed(futures):
            done(index[fut.key], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_batch(
    configs: Sequence[Path],
    out_dir: Path,
    *,
    jobs: int = 1,
    scheduler: str | None = None,
    continue_on_error: bool = False,
    overrides: Sequence[str] = (),
    force: bool = False,
    stop_after: str | None = None,
    argv: Sequence[str] | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run every config into ``out_dir/<name>/``; write ``batch_summary.json`` and ``batch_report.md``.

    Without ``continue_on_error`` the first failure stops the batch (exit 2 with its reason) after the runs
    already submitted finish; with it, failures are recorded with their one-line reason.
    """
    if jobs < 1:
        raise ConfigError(f"-j {jobs}: expected a positive number of processes")
    for c in configs:
        if not Path(c).is_file():
            raise ConfigError(f"{c}: no such config file")
    names = run_names([Path(c) for c in configs])
    tasks = [
        (str(Path(c).resolve()), str((out_dir / n).resolve())) for c, n in zip(configs, names, strict=True)
    ]
    results: list[dict[str, Any] | None] = [None] * len(tasks)
    t0 = time.perf_counter()
    # Start the forkserver first: it imports the libraries (~2 s) while this process sets up the rest.
    ctx = _worker_context() if not scheduler and jobs > 1 and len(tasks) > 1 else None
    bar = _progress(len(tasks)) if progress else None

    def done(i: int, res: dict[str, Any]) -> None:
        results[i] = res
        if bar is not None:
            bar.update(1)

    try:
        opts = (list(overrides), force, stop_after)
        if scheduler:
            _dask(tasks, scheduler, opts, done)
        else:
            _local(tasks, jobs, opts, done, ctx)
    finally:
        if bar is not None:
            bar.close()
    runs = [
        {"name": n, "config": cfg, "out_dir": out, **(r or {"status": "failed", "error": "not run"})}
        for n, (cfg, out), r in zip(names, tasks, results, strict=True)
    ]
    summary = {
        "runs": runs,
        "jobs": jobs,
        "scheduler": scheduler,
        "wall_time_s": round(time.perf_counter() - t0, 3),
        "argv": list(argv or []),
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / BATCH_SUMMARY, summary)
    from imupipe.report.batch import write_batch_report

    write_batch_report(out_dir, summary)
    failed = [r for r in runs if r["status"] != "ok"]
    if failed and not continue_on_error:
        raise ImupipeError(f"batch: run {failed[0]['name']} failed: {failed[0]['error']}")
    return summary
