"""The faster ingestion paths give what the plain ones give: exports read in threads (the same records, in order,
and the error of the first failing file), the delimiter proof counted in slices (the count of ``bytes.count``), and
a mapped table or Motion-BIDS file (the same values as one read into memory)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imupipe.errors import XsensFormatError
from imupipe.io import workers, xsens_block, xsens_text
from imupipe.io.workers import map_ordered, worker_count
from imupipe.io.xsens_block import count_byte
from imupipe.io.xsens_text import read_export, read_exports

DEMO = Path(__file__).resolve().parents[2] / "datasets" / "demo"


SIGNALS = ("acc_in_sensor_mps2", "gyr_in_sensor_rad_s", "mag_in_sensor_au", "global_from_sensor_quat_wxyz")


def _same_signals(a: object, b: object) -> None:
    """Two records (or synchronised sensors) hold the same signals, bit for bit."""
    for name in SIGNALS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def _demo_files(tmp_path: Path) -> list[Path]:
    files = []
    for f in sorted(DEMO.glob("synth_*.txt")):
        files.append(tmp_path / f.name)
        shutil.copy(f, files[-1])
    assert len(files) >= 3
    return files


def test_exports_read_in_threads_equal_the_ones_read_alone(tmp_path, monkeypatch):
    files = _demo_files(tmp_path)
    monkeypatch.setattr(workers, "worker_count", lambda n: min(n, 3))  # threads even on one CPU
    threaded = read_exports(files)
    assert [r.path for r in threaded] == [str(f) for f in files]
    for rec, f in zip(threaded, files, strict=True):
        alone = read_export(f)
        assert rec.device_id == alone.device_id
        np.testing.assert_array_equal(rec.counter, alone.counter)
        _same_signals(rec, alone)


def test_threaded_read_raises_the_first_failing_file_in_order(tmp_path, monkeypatch):
    files = _demo_files(tmp_path)
    monkeypatch.setattr(workers, "worker_count", lambda n: min(n, 3))
    for f in files[1:]:  # every file but the first broken: the message names the second one
        text = f.read_bytes().splitlines(keepends=True)
        f.write_bytes(b"".join(text[:-3]) + b"12\tx\n" + b"".join(text[-2:]))
    with pytest.raises(XsensFormatError) as info:
        read_exports(files)
    assert str(info.value).startswith(f"{files[1]}: line ")


def test_worker_count_is_bounded_by_tasks_cpus_and_the_cap():
    assert worker_count(0) == 1 and worker_count(1) == 1
    assert worker_count(100) == min(len(os.sched_getaffinity(0)), workers.MAX_WORKERS)
    assert worker_count(2) <= 2
    with pd.option_context("mode.max_threads", 1):  # pandas' knob sets both
        assert worker_count(100) == 1
    with pd.option_context("mode.max_threads", 3):
        assert worker_count(100) == 3 and worker_count(2) == 2


def test_map_ordered_keeps_the_order_and_raises_the_first_failure_in_order():
    import threading
    import time

    seen: set[str] = set()

    def slow_square(x: int) -> int:
        seen.add(threading.current_thread().name)
        time.sleep(0.002 * (5 - x % 5))  # later items finish first
        if x in (3, 6):
            raise ValueError(f"item {x}")
        return x * x

    assert map_ordered(slow_square, [0, 1, 2], workers=3) == [0, 1, 4]
    assert len(seen) > 1  # really in threads
    with pytest.raises(ValueError, match="item 3"):
        map_ordered(slow_square, list(range(8)), workers=3)
    assert map_ordered(slow_square, [], workers=3) == []


def test_a_large_read_runs_in_threads_and_gives_the_arenas_free_memory_back(monkeypatch):
    """Above LARGE_READ_BYTES the pieces still run in threads, and the arenas' free memory is released once they
    end (also when a piece fails); at or below it nothing is released; the results are the same either way."""
    import threading

    from imupipe.io import workers

    released: list[str] = []
    monkeypatch.setattr(workers, "release_free_memory", lambda: released.append("trim") or True)

    def name_and_square(x: int) -> tuple[str, int]:
        return threading.current_thread().name, x * x

    big = map_ordered(name_and_square, list(range(6)), workers=3, n_bytes=workers.LARGE_READ_BYTES + 1)
    assert all(n.startswith("imupipe-read") for n, _ in big) and released == ["trim"]
    small = map_ordered(name_and_square, list(range(6)), workers=3, n_bytes=workers.LARGE_READ_BYTES)
    assert all(n.startswith("imupipe-read") for n, _ in small) and released == ["trim"]
    assert [v for _, v in big] == [v for _, v in small] == [x * x for x in range(6)]

    def fails(x: int) -> int:
        raise ValueError(f"item {x}")

    with pytest.raises(ValueError, match="item 0"):
        map_ordered(fails, [0, 1], workers=2, n_bytes=workers.LARGE_READ_BYTES + 1)
    assert released == ["trim", "trim"]


def test_the_release_returns_memory_to_the_system():
    """glibc's malloc_trim: freed blocks of a thread's arena no longer count in the process's resident memory."""
    import threading

    from imupipe.io.workers import release_free_memory

    def rss_kb() -> int:
        with open("/proc/self/status") as fh:
            return next(int(line.split()[1]) for line in fh if line.startswith("VmRSS:"))

    kept: list[bytearray] = []

    def churn() -> None:
        # blocks below any mmap threshold (they live in this thread's arena), touched, then freed but the last:
        # it holds the arena's top, so free() alone gives nothing back
        blocks = [bytearray(b"x" * 60_000) for _ in range(1000)]
        kept.append(blocks[-1])
        del blocks

    worker = threading.Thread(target=churn)
    worker.start()
    worker.join()
    before = rss_kb()
    assert release_free_memory()
    assert rss_kb() < before - 20_000  # of the ~60 MB freed, most goes back
    assert len(kept[0]) == 60_000


@settings(max_examples=60, deadline=None)
@given(
    data=st.binary(max_size=3000),
    start=st.integers(0, 3000),
    length=st.integers(0, 3000),
    byte=st.sampled_from([9, 44, 59, 32, 0, 255]),
    slice_bytes=st.sampled_from([1, 7, 64, 1 << 18]),
)
def test_count_byte_equals_bytes_count(data, start, length, byte, slice_bytes):
    start = min(start, len(data))
    end = min(start + length, len(data))
    old = xsens_block._COUNT_SLICE_BYTES
    xsens_block._COUNT_SLICE_BYTES = slice_bytes
    try:
        assert count_byte(data, start, end, byte) == data[start:end].count(bytes([byte]))
    finally:
        xsens_block._COUNT_SLICE_BYTES = old


@pytest.mark.parametrize("kind", ["table", "bids"])
def test_a_mapped_file_reads_as_the_same_file_in_memory(tmp_path, monkeypatch, kind):
    """The readers map a plain file; read into memory instead (as a ``.gz`` is), the records are the same, masked
    rows and warnings included (one impossible value and a cut last line make sure both are exercised)."""
    from format_fixtures import vendor_layout, vendor_table

    from imupipe.io import bids_read, table
    from imupipe.io.bids_write import raw_channels, write_motion_bids
    from imupipe.io.table import read_table
    from imupipe.io.trial import read_trial

    trial = read_trial(sorted(DEMO.glob("synth_*.txt")))
    if kind == "table":
        path = vendor_table(trial, tmp_path / "t.csv", rows=400)
        layout = vendor_layout(trial)
        module, read = table, lambda: read_table(path, layout)
    else:
        path = write_motion_bids(tmp_path, trial.time_s, raw_channels(trial), trial.rate_hz)
        module, read = bids_read, lambda: bids_read.read_bids_records(path)
    lines = path.read_bytes().splitlines(keepends=True)
    sep = b";" if kind == "table" else b"\t"
    fields = lines[100].split(sep)
    fields[5] = b"1e300"  # an impossible value: masked, with a warning naming the line
    lines[100] = sep.join(fields)
    text = b"".join(lines).rstrip(b"\n")
    last = text.rfind(b"\n") + 1
    path.write_bytes(text[: last + (len(text) - last) // 2])  # the last line cut half-way
    mapped = read()
    assert any("cut" in w for r in mapped for w in r.warnings)
    assert any(r.masked_rows.size for r in mapped)
    monkeypatch.setattr(module, "map_or_read_file", xsens_text.read_file_bytes)
    in_memory = read()
    assert len(mapped) == len(in_memory)
    for a, b in zip(mapped, in_memory, strict=True):
        assert a.device_id == b.device_id and a.warnings == b.warnings
        np.testing.assert_array_equal(a.counter, b.counter)
        np.testing.assert_array_equal(a.masked_rows, b.masked_rows)
        _same_signals(a, b)


@pytest.mark.parametrize("kind", ["table", "bids", "xsens"])
def test_a_trial_read_in_threads_equals_the_one_read_in_one_thread(tmp_path, monkeypatch, kind):
    """Sensors (and files) in threads or in one: the same synchronised trial, bit for bit."""
    from format_fixtures import vendor_layout, vendor_table

    from imupipe.io.bids_write import raw_channels, write_motion_bids
    from imupipe.io.recording import read_recording
    from imupipe.io.trial import read_trial

    files = _demo_files(tmp_path)
    trial = read_trial(files)
    if kind == "table":
        path, layout = vendor_table(trial, tmp_path / "t.csv"), vendor_layout(trial)
    elif kind == "bids":
        path, layout = (
            write_motion_bids(tmp_path / "bids", trial.time_s, raw_channels(trial), trial.rate_hz),
            None,
        )
    else:
        path, layout = tmp_path, None
    with pd.option_context("mode.max_threads", 1):
        alone = read_recording(path, table=layout)
    monkeypatch.setattr(workers, "worker_count", lambda n: min(n, 3))
    threaded = read_recording(path, table=layout)
    assert list(threaded.sensors) == list(alone.sensors) and threaded.warnings == alone.warnings
    np.testing.assert_array_equal(threaded.counter, alone.counter)
    for dev, s in alone.sensors.items():
        t = threaded.sensors[dev]
        np.testing.assert_array_equal(t.valid, s.valid)
        _same_signals(t, s)


def test_beside_returns_both_and_raises_the_foreground_error_first():
    import threading

    names: list[str] = []

    def background() -> int:
        names.append(threading.current_thread().name)
        return 7

    assert workers.beside(background, lambda: "parsed") == ("parsed", 7)

    def broken() -> str:
        raise ValueError("foreground")

    with pytest.raises(ValueError, match="foreground"):
        workers.beside(background, broken)
    with pytest.raises(ZeroDivisionError):
        workers.beside(lambda: 1 // 0, lambda: "parsed")
    with pd.option_context("mode.max_threads", 1):
        assert workers.beside(background, lambda: "alone") == ("alone", 7)
    assert names[-1] == threading.current_thread().name  # one thread: in the caller's


@pytest.mark.parametrize("row", [5, 15_000, 29_999])
def test_a_short_row_in_a_block_counted_beside_the_parse_is_named(tmp_path, monkeypatch, row):
    """A block of more than 1 MB is counted in a thread while pandas parses it: a row one field short (pandas fills
    it with NaN) still fails the proof, and the precise path names its line."""
    from imupipe.errors import InputFormatError
    from imupipe.io.table import read_table
    from imupipe.io.table_layout import TableLayout, TableSensor

    monkeypatch.setattr(workers, "worker_count", lambda n: min(n, 2))
    rng = np.random.default_rng(row)
    values = rng.normal(size=(30_000, 6))
    lines = [b"time,ax,ay,az,gx,gy,gz\n"]
    lines += [
        (f"{k / 100:.2f}," + ",".join(f"{v:.6f}" for v in r) + "\n").encode() for k, r in enumerate(values)
    ]
    assert sum(map(len, lines)) > xsens_block._COUNT_BESIDE_BYTES
    layout = TableLayout(
        sensors=(TableSensor("imu", acc=("ax", "ay", "az"), gyr=("gx", "gy", "gz")),), delimiter=","
    )
    path = tmp_path / "t.csv"
    path.write_bytes(b"".join(lines))
    (rec,) = read_table(path, layout)
    np.testing.assert_allclose(rec.acc_in_sensor_mps2, values[:, :3], atol=5e-7)
    lines[1 + row] = lines[1 + row].rsplit(b",", 1)[0] + b"\n"  # the last field dropped
    path.write_bytes(b"".join(lines))
    with pytest.raises(InputFormatError) as info:
        read_table(path, layout)
    assert str(info.value) == f"{path}: line {row + 2}: 6 comma-separated fields, expected 7"


def test_exports_parsed_by_arrow_in_its_threads_equal_the_ones_parsed_in_one_block(tmp_path, monkeypatch):
    """Above the bound each file is parsed by Arrow's own threads, in many blocks (here 4 KiB, so hundreds of
    chunks per column): the record is the one of the single-block parse, bit for bit, in the order given."""
    files = _demo_files(tmp_path)
    alone = [read_export(f) for f in files]
    monkeypatch.setattr(xsens_block, "_ARROW_THREADED_BLOCK_BYTES", 4096)
    calls: list[bool] = []
    original = xsens_block.read_with_arrow

    def spy(raw, h, *, threads=False):
        calls.append(threads)
        return original(raw, h, threads=threads)

    monkeypatch.setattr(xsens_text, "read_with_arrow", spy)
    monkeypatch.setattr(xsens_text, "LARGE_READ_BYTES", 0)
    monkeypatch.setattr(xsens_text, "worker_count", lambda n: min(n, 2))
    chunked = read_exports(files)
    assert calls == [True] * len(files)
    assert [r.path for r in chunked] == [str(f) for f in files]
    for rec, one in zip(chunked, alone, strict=True):
        np.testing.assert_array_equal(rec.counter, one.counter)
        _same_signals(rec, one)
        for name in one.columns:
            np.testing.assert_array_equal(rec.data[name], one.data[name])
    monkeypatch.setattr(xsens_text, "worker_count", lambda n: 1)  # one CPU (or pandas' knob at 1): no threads
    calls.clear()
    read_exports(files[:1])
    assert calls == [False]
