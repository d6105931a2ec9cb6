"""How a stage of a run went, and what it found: the typed record the report reads (and ``summary.json`` holds).

The pipeline's runner fills these; the report (this package) reads them, so they live here, below the pipeline
layer. ``summary.json`` keeps the statuses as the strings they always were (:class:`StageStatus` is a ``str``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, TypeVar


class StageStatus(StrEnum):
    """How one stage went (``summary.json`` ``stages.<name>.status``)."""

    #: It ran and wrote its outputs.
    RAN = "ran"
    #: Its outputs and artifact came from the stage cache (same inputs, same config slice).
    CACHED = "cached"
    #: An ImupipeError (bad input or an impossible request): ``reason`` holds its one line.
    FAILED = "failed"
    #: An upstream stage gave nothing (it failed, was disabled or skipped).
    SKIPPED = "skipped"
    #: After ``--stop-after``.
    NOT_RUN = "not run"
    #: The config turns it off (``reason`` names the key).
    DISABLED = "disabled"

    @property
    def produced(self) -> bool:
        """Whether the stage has a result (it ran, or came from the cache)."""
        return self in (StageStatus.RAN, StageStatus.CACHED)


class Summary:
    """What a stage found, in numbers: the base of every stage's summary (:mod:`imupipe.report.summaries`).

    Subclasses are frozen dataclasses with typed fields; :meth:`headline` is the one line of numbers of the run
    table, :meth:`to_json` the stage's entry in ``summary.json`` (its key order is the report's).
    """

    def headline(self) -> dict[str, Any]:
        """The run table's numbers for this stage, in order (name -> value)."""
        return {}

    def details(self) -> dict[str, Any]:
        """The rest of the stage's ``summary.json`` entry, in order (JSON-ready)."""
        return {}

    def to_json(self) -> dict[str, Any]:
        """The stage's ``summary.json`` entry (besides status, description and reason)."""
        return {"headline": self.headline(), **self.details()}

    @property
    def warnings(self) -> tuple[str, ...]:
        """Warnings the run's summary collects (``summary.json`` ``warnings``, prefixed with the stage)."""
        return ()


S = TypeVar("S", bound=Summary)


@dataclass(frozen=True)
class StageReport:
    """One stage of a run as the report reads it.

    Attributes:
        name: Contract name (``ingest``, ``fusion``, ...).
        description: One line (the stage's).
        status: How it went.
        reason: Why it failed, was skipped, disabled or not run (empty when it ran).
        summary: What it found (None unless it ran or came from the cache).
    """

    name: str
    description: str
    status: StageStatus
    reason: str = ""
    summary: Summary | None = None

    def headline(self) -> dict[str, Any]:
        """The summary's headline; empty without a summary."""
        return self.summary.headline() if self.summary is not None else {}

    def to_json(self) -> dict[str, Any]:
        """The stage's ``summary.json`` entry: status, description, reason, then the summary's keys."""
        body = self.summary.to_json() if self.summary is not None else {}
        return {"status": self.status.value, "description": self.description, "reason": self.reason, **body}


@dataclass(frozen=True)
class RunReport:
    """The stages of one run, in order, with their typed summaries.

    Attributes:
        stages: Every stage's report, in run order.
    """

    stages: tuple[StageReport, ...]

    @classmethod
    def of(cls, stages: Sequence[StageReport] | Mapping[str, StageReport]) -> RunReport:
        """From a sequence of reports (or a name -> report mapping, in order)."""
        return cls(tuple(stages.values() if isinstance(stages, Mapping) else stages))

    def get(self, name: str) -> StageReport | None:
        """The stage called ``name``, or None."""
        return next((s for s in self.stages if s.name == name), None)

    def summary(self, name: str, kind: type[S]) -> S | None:
        """The summary of the stage ``name`` when it has one of type ``kind`` (it ran or came from the cache)."""
        s = self.get(name)
        return s.summary if s is not None and s.status.produced and isinstance(s.summary, kind) else None
