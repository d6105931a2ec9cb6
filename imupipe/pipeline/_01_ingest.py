"""Stage 1, ingest: read the recording (MT Manager exports, a column-mapped table or Motion-BIDS), synchronise the
sensors by counter, report what was found."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from imupipe.config import Config
from imupipe.errors import ConfigError
from imupipe.pipeline.base import NoInputs, Stage, StageResult, files_of
from imupipe.pipeline.files import read_configured, table_layout
from imupipe.report.summaries import IngestSummary


def input_files(cfg: Config) -> list[Path]:
    """Every file the recording stands for (hashed for the cache key and the provenance)."""
    from imupipe.io.recording import recording_files

    src = cfg.input.path
    out: list[Path] = []
    if src:
        source = [Path(p) for p in src] if isinstance(src, list) else Path(src)
        out += recording_files(source, format=cfg.input.format, table=table_layout(cfg))
    if cfg.input.mapping_xml:
        out += files_of(cfg.input.mapping_xml)
    return out


def run(inputs: NoInputs, cfg: Config, out_dir: Path) -> StageResult:
    """Read and synchronise the recording; its summary (sensors, rate, samples, dropped packets)."""
    from imupipe.io.trial import summarise

    src = cfg.input.path
    if not src:
        raise ConfigError(
            "config: key 'input.path' is required (a folder of exports, a list of files or an .mvnx)"
        )
    source = [Path(p) for p in src] if isinstance(src, list) else Path(src)
    trial = read_configured(
        source,
        cfg,
        sensors=dict(cfg.input.sensors) or None,
        mapping_xml=cfg.input.mapping_xml,
        side=cfg.input.side[0],
    )
    summary = IngestSummary.from_recording(summarise(trial), sensors=len(trial.sensors))
    return StageResult(artifact=trial, summary=summary)


def log(rec: Any, trial: Any, cfg: Config) -> None:
    """The raw signals of every sensor (decimated to ``viz.raw_max_rate_hz``)."""
    from imupipe.viz.log import log_raw

    log_raw(rec, trial, max_rate_hz=cfg.viz.raw_max_rate_hz)


STAGE = Stage(
    name="ingest",
    description="Read the Xsens exports and synchronise the sensors by packet counter",
    # 2: masked rows, one sensor per segment, OpenSense frame names in the trial, other vintages and formats.
    version=2,
    sections=("input",),
    needs=(),
    inputs=NoInputs,
    summary_type=IngestSummary,
    run=run,
    log=log,
    input_files=input_files,
)
