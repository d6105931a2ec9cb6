"""Ingestion speed: ``read_trial`` against plain ``pandas.read_csv`` of the same files, in the same run.

A 10-minute, 4-sensor, 100 Hz trial (Acc, Gyr, Mag, Quat; 60,000 rows per sensor, a few dropped packets) is written
with :func:`imupipe.io.xsens_text.write_mt_export` into a temporary folder. ``read_trial`` (header parse, field
checks, typed parse, counter unwrap, synchronisation, frame detection) is timed against ``pandas.read_csv`` of the
same files with only the header lines skipped. Prints both times and ``ratio = pandas_time / ours`` (best of
``REPEATS`` interleaved runs, wall clock; target >= 0.8), the same ratio in CPU time, and the medians over the
rounds of the per-round ratios (wall and CPU), the figures least moved by the load of a shared machine, and the
load average when the comparison ended.

The same trial is then written as a column-mapped table (one CSV: a time column, a seat force plate's six channels
and every sensor's Acc, Gyr, Mag, Quat columns, empty cells where a packet was dropped) and as a Motion-BIDS recording, and ``read_recording`` of each
(parse, units, time column -> counters with the rate measured and its jitter, synchronisation) is timed against
``pandas.read_csv`` of the same file (``table_ratio``, ``bids_ratio``; the same target).

Run: ``python benchmarks/bench_ingest.py``.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from imupipe.io.bids_write import raw_channels, write_motion_bids
from imupipe.io.recording import read_recording
from imupipe.io.table_layout import TableLayout, TableSensor
from imupipe.io.trial import read_trial
from imupipe.io.xsens_text import write_mt_export

DURATION_S = 600.0
RATE_HZ = 100.0
DEVICE_IDS = ("00B4B001", "00B4B002", "00B4B003", "00B4B004")
REPEATS = 9


def make_trial(folder: Path, *, seed: int = 0) -> list[Path]:
    """Write the benchmark trial; returns the file paths."""
    rng = np.random.default_rng(seed)
    n = int(DURATION_S * RATE_HZ)
    paths = []
    for k, dev in enumerate(DEVICE_IDS):
        counter = np.arange(n) + 1000 + k
        counter = np.delete(counter, rng.choice(n, size=n // 200, replace=False))  # 0.5 % dropped packets
        m = counter.size
        quat = Rotation.random(m, random_state=seed + k).as_quat(scalar_first=True)
        cols = {
            f"{g}_{a}": rng.normal(0.0, s, m)
            for g, s in (("Acc", 3.0), ("Gyr", 1.0), ("Mag", 0.5))
            for a in "XYZ"
        }
        cols |= {f"Quat_q{i}": quat[:, i] for i in range(4)}
        path = folder / f"MT_BENCH_000-000_{dev}.txt"
        write_mt_export(path, device_id=dev, counter=counter, columns=cols, rate_hz=RATE_HZ)
        paths.append(path)
    return paths


def _timed(fn) -> tuple[float, float]:
    """(wall, CPU) seconds of one call: CPU time is the load-robust figure on a shared machine."""
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def write_table(trial, path: Path) -> TableLayout:
    """The trial as one CSV and its layout: ``time`` [s], the six channels of a seat force plate (as in the
    typical lab export of issue 13, ``time,Fx_seat,...,Ax1,Ay1,...``; not read), then ``<stream><axis><k>`` per
    sensor, empty cells where a sample is absent."""
    rng = np.random.default_rng(1)
    cols: dict[str, np.ndarray] = {"time": trial.time_s}
    cols |= {
        f"{q}_seat": rng.normal(0.0, 50.0, trial.n_samples) for q in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    }
    sensors = []
    for k, (dev, s) in enumerate(trial.sensors.items(), start=1):
        names: dict[str, tuple[str, ...]] = {}
        for tag, values in (("A", s.acc_in_sensor_mps2), ("G", s.gyr_in_sensor_rad_s), ("M", s.mag_in_sensor_au),
                            ("Q", s.global_from_sensor_quat_wxyz)):  # fmt: skip
            axes = "wxyz" if tag == "Q" else "xyz"
            names[tag] = tuple(f"{tag}{a}{k}" for a in axes)
            v = np.where(s.valid[:, None], values, np.nan)
            cols.update({n: v[:, j] for j, n in enumerate(names[tag])})
        sensors.append(TableSensor(dev, acc=names["A"], gyr=names["G"], mag=names["M"], quat_wxyz=names["Q"]))
    pd.DataFrame(cols).to_csv(path, index=False, float_format="%.6f", na_rep="")
    return TableLayout(sensors=tuple(sensors), delimiter=",")


def _compare(label: str, plain, ours) -> dict[str, float]:
    """Interleaved best-of-REPEATS wall and CPU times of a bare pandas parse and our reader."""
    ours()
    plain()
    pandas_times, ours_times = [], []
    for _ in range(REPEATS):
        pandas_times.append(_timed(plain))
        ours_times.append(_timed(ours))
    pandas_s, ours_s = min(t[0] for t in pandas_times), min(t[0] for t in ours_times)
    cpu = min(t[1] for t in pandas_times) / min(t[1] for t in ours_times)
    median = statistics.median(p[0] / o[0] for p, o in zip(pandas_times, ours_times, strict=True))
    median_cpu = statistics.median(p[1] / o[1] for p, o in zip(pandas_times, ours_times, strict=True))
    print(
        f"bench_ingest {label}: pandas.read_csv {pandas_s * 1e3:.1f} ms, read_recording {ours_s * 1e3:.1f} ms, "
        f"ratio pandas/ours = {pandas_s / ours_s:.2f} (target >= 0.8); CPU-time ratio {cpu:.2f}; "
        f"median of {REPEATS} rounds: wall {median:.2f}, CPU {median_cpu:.2f}; {_load()}"
    )
    return {
        f"{label}_pandas_s": pandas_s,
        f"{label}_ours_s": ours_s,
        f"{label}_ratio": pandas_s / ours_s,
        f"{label}_cpu_ratio": cpu,
        f"{label}_median_ratio": median,
        f"{label}_median_cpu_ratio": median_cpu,
    }


def _load() -> str:
    """The 1-minute load average and the CPU count: the wall ratios mean little on a loaded machine."""
    return f"load {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"


def other_formats(folder: Path) -> dict[str, float]:
    """The table and Motion-BIDS readers on the benchmark trial against a bare pandas parse of the same file."""
    trial = read_trial(folder)
    table = folder / "table" / "trial.csv"
    table.parent.mkdir()
    layout = write_table(trial, table)
    motion = write_motion_bids(
        folder / "bids", trial.time_s, raw_channels(trial), trial.rate_hz, float_format="%.6f"
    )
    out = _compare("table", lambda: pd.read_csv(table), lambda: read_recording(table, table=layout))
    out |= _compare(
        "bids",
        lambda: pd.read_csv(motion, sep="\t", header=None, na_values=["n/a"]),
        lambda: read_recording(motion),
    )
    return out


def main() -> dict[str, float]:
    """Run the benchmark, print the result, and return it (times in seconds, ratio = pandas / ours)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        paths = make_trial(folder)
        n_rows = sum(len(pd.read_csv(p, sep="\t", skiprows=5)) for p in paths)

        def plain_pandas() -> None:
            for p in paths:
                pd.read_csv(p, sep="\t", skiprows=5)

        def ours() -> None:
            read_trial(folder)

        ours()  # warm-up (imports, caches) for both sides
        plain_pandas()
        # Interleaved, best of REPEATS each: both sides see the same machine load.
        pandas_times, ours_times = [], []
        for _ in range(REPEATS):
            pandas_times.append(_timed(plain_pandas))
            ours_times.append(_timed(ours))
        pandas_s, ours_s = min(t[0] for t in pandas_times), min(t[0] for t in ours_times)
        pandas_cpu_s, ours_cpu_s = min(t[1] for t in pandas_times), min(t[1] for t in ours_times)
        median_ratio = statistics.median(p[0] / o[0] for p, o in zip(pandas_times, ours_times, strict=True))
        median_cpu_ratio = statistics.median(
            p[1] / o[1] for p, o in zip(pandas_times, ours_times, strict=True)
        )
        others = other_formats(folder)
    ratio = pandas_s / ours_s
    print(
        f"bench_ingest: {len(paths)} sensors x {DURATION_S / 60:.0f} min @ {RATE_HZ:g} Hz ({n_rows} rows): "
        f"pandas.read_csv {pandas_s * 1e3:.1f} ms, read_trial {ours_s * 1e3:.1f} ms, "
        f"ratio pandas/ours = {ratio:.2f} (target >= 0.8); CPU-time ratio {pandas_cpu_s / ours_cpu_s:.2f}; "
        f"median of {REPEATS} rounds: wall {median_ratio:.2f}, CPU {median_cpu_ratio:.2f}; {_load()}"
    )
    return {
        "pandas_s": pandas_s,
        "ours_s": ours_s,
        "ratio": ratio,
        "cpu_ratio": pandas_cpu_s / ours_cpu_s,
        "median_ratio": median_ratio,
        "median_cpu_ratio": median_cpu_ratio,
        "rows": float(n_rows),
        **others,
    }


if __name__ == "__main__":
    main()
