"""Plain-text tables printed at the end of ``run`` / ``ingest`` (no heavy imports)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from imupipe.report.status import StageReport, StageStatus


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def headline_line(produced: bool, reason: str, headline: Mapping[str, Any] | None) -> str:
    """One line of numbers for a stage: its headline's ``name value`` pairs when it has a result, else why not.

    Args:
        produced: Whether the stage ran or came from the cache.
        reason: Why it did not (failed, skipped, disabled, not run).
        headline: Its headline numbers (name -> value, in order).
    """
    if not produced:
        return reason
    if isinstance(headline, Mapping):
        return ", ".join(f"{k} {_fmt(v)}" for k, v in headline.items())
    return ""


def stage_headline(name: str, info: Mapping[str, Any]) -> str:
    """One line of numbers per stage, from its ``summary.json`` entry (:func:`headline_line`)."""
    produced = info.get("status") in (StageStatus.RAN, StageStatus.CACHED)
    return headline_line(produced, info.get("reason", ""), info.get("headline"))


def report_headline(report: StageReport) -> str:
    """One line of numbers for a stage of this run (:func:`headline_line`)."""
    return headline_line(report.status.produced, report.reason, report.headline())


def format_run_table(summary: Mapping[str, Any]) -> str:
    """The per-stage table: status, time, headline numbers."""
    timings = summary.get("timings_s", {})
    rows = [("stage", "status", "time [s]", "result")]
    stages = summary.get("stages", {})
    for name in summary.get("stage_order", list(stages)):
        info = stages[name]
        t = timings.get(name)
        rows.append(
            (
                name,
                str(info.get("status", "")),
                f"{t:.2f}" if t is not None else "-",
                stage_headline(name, info),
            )
        )
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = [f"{r[0]:<{w[0]}}  {r[1]:<{w[1]}}  {r[2]:>{w[2]}}  {r[3]}".rstrip() for r in rows]
    lines.insert(1, "-" * max(len(x) for x in lines))
    total = timings.get("total")
    if total is not None:
        lines.append(f"total {total:.2f} s")
    for w_ in summary.get("warnings", []):
        lines.append(f"warning: {w_}")
    return "\n".join(lines)


def format_ingest(info: Mapping[str, Any]) -> str:
    """What ``imupipe ingest`` found, for humans (``--json`` prints ``info`` itself)."""
    lines = []
    for key in ("rate_hz", "rate_source", "n_samples", "duration_s", "global_frame"):
        if key in info:
            lines.append(f"{key}: {_fmt(info[key])}")
    for k, v in info.items():
        if k in ("sensors", "warnings") or k in (
            "rate_hz",
            "rate_source",
            "n_samples",
            "duration_s",
            "global_frame",
        ):
            continue
        if not isinstance(v, list | dict):
            lines.append(f"{k}: {_fmt(v)}")
    for s in info.get("sensors", []) or []:
        if isinstance(s, Mapping):
            lines.append(
                "sensor "
                + ", ".join(f"{k}={_fmt(v)}" for k, v in s.items() if not isinstance(v, list | dict))
            )
    for w in info.get("warnings", []) or []:
        lines.append(f"warning: {w}")
    return "\n".join(lines)
