"""Stage 10, report: ``report.md`` with PNG figures, from the result files and the stages' typed summaries."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from imupipe.config import Config
from imupipe.pipeline.base import Stage, StageResult
from imupipe.report.status import StageReport, StageStatus
from imupipe.report.summaries import ReportSummary


@dataclass(frozen=True)
class ReportInputs:
    """How every stage before the report went (the runner's records of this run)."""

    records: tuple[StageReport, ...]


def run(inputs: ReportInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Write report.md and its figures (nothing when ``report.enabled = false``)."""
    if not cfg.report.enabled:
        return StageResult(artifact=None, summary=ReportSummary(files=None))
    from imupipe.report.markdown import write_report

    # "cached" is reported as "ran": the report of a run does not depend on which stages came from the cache
    stages = tuple(
        replace(r, status=StageStatus.RAN) if r.status is StageStatus.CACHED else r for r in inputs.records
    )
    written = write_report(out_dir, stages, dpi=cfg.report.dpi)
    return StageResult(artifact=None, summary=ReportSummary(files=len(written)), outputs=tuple(written))


STAGE = Stage(
    name="report",
    description="Write the Markdown report with figures and diagnostics",
    # 5: the data-quality section.
    version=5,
    sections=("report",),
    needs=(),
    inputs=ReportInputs,
    summary_type=ReportSummary,
    run=run,
    run_inputs=("records",),
)
