"""``imupipe batch``: one task per recording, local processes (default) or a Dask distributed cluster.

Each task runs the whole pipeline into its own result folder (results on the shared filesystem) and returns a
small summary; ``batch_summary.json`` collects them in the order of the configs, so the numbers and the file do
not depend on ``-j`` or on the order in which tasks finish. ``-j 1`` runs in this process; ``-j N`` forks its
workers from a ``forkserver`` that imported the libraries once (see :func:`_worker_context`); the task function
is importable on every worker (``imupipe`` installed there, also for Dask).
"""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from imupipe.errors import ConfigError, ImupipeError
from imupipe.interrupts import terminate_as_interrupt
from imupipe.io.atomic import ensure_dir, output_error, write_json
from imupipe.pipeline.batch_schedule import INTERRUPTED, NOT_RUN, Done, schedule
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
    except OSError as err:  # a config that cannot be read (permissions, a folder...)
        reason = str(output_error(err, err.filename or config, "cannot read"))
        return {"status": "failed", "error": reason, "seconds": round(time.perf_counter() - t0, 3)}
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


Opts = tuple[list[str], bool, str | None]


def _in_process(task: tuple[str, str], opts: Opts) -> Future[dict[str, Any]]:
    fut: Future[dict[str, Any]] = Future()
    fut.set_result(run_one(task[0], task[1], *opts))  # an interrupt propagates: recorded, then raised
    return fut


def _local(
    tasks: list[tuple[str, str]],
    jobs: int,
    opts: Opts,
    done: Done,
    stop_on_failure: bool,
    started: list[bool],
    ctx: Any = None,
) -> None:
    """``-j 1`` (or a single task): in this process. ``-j N``: N workers forked from the preloaded forkserver."""
    if jobs == 1 or len(tasks) < 2:
        in_process = lambda i: _in_process(tasks[i], opts)  # noqa: E731
        schedule(len(tasks), 1, in_process, lambda fs: fs, done, stop_on_failure, started)
        return
    ctx = ctx or _worker_context()
    # the initializer also serves under spawn, where the worker imports the libraries after it runs
    pool = ProcessPoolExecutor(min(jobs, len(tasks)), ctx, initializer=_worker_init)
    try:
        schedule(
            len(tasks),
            min(jobs, len(tasks)),
            lambda i: pool.submit(_run_in_worker, tasks[i][0], tasks[i][1], *opts),
            lambda fs: wait(fs, return_when=FIRST_COMPLETED).done,
            done,
            stop_on_failure,
            started,
        )
    except BaseException:  # an interrupt: the runs in flight stop too (each leaves its folder incomplete)
        workers = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in workers:
            proc.join(timeout=3.0)  # a terminal's Ctrl-C reached them too: done by now
            if proc.is_alive():  # only this process was signalled: pass it on
                os.kill(proc.pid, signal.SIGINT)
        for proc in workers:
            proc.join(timeout=60.0)
        raise
    pool.shutdown(wait=True)


def _worker_init() -> None:
    """A pool worker: one thread per library; Ctrl-C and SIGTERM ignored while it waits for a run (an idle
    worker would die with a traceback), turned on by :func:`_run_in_worker` while it runs one."""
    one_thread_unless_set()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _run_in_worker(
    config: str, out_dir: str, overrides: Sequence[str], force: bool, stop_after: str | None
) -> dict[str, Any]:
    """:func:`run_one` in a pool worker, interruptible while it runs (the interrupt comes back as the future's
    exception: the run is recorded ``interrupted``, its folder says it is incomplete)."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with terminate_as_interrupt():
            return run_one(config, out_dir, overrides, force, stop_after)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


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
    opts: Opts,
    done: Done,
    stop_on_failure: bool,
    started: list[bool],
) -> None:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import wait as dask_wait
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
        width = max(1, sum(client.nthreads().values()))
        schedule(
            len(tasks),
            width,
            lambda i: client.submit(run_one, tasks[i][0], tasks[i][1], *opts, pure=False),
            lambda fs: dask_wait(fs, return_when="FIRST_COMPLETED").done,
            done,
            stop_on_failure,
            started,
        )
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
    progress: bool | None = None,
) -> dict[str, Any]:
    """Run every config into ``out_dir/<name>/``; write ``batch_summary.json`` and ``batch_report.md``.

    Each run's status is ``ok``, ``failed`` (its one-line ``error``: a missing or invalid config included),
    ``not run`` or ``interrupted``. Without ``continue_on_error`` the first failure starts no new run (those in
    flight finish and are recorded) and the batch then raises; with it every run is attempted. The summary is
    written in every case, an interrupt included (which is then raised again).

    Args:
        configs: The TOML configs, one run each (named after the file's stem).
        out_dir: The batch folder: one result folder per run, the summary and the report.
        jobs: Runs in flight at once (processes; >= 1).
        scheduler: A Dask scheduler address, or ``"local"`` for a local Dask cluster; None: local processes.
        continue_on_error: Attempt every run even after a failure.
        overrides: ``key=value`` overrides applied to every config (``--set``).
        force: Rerun every stage (ignore the stage cache).
        stop_after: The last stage of every run; None: all of them.
        argv: The command line, recorded in batch_summary.json (`argv`); None: an empty list.
        progress: A progress bar on stderr; None: only when stderr is a terminal.

    Raises:
        ImupipeError: a run failed and not ``continue_on_error`` (the summary is written first).
        OutputError: ``out_dir`` cannot be created or written.
    """
    if jobs < 1:
        raise ConfigError(f"-j {jobs}: expected a positive number of processes")
    ensure_dir(out_dir)
    names = run_names([Path(c) for c in configs])
    tasks = [
        (str(Path(c).resolve()), str((out_dir / n).resolve())) for c, n in zip(configs, names, strict=True)
    ]
    results: list[dict[str, Any] | None] = [None] * len(tasks)
    t0 = time.perf_counter()
    # Start the forkserver first: it imports the libraries (~2 s) while this process sets up the rest.
    ctx = _worker_context() if not scheduler and jobs > 1 and len(tasks) > 1 else None
    show = sys.stderr.isatty() if progress is None else progress
    bar = _progress(len(tasks)) if show else None

    def done(i: int, res: dict[str, Any]) -> None:
        results[i] = res
        if bar is not None:
            bar.update(1)

    opts = (list(overrides), force, stop_after)
    started = [False] * len(tasks)
    try:
        if scheduler:
            _dask(tasks, scheduler, opts, done, not continue_on_error, started)
        else:
            _local(tasks, jobs, opts, done, not continue_on_error, started, ctx)
    finally:  # an interrupt included: the runs it stopped are "interrupted", those it kept from starting "not run"
        if bar is not None:
            bar.close()
        summary = _write_summary(out_dir, names, tasks, results, started, jobs, scheduler, argv, t0)
    failed = [r for r in summary["runs"] if r["status"] != "ok"]
    if failed and not continue_on_error:
        first = next(r for r in failed if r["status"] == "failed")
        left = sum(1 for r in failed if r["status"] == NOT_RUN)
        more = f" ({left} run(s) not started: --continue-on-error attempts every run)" if left else ""
        raise ImupipeError(f"batch: run {first['name']} failed: {first['error']}{more}")
    return summary


def _write_summary(
    out_dir: Path,
    names: list[str],
    tasks: list[tuple[str, str]],
    results: list[dict[str, Any] | None],
    started: list[bool],
    jobs: int,
    scheduler: str | None,
    argv: Sequence[str] | None,
    t0: float,
) -> dict[str, Any]:
    stopped = {"status": INTERRUPTED, "error": "interrupted before it finished"}
    never = {"status": NOT_RUN, "error": "not started: the batch stopped at a failure or an interrupt"}
    runs = [
        {"name": n, "config": cfg, "out_dir": out, **(r or (stopped if s else never))}
        for n, (cfg, out), r, s in zip(names, tasks, results, started, strict=True)
    ]
    summary = {
        "runs": runs,
        "jobs": jobs,
        "scheduler": scheduler,
        "wall_time_s": round(time.perf_counter() - t0, 3),
        "argv": list(argv or []),
    }
    write_json(out_dir / BATCH_SUMMARY, summary)
    from imupipe.report.batch import write_batch_report

    write_batch_report(out_dir, summary)
    return summary
