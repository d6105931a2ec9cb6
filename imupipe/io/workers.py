"""Independent pieces of one read (one file, one sensor's columns) run in a few threads, results in order.

``pandas.read_csv`` parses a large file in threads of its own; the work around it (Arrow's parse of each MT Manager
export, a sensor's unit conversion, checks and placement on the common time base) is numpy and Arrow calls that
release the GIL, so a few threads shorten it on idle CPUs as they shorten pandas' parse. Each piece is computed
alone, exactly as in one thread: the results, and the error raised (that of the first failing piece in the order
given), do not depend on the thread count.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import pandas as pd

__all__ = ["MAX_WORKERS", "THREADED_MAX_BYTES", "beside", "map_ordered", "worker_count"]

T = TypeVar("T")
R = TypeVar("R")
A = TypeVar("A")
B = TypeVar("B")

#: Most threads a read runs its pieces in (pandas' parallel reader stops at 6).
MAX_WORKERS = 4

#: Largest read [bytes] whose pieces run in threads; a larger one runs them in order. Each thread allocates
#: its buffers in a malloc arena of its own that keeps them after the read: on a 60-minute 4-sensor recording
#: (187 MB of exports) the threaded read raised the process's peak up to the fusion stage from 915 to 1245 MB
#: and slowed the next stage (fusion 2.7 -> 4.3 s), for a read of 1-2 s in a run of 26 s. Below this size
#: (about 15 minutes of four 9-axis sensors at 100 Hz) the threads shorten the read and the arenas stay small.
THREADED_MAX_BYTES = 64 * 2**20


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
    """``[fn(x) for x in items]`` computed in ``workers`` threads (None: :func:`worker_count`); in order, in this
    thread, when the read is larger than :data:`THREADED_MAX_BYTES` (``n_bytes``: the data the pieces read or
    place [bytes]; 0: unknown, small).

    Raises:
        Exception: Whatever ``fn`` raises for the first failing item in the order of ``items`` (the items not
            started by then are not computed).
    """
    n = worker_count(len(items)) if workers is None else max(1, min(workers, len(items)))
    if n <= 1 or n_bytes > THREADED_MAX_BYTES:
        return [fn(x) for x in items]
    with ThreadPoolExecutor(max_workers=n, thread_name_prefix="imupipe-read") as pool:
        futures = [pool.submit(fn, x) for x in items]
        try:
            return [f.result() for f in futures]
        finally:
            for f in futures:
                f.cancel()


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
