"""``batch_report.md``: the runs of a batch side by side (status, time, headline numbers per stage)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from imupipe.io.atomic import write_text

BATCH_REPORT = "batch_report.md"


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def batch_table(summary: Mapping[str, Any]) -> list[str]:
    """The Markdown table of a batch's runs (run, status, time [s], then each stage's summary keys)."""
    runs = summary.get("runs", [])
    keys: list[tuple[str, str]] = []
    for r in runs:
        for stage, info in (r.get("stages") or {}).items():
            for k in info:
                if k != "status" and (stage, k) not in keys:
                    keys.append((stage, k))
    head = ["run", "status", "time [s]", *(f"{s}.{k}" for s, k in keys)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in runs:
        stages = r.get("stages") or {}
        cells = [r["name"], r["status"], _cell(r.get("seconds"))]
        cells += [_cell(stages.get(s, {}).get(k)) for s, k in keys]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def write_batch_report(out_dir: Path, summary: Mapping[str, Any]) -> None:
    """Write ``batch_report.md`` from a batch summary (atomically)."""
    runs = summary.get("runs", [])
    ok = sum(1 for r in runs if r["status"] == "ok")
    lines = [
        "# imupipe batch report",
        "",
        f"{ok} of {len(runs)} runs succeeded in {summary.get('wall_time_s', 0):.1f} s "
        f"({'Dask ' + str(summary['scheduler']) if summary.get('scheduler') else str(summary.get('jobs')) + ' local process(es)'}).",
        "",
        *batch_table(summary),
        "",
    ]
    failed = [r for r in runs if r["status"] != "ok"]
    if failed:
        lines += ["## Failures", ""] + [f"- {r['name']}: {r['error']}" for r in failed] + [""]
    write_text(out_dir / BATCH_REPORT, "\n".join(lines))
