"""Finding 6 of issue 14: result files honour the umask; a cache entry of any shape is used only when it is
exactly what the cache wrote (else recomputed, never an AttributeError, never a file outside the folder
touched); two runs into one folder at once: the second is refused in one line."""

from __future__ import annotations

import json
import os
import pickle
import signal
import stat
from pathlib import Path

import _imupipe_runs as runs
import pytest
from _proc import Child, run_child
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imupipe.errors import OutputError
from imupipe.pipeline.base import StageResult
from imupipe.pipeline.cache import CACHE_DIR, MANIFEST, StageCache
from imupipe.pipeline.folder import folder_lock
from imupipe.pipeline.runner import run_pipeline
from imupipe.report.summaries import SimulationSummary


def _modes(folder: Path) -> set[int]:
    return {stat.S_IMODE(p.stat().st_mode) for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_result_files_honour_the_umask(base_dir: Path, tmp_path: Path, umask: int, mode: int) -> None:
    """Before: every file 0600 whatever the umask (tempfile.mkstemp's mode)."""
    old = os.umask(umask)
    try:
        run_pipeline(runs.config(base_dir), tmp_path / "r", stop_after="fusion")
    finally:
        os.umask(old)
    assert _modes(tmp_path / "r") == {mode}


# ---- corrupt cache entries -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cached(base_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with ingest and fusion cached (the reference for the corrupted copies)."""
    out = tmp_path_factory.mktemp("cached") / "r"
    run_pipeline(runs.config(base_dir), out, stop_after="fusion")
    return out


def _entries(folder: Path) -> dict:
    return json.loads((folder / CACHE_DIR / MANIFEST).read_text())


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


CORRUPTIONS = {
    "outputs a number": lambda e: {**e, "outputs": 5},  # the probe of the issue: AttributeError before
    "outputs a list": lambda e: {**e, "outputs": ["orientations.sto"]},
    "digest a number": lambda e: {**e, "outputs": {"orientations.sto": 5}},
    "key a number": lambda e: {**e, "key": 5},
    "pickled a string": lambda e: {**e, "pickled": "yes"},
    "no pickle digest": lambda e: {k: v for k, v in e.items() if k != "pickle_sha256"},
    "entry a list": lambda e: [e],
    "entry null": lambda e: None,
    "entry a string": lambda e: "fusion",
}


@pytest.mark.parametrize("how", list(CORRUPTIONS))
def test_a_corrupt_manifest_entry_is_recomputed(
    cached: Path, tmp_path: Path, base_dir: Path, how: str
) -> None:
    out = _copy(cached, tmp_path / "r")
    entries = _entries(out)
    entries["fusion"] = CORRUPTIONS[how](entries["fusion"])
    (out / CACHE_DIR / MANIFEST).write_text(json.dumps(entries))
    outcome = run_pipeline(runs.config(base_dir), out, stop_after="fusion")
    assert (outcome.status("ingest"), outcome.status("fusion")) == ("cached", "ran")
    assert (out / "orientations.sto").read_bytes() == (cached / "orientations.sto").read_bytes()


@pytest.mark.parametrize("what", ["not a dict", "truncated", "another object", "another stage's"])
def test_a_corrupt_pickle_is_recomputed(cached: Path, tmp_path: Path, base_dir: Path, what: str) -> None:
    out = _copy(cached, tmp_path / "r")
    pkl = out / CACHE_DIR / "fusion.pkl"
    data = {
        "not a dict": pickle.dumps(5),
        "truncated": pkl.read_bytes()[:1000],
        "another object": pickle.dumps(5) + pickle.dumps({}),
        "another stage's": (out / CACHE_DIR / "ingest.pkl").read_bytes(),
    }[what]
    pkl.write_bytes(data)
    outcome = run_pipeline(runs.config(base_dir), out, stop_after="fusion")
    assert (outcome.status("ingest"), outcome.status("fusion")) == ("cached", "ran")
    assert pickle.loads(pkl.read_bytes()).time_s.shape[0] > 0


def test_a_whole_manifest_of_the_wrong_shape_is_recomputed(
    cached: Path, tmp_path: Path, base_dir: Path
) -> None:
    out = _copy(cached, tmp_path / "r")
    (out / CACHE_DIR / MANIFEST).write_text("[1, 2, 3]")
    outcome = run_pipeline(runs.config(base_dir), out, stop_after="fusion")
    assert (outcome.status("ingest"), outcome.status("fusion")) == ("ran", "ran")


def test_a_corrupt_entry_never_touches_a_file_outside_the_folder(
    cached: Path, tmp_path: Path, base_dir: Path
) -> None:
    """A stale entry's outputs are deleted before the run writes: never those outside the result folder."""
    out = _copy(cached, tmp_path / "r")
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    entries = _entries(out)
    entries["fusion"] = {**entries["fusion"], "key": "stale", "outputs": {"../victim.txt": "0" * 64}}
    entries["angles"] = {**entries["fusion"], "outputs": {str(victim): "0" * 64}}
    (out / CACHE_DIR / MANIFEST).write_text(json.dumps(entries))
    manifest = json.loads((out / "manifest.json").read_text())  # the folder's manifest lists outputs too
    manifest["stages"]["ingest"] = {"key": "stale", "status": "ran", "outputs": {"../victim.txt": "0" * 64}}
    manifest["stages"]["vhc"] = {"key": "stale", "status": "ran", "outputs": {"../../victim.txt": "0"}}
    (out / "manifest.json").write_text(json.dumps(manifest))
    run_pipeline(runs.config(base_dir), out, stop_after="fusion")
    assert victim.read_text() == "keep me\n"


SCALAR = st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8)
NESTED = SCALAR | st.lists(SCALAR, max_size=3) | st.dictionaries(st.text(max_size=8), SCALAR, max_size=3)
#: Any JSON value two levels deep.
JSON = NESTED | st.lists(NESTED, max_size=3) | st.dictionaries(st.text(max_size=8), NESTED, max_size=3)
FIELDS = st.fixed_dictionaries(
    {},
    optional={
        "key": JSON | st.just("k"),
        "pickled": JSON | st.just(True),
        "pickle_sha256": JSON,
        "outputs": JSON | st.dictionaries(st.sampled_from(["a.txt", "../x", "/etc/passwd"]), JSON),
    },
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(entry=JSON | FIELDS)
def test_any_entry_is_looked_up_without_error_and_never_used(tmp_path: Path, entry: object) -> None:
    """Whatever the manifest holds for a stage, lookup returns None (there is no valid pickle) and discard
    deletes nothing outside the folder."""
    out = tmp_path / "h"
    (out / CACHE_DIR).mkdir(parents=True, exist_ok=True)
    outside = tmp_path / "x"
    outside.write_text("x")
    (out / CACHE_DIR / MANIFEST).write_text(json.dumps({"s": entry}))
    cache = StageCache.open(out)
    assert cache.lookup("s", "k") is None
    cache.discard("s")
    assert outside.read_text() == "x"


def test_a_valid_entry_round_trips(tmp_path: Path) -> None:
    """The other side of the property above: what store writes, lookup gives back."""
    (tmp_path / "a.txt").write_text("a\n")
    cache = StageCache.open(tmp_path)
    summary = SimulationSummary("completed", {"b": 1, "a": 2})
    cache.store("s", "k", StageResult(artifact=[1, 2], summary=summary, outputs=("a.txt",)))
    cache.save()
    got = StageCache.open(tmp_path).lookup("s", "k")
    assert got is not None and got.artifact == [1, 2] and got.summary == summary
    assert list(got.summary.headline()) == ["b", "a"]  # the key order the report shows
    assert StageCache.open(tmp_path).lookup("s", "other key") is None


def test_an_entry_from_before_typed_summaries_is_recomputed(tmp_path: Path) -> None:
    """A cache written by 0.3.0 holds the summary as a dict: it is not given back (the stage runs again)."""
    cache = StageCache.open(tmp_path)
    cache.store("s", "k", StageResult(artifact=[1, 2], summary={"b": 1}, outputs=()))  # type: ignore[arg-type]
    cache.save()
    assert StageCache.open(tmp_path).lookup("s", "k") is None


# ---- two runs into one folder ----------------------------------------------------------------------------


def test_a_second_run_into_a_held_folder_is_refused(base_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "r"
    out.mkdir()
    with folder_lock(out):
        with pytest.raises(OutputError, match="another imupipe run is writing into this folder"):
            run_pipeline(runs.config(base_dir), out, stop_after="ingest")
    run_pipeline(runs.config(base_dir), out, stop_after="ingest")  # free again


def test_two_processes_into_one_folder(base_dir: Path, tmp_path: Path) -> None:
    """Before: both wrote (the probe found them agreeing by luck)."""
    out = tmp_path / "r"
    cfg = str(runs.trial_config(base_dir))
    first = Child(["run", cfg, "-o", str(out)], env={"IMUPIPE_TEST_PAUSE_STAGE": "fusion"})
    try:
        first.wait_for("test-hook: fusion paused")
        rc, second = run_child(["run", cfg, "-o", str(out), "--stop-after", "ingest"], timeout_s=120)
        assert rc == 2
        assert second.own_lines() == [
            f"imupipe: error: {out}: another imupipe run is writing into this folder; wait for it to finish or"
            " choose another -o"
        ], second.err
    finally:
        first.signal(signal.SIGTERM)
        assert first.finish(60) == 130
    assert first.own_lines() == ["imupipe: terminated (SIGTERM)"], first.err
