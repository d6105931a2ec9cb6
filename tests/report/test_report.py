"""report.md: what was found, the numbers, figures that exist; the run table; the batch report."""

from __future__ import annotations

import json
import re
from pathlib import Path

from imupipe.report.batch import write_batch_report
from imupipe.report.table import format_run_table


def test_report_mentions_every_stage_and_its_figures_exist(run_dir: Path) -> None:
    text = (run_dir / "report.md").read_text()
    summary = json.loads((run_dir / "summary.json").read_text())
    for name, info in summary["stages"].items():
        if name != "report":
            status = "ran" if info["status"] == "cached" else info["status"]
            assert f"| {name} | {status} |" in text
    for fig in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        png = run_dir / fig
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", fig
    assert "rate: 100 Hz" in text
    assert "dropped packets" in text
    missing = summary["missing"]
    if missing:
        assert "Stages not yet available: " + ", ".join(missing) in text


def test_run_table(run_dir: Path) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    table = format_run_table(summary)
    lines = table.splitlines()
    assert lines[0].split()[:3] == ["stage", "status", "time"]
    assert [ln.split()[0] for ln in lines[2 : 2 + len(summary["stage_order"])]] == summary["stage_order"]
    assert lines[-1].startswith("total") or lines[-1].startswith("warning")


def test_batch_report(tmp_path: Path) -> None:
    summary = {
        "runs": [
            {"name": "a", "status": "ok", "seconds": 1.5, "stages": {"vhc": {"status": "ran", "degree": 3}}},
            {
                "name": "b",
                "status": "failed",
                "seconds": 0.1,
                "error": "b.toml: unknown key 'x'",
                "stages": None,
            },
        ],
        "jobs": 2,
        "scheduler": None,
        "wall_time_s": 1.6,
    }
    write_batch_report(tmp_path, summary)
    text = (tmp_path / "batch_report.md").read_text()
    assert "1 of 2 runs succeeded" in text
    assert "| a | ok | 1.5 | 3 |" in text
    assert "- b: b.toml: unknown key 'x'" in text
