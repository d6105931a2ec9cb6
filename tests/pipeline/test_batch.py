"""Batch: one result folder per recording, same numbers whatever -j or scheduler, failures recorded."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import _imupipe_runs as runs
import pytest

from imupipe.errors import ImupipeError
from imupipe.pipeline.batch import BATCH_SUMMARY, run_batch, run_names

COMPARED = ("orientations.sto", "angles.csv", "phases.json", "vhc.json")


def _numbers(summary: dict) -> list[tuple[str, str, dict]]:
    return [(r["name"], r["status"], r.get("stages")) for r in summary["runs"]]


@pytest.fixture(scope="module")
def configs(base_dir: Path) -> list[Path]:
    return [runs.trial_config(base_dir, seed) for seed in (1, 2)]


def test_names_are_unique() -> None:
    assert run_names([Path("a/trial.toml"), Path("b/trial.toml"), Path("c/x.toml")]) == [
        "a_trial",
        "b_trial",
        "x",
    ]


#: Files that legitimately differ between two runs of one config: the stage cache (pickles), the recording
#: (its own timestamps); summary.json and provenance.json are compared without their timings.
UNCOMPARED = {"run.rrd"}
TIMINGS = ("timings_s", "timings")


def _outputs(run: Path) -> dict[str, bytes | dict]:
    out: dict[str, bytes | dict] = {}
    for f in sorted(run.rglob("*")):
        rel = f.relative_to(run).as_posix()
        if not f.is_file() or rel.startswith(".cache/") or rel in UNCOMPARED:
            continue
        if f.suffix == ".json" and rel in ("summary.json", "provenance.json"):
            out[rel] = {k: v for k, v in json.loads(f.read_text()).items() if k not in TIMINGS}
        else:
            out[rel] = f.read_bytes()
    return out


def test_j1_and_j2_give_the_same_numbers(configs: list[Path], tmp_path: Path) -> None:
    """Every stage (report included): every result file byte for byte, whether in-process or forked."""
    one = run_batch(configs, tmp_path / "j1", jobs=1, progress=False)
    two = run_batch(configs, tmp_path / "j2", jobs=2, progress=False)
    assert [r["status"] for r in one["runs"]] == ["ok", "ok"]
    assert _numbers(one) == _numbers(two)
    for r in one["runs"]:
        a, b = _outputs(tmp_path / "j1" / r["name"]), _outputs(tmp_path / "j2" / r["name"])
        assert set(COMPARED) <= set(a), sorted(a)
        assert "report.md" in a and any(k.startswith("figures/") for k in a)
        assert a.keys() == b.keys()
        for name in a:
            assert a[name] == b[name], (r["name"], name)
        assert r["peak_rss_mb"] is None or r["peak_rss_mb"] > 0
    on_disk = json.loads((tmp_path / "j2" / BATCH_SUMMARY).read_text())
    assert [r["name"] for r in on_disk["runs"]] == [c.stem for c in configs]
    assert (tmp_path / "j2" / "batch_report.md").is_file()


def _worker_state() -> dict:
    import threading

    names = sorted({t.name for t in threading.enumerate()})
    try:
        threads = [
            Path(f"/proc/self/task/{t}/comm").read_text().strip() for t in os.listdir("/proc/self/task")
        ]
    except OSError:
        threads = []
    return {
        "preloaded": "imupipe.pipeline._batch_preload" in sys.modules,
        "pandas": "pandas" in sys.modules,
        "rerun": "rerun" in sys.modules,
        "os_threads": threads,
        "py_threads": names,
        "blas": os.environ.get("OPENBLAS_NUM_THREADS"),
        "numba": os.environ.get("NUMBA_NUM_THREADS"),
    }


@pytest.mark.skipif(sys.platform != "linux", reason="forkserver and /proc: Linux")
def test_workers_fork_from_a_server_that_imported_the_libraries() -> None:
    """-j N workers start with the libraries loaded, one BLAS/numba thread, and no inherited rerun runtime."""
    from concurrent.futures import ProcessPoolExecutor

    from imupipe.pipeline.batch import _worker_context
    from imupipe.threads import one_thread_unless_set

    before = {v: os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")}
    ctx = _worker_context()
    assert ctx.get_start_method() == "forkserver"
    assert {v: os.environ.get(v) for v in before} == before  # the parent's environment is left alone
    with ProcessPoolExecutor(1, ctx, initializer=one_thread_unless_set) as pool:
        state = pool.submit(_worker_state).result(timeout=120)
    assert state["preloaded"] and state["pandas"], state
    assert not state["rerun"], state  # rerun's tokio runtime must not be inherited through fork
    assert not any("tokio" in t for t in state["os_threads"]), state
    assert (state["blas"], state["numba"]) == ("1", "1")


def test_preload_starts_no_runtime_thread() -> None:
    """Importing the preload module in a fresh interpreter loads the libraries and starts no tokio thread."""
    code = (
        "import os, sys, json, imupipe.pipeline._batch_preload as p\n"
        "t = [open(f'/proc/self/task/{i}/comm').read().strip() for i in os.listdir('/proc/self/task')]\n"
        "print(json.dumps({'failed': p.FAILED, 'rerun': 'rerun' in sys.modules, 'threads': t,\n"
        "                  'mods': [m for m in ('numpy', 'pandas', 'numba', 'matplotlib.pyplot') if m in sys.modules]}))"
    )
    if sys.platform != "linux":
        pytest.skip("/proc: Linux")
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    out = json.loads(
        subprocess.run(
            [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
        ).stdout
    )
    assert out["failed"] == [] and not out["rerun"], out
    assert out["mods"] == ["numpy", "pandas", "numba", "matplotlib.pyplot"], out
    assert not any("tokio" in t for t in out["threads"]), out


def test_dask_local_cluster_gives_the_same_numbers(configs: list[Path], tmp_path: Path) -> None:
    ref = run_batch(configs, tmp_path / "p", jobs=1, stop_after="ingest", progress=False)
    dsk = run_batch(configs, tmp_path / "d", scheduler="local", stop_after="ingest", progress=False)
    assert _numbers(ref) == _numbers(dsk)
    for r in ref["runs"]:
        sa = json.loads((tmp_path / "p" / r["name"] / "summary.json").read_text())["stages"]["ingest"]
        sb = json.loads((tmp_path / "d" / r["name"] / "summary.json").read_text())["stages"]["ingest"]
        assert sa == sb


def test_continue_on_error_records_the_reason(configs: list[Path], tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[vhc]\ndegre = 3\n")
    summary = run_batch(
        [bad, configs[0]], tmp_path / "b", stop_after="ingest", continue_on_error=True, progress=False
    )
    status = {r["name"]: (r["status"], r["error"]) for r in summary["runs"]}
    assert status["bad"] == ("failed", f"{bad}: unknown key 'vhc.degre'")
    assert status[configs[0].stem][0] == "ok"
    on_disk = json.loads((tmp_path / "b" / BATCH_SUMMARY).read_text())
    assert on_disk["runs"][0]["error"].endswith("unknown key 'vhc.degre'")
    with pytest.raises(ImupipeError, match="batch: run bad failed: .*unknown key 'vhc.degre'"):
        run_batch([bad, configs[0]], tmp_path / "c", stop_after="ingest", progress=False)
