"""Independent pieces of one read (one file, one sensor's columns) run in a few threads, results in order.

``pandas.read_csv`` parses a large file in threads of its own; the work around it (Arrow's parse of each MT Manager
export, a sensor's unit conversion, checks and placement on the common time base) is numpy and Arrow calls that
release the GIL, so a few threads shorten it on idle CPUs as they shorten pandas' parse. Each piece is computed
alone, exactly as in one thread: the results, and the error raised (that of the first failing piece in the order
given), do not depend on the thread count.
"""

from __future__ import annotations

import ctypes
import functools
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import pandas as pd

__all__ = ["LARGE_READ_BYTES", "MAX_WORKERS", "beside", "map_ordered", "release_free_memory", "worker_count"]

T = TypeVar("T")
R = TypeVar("R")
A = TypeVar("A")
B = TypeVar("B")

#: Most threads a read runs its pieces in (pandas' parallel reader stops at 6).
MAX_WORKERS = 4

#: A read larger than this [bytes] is a large one (about 15 minutes of four 9-axis sensors at 100 Hz): its pieces
#: still run in threads, and the free memory of the threads' malloc arenas goes back to the system when they end
#: (:func:`release_free_memory`). glibc gives each thread an arena of its own that keeps its freed buffers: a
#: 60-minute 4-sensor recording (187 MB of exports) read in threads without the release raised the process's peak
#: up to the fusion stage from 915 to 1245 MB, so large reads ran in one thread (ingest 1.0-1.3 s). With the release
#: the threaded read of that recording takes 0.54-0.67 s and the run's peak is that of the one-thread read
#: (1.33-1.35 GB, 2 cores).
LARGE_READ_BYTES = 64 * 2**20


def worker_count(n_tasks: int) -> int:
    """Threads for ``n_tasks`` pieces: pandas' ``mode.max_threads`` option when it is set (one knob for pandas'
    parse and the work around it: ``pandas.set_option("mode.max_threads", 1)`` reads in one thread), else the CPUs
    this process may use (its affinity), at most :data:`MAX_WORKERS`; never more than ``n_tasks``, at least 1."""
    chosen = pd.get_option("mode.max_threads")
    if chosen is not None:
        return max(1, min(n_tasks, int(chosen)))
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        cpus = os.cpu_count() or 1
    return max(1, min(n_tasks, cpus, MAX_WORKERS))


def map_ordered(
    fn: Callable[[T], R], items: Sequence[T], *, workers: int | None = None, n_bytes: int = 0
) -> list[R]:
    """``[fn(x) for x in items]`` computed in ``workers`` threads (None: :func:`worker_count`), in order; after the
    threads of a read larger than :data:`LARGE_READ_BYTES` (``n_bytes``: the data the pieces read or place
    [bytes]; 0: unknown, small), their arenas' free memory is released (:func:`release_free_memory`).

    Raises:
        Exception: Whatever ``fn`` raises for the first failing item in the order of ``items`` (the items not
            started by then are not computed).
    """
    n = worker_count(len(items)) if workers is None else max(1, min(workers, len(items)))
    if n <= 1:
        return [fn(x) for x in items]
    try:
        with ThreadPoolExecutor(max_workers=n, thread_name_prefix="imupipe-read") as pool:
            futures = [pool.submit(fn, x) for x in items]
            try:
                return [f.result() for f in futures]
            finally:
                for f in futures:
                    f.cancel()
    finally:
        if n_bytes > LARGE_READ_BYTES:
            release_free_memory()


def release_free_memory() -> bool:
    """Give the free memory of every malloc arena back to the system (glibc's ``malloc_trim(0)``, a few ms);
    False where there is no glibc (nothing to do: other allocators return memory themselves or not at all)."""
    trim = _malloc_trim()
    if trim is None:
        return False
    trim(0)
    return True


@functools.cache
def _malloc_trim() -> Callable[[int], int] | None:
    try:
        return ctypes.CDLL(None).malloc_trim  # type: ignore[no-any-return]
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        return None


def beside(background: Callable[[], A], foreground: Callable[[], B]) -> tuple[B, A]:
    """``(foreground(), background())``, the two computed at once (``background`` in a thread) when
    :func:`worker_count` allows two threads; one after the other otherwise.

    Raises:
        Exception: What ``foreground`` raises (after ``background`` has finished), else what ``background`` raises.
    """
    if worker_count(2) < 2:
        return foreground(), background()
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="imupipe-read") as pool:
        future = pool.submit(background)
        result = foreground()
        return result, future.result()
