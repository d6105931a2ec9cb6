"""Batch: one result folder per recording, same numbers whatever -j or scheduler, failures recorded."""

from __future__ import annotations

import json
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


def test_j1_and_j2_give_the_same_numbers(configs: list[Path], tmp_path: Path) -> None:
    one = run_batch(configs, tmp_path / "j1", jobs=1, stop_after="vhc", progress=False)
    two = run_batch(configs, tmp_path / "j2", jobs=2, stop_after="vhc", progress=False)
    assert [r["status"] for r in one["runs"]] == ["ok", "ok"]
    assert _numbers(one) == _numbers(two)
    compared = 0
    for r in one["runs"]:
        for name in COMPARED:
            a, b = tmp_path / "j1" / r["name"] / name, tmp_path / "j2" / r["name"] / name
            assert a.is_file() == b.is_file()
            if a.is_file():
                assert a.read_bytes() == b.read_bytes(), (r["name"], name)
                compared += 1
    assert compared >= 2
    on_disk = json.loads((tmp_path / "j2" / BATCH_SUMMARY).read_text())
    assert [r["name"] for r in on_disk["runs"]] == [c.stem for c in configs]
    assert (tmp_path / "j2" / "batch_report.md").is_file()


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
