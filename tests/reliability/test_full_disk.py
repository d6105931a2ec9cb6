"""Finding 2 of issue 14: a full disk is exit 2 and one line naming the file, never a hang or a traceback, and
leaves no temporary file. Three ways to fill it: a file-size limit in the child (writes fail with EFBIG), a
small tmpfs (ENOSPC, where this machine lets root mount one), and a patched writer (ENOSPC, in process)."""

from __future__ import annotations

import errno
import json
import resource
import signal
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import _imupipe_runs as runs
import numpy as np
import pytest
from _proc import DEMO, run_child, temp_files

from imupipe.errors import OutputError
from imupipe.io import atomic
from imupipe.pipeline.runner import run_pipeline
from imupipe.viz.recording import FLUSH_TIMEOUT_S, RecordingTimeout, new_recording, save_recording

MIB = 1024 * 1024


def _file_size_limit(n_bytes: int) -> Callable[[], None]:
    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit then fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (n_bytes, n_bytes))

    return limit


def _check_one_line(child_err: list[str], own: list[str], *must: str) -> None:
    assert len(own) == 1, child_err
    assert not any("Traceback" in x for x in child_err), child_err
    assert own[0].startswith("imupipe: error: "), own
    for text in must:
        assert text in own[0], own


def test_the_recording_over_the_size_limit_is_one_line(tmp_path: Path) -> None:
    """1.95 MiB: every stage file up to fusion fits (pickles <= 1.8 MB), run.rrd (2.2 MB) does not. Before:
    rerun's file sink died ('File-writer thread shut down prematurely', exit 1) or waited for good."""
    out = tmp_path / "r"
    rc, child = run_child(
        ["run", str(DEMO), "--stop-after", "fusion", "-o", str(out)],
        timeout_s=240,
        preexec_fn=_file_size_limit(int(1.95 * MIB)),
    )
    assert rc == 2, child.err
    _check_one_line(child.err, child.own_lines(), str(out / "run.rrd"), "File too large")
    assert temp_files(out) == []
    assert not (out / "run.rrd").exists()
    assert json.loads((out / "manifest.json").read_text())["complete"] is False


def test_a_result_file_over_the_size_limit_is_one_line(tmp_path: Path) -> None:
    """512 KiB with the recording off: the first large file fails. Before: an OSError traceback, exit 1."""
    out = tmp_path / "r"
    rc, child = run_child(
        ["run", str(DEMO), "--stop-after", "fusion", "-o", str(out), "--set", "viz.enabled=false"],
        timeout_s=240,
        preexec_fn=_file_size_limit(512 * 1024),
    )
    assert rc == 2, child.err
    _check_one_line(child.err, child.own_lines(), str(out), "File too large")
    assert temp_files(out) == []


@pytest.fixture
def tmpfs(tmp_path: Path) -> Iterator[Callable[[str], Path]]:
    """``mount(size)`` -> a fresh tmpfs of that size; skipped, saying why, where mounting is not allowed."""
    mounted: list[Path] = []

    def mount(size: str) -> Path:
        where = tmp_path / f"tmpfs{len(mounted)}"
        where.mkdir()
        res = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
            capture_output=True,
            text=True,
        )
        if res.returncode != 0:
            pytest.skip(
                f"cannot mount a tmpfs here ({res.stderr.strip() or res.returncode}); the file-size-limit"
                " tests above fail the same writes"
            )
        mounted.append(where)
        return where

    yield mount
    for where in mounted:
        subprocess.run(["umount", str(where)], check=True)


@pytest.mark.parametrize(
    ("size", "viz", "first_full"),
    [("3m", "false", ".cache/"), ("6m", "true", "run.rrd")],
    ids=["stage-files", "recording"],
)
def test_a_full_tmpfs_is_one_line(tmpfs: Callable[[str], Path], size: str, viz: str, first_full: str) -> None:
    """The probe of the issue on a real full disk (ENOSPC). 3 MiB: the stage cache fills it; 6 MiB: every
    stage file fits, the recording does not. Before: a futex wait for good (viz on), a traceback (viz off)."""
    out = tmpfs(size) / "r"
    rc, child = run_child(
        ["run", str(DEMO), "--stop-after", "fusion", "-o", str(out), "--set", f"viz.enabled={viz}"],
        timeout_s=240,
    )
    assert rc == 2, child.err
    _check_one_line(child.err, child.own_lines(), f"{out}/{first_full}", "No space left on device")
    assert temp_files(out) == []


def test_a_writer_that_fails_with_enospc_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "vhc.json"
    target.write_text("old\n")

    def full(self: Path, data: str, **kwargs: object) -> int:
        with open(self, "w") as fh:
            fh.write(data[:10])  # part of it reached the disk
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(OutputError) as info:
        atomic.write_json(target, {"degree": 3, "phases": list(range(100))})
    assert str(info.value) == f"{target}: cannot write: No space left on device"
    monkeypatch.undo()
    assert target.read_text() == "old\n"  # the old file is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["vhc.json"]  # no temporary file


def _stuck_flush(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """rerun's flush as it behaves when it cannot finish in time (seen with ~800 MB logged and a 1e-6 s bound:
    ``RuntimeError: Flush timed out - not all log messages were sent``); returns the bounds it was given."""
    import rerun as rr

    bounds: list[float] = []

    def read(self: object, *, flush: bool = True, flush_timeout_sec: float = float("inf")) -> bytes:
        bounds.append(flush_timeout_sec)
        raise RuntimeError("Flush timed out - not all log messages were sent")

    monkeypatch.setattr(rr.BinaryStream, "read", read)
    return bounds


def test_the_recording_flush_is_bounded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A flush that does not finish in time gives up with the reason and writes nothing."""
    bounds = _stuck_flush(monkeypatch)
    rec = new_recording("bounded")
    rec.log("/raw/x", __import__("rerun").Scalars(1.0))
    path = tmp_path / "run.rrd"
    with pytest.raises(RecordingTimeout, match=r"run.rrd: not written: rerun did not encode .* within 120 s"):
        save_recording(rec, path)
    assert bounds == [FLUSH_TIMEOUT_S] and np.isfinite(bounds[0])
    assert list(tmp_path.iterdir()) == []


def test_a_stuck_recording_costs_the_run_only_its_rrd(
    base_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The numbers are kept: the run ends normally, says why run.rrd is missing, and removes an older one."""
    out = tmp_path / "r"
    out.mkdir()
    (out / "run.rrd").write_bytes(b"an older recording")
    _stuck_flush(monkeypatch)
    outcome = run_pipeline(runs.config(base_dir), out, stop_after="ingest")
    assert outcome.status("ingest") == "ran"
    assert not (out / "run.rrd").exists()
    (warning,) = json.loads((out / "summary.json").read_text())["warnings"]
    assert warning.startswith(f"{out / 'run.rrd'}: not written: rerun did not encode the recording within")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and "run.rrd" not in manifest["files"]
