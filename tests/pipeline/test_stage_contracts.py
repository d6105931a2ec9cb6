"""Typed stage contracts (issue 16): each stage's inputs are a frozen dataclass of the artifacts it needs, its
summary a typed record whose ``to_json()`` is its ``summary.json`` entry, its status a StageStatus; a library
that cannot be imported is an internal error, never a status."""

from __future__ import annotations

import dataclasses
import json
import pickle
from pathlib import Path

import pytest

from imupipe.pipeline import STAGE_NAMES, stages
from imupipe.pipeline.base import NoInputs, Stage, StageResult, input_fields
from imupipe.report.status import StageReport, StageStatus, Summary


def test_every_stage_declares_typed_inputs_matching_what_it_needs() -> None:
    for stage in stages():
        assert dataclasses.is_dataclass(stage.inputs) and stage.inputs.__dataclass_params__.frozen  # type: ignore[attr-defined]
        required, optional = input_fields(stage.inputs)
        assert set(required) == {*stage.needs, *stage.run_inputs}, stage.name
        assert set(optional) == set(stage.optional), stage.name
        assert issubclass(stage.summary_type, Summary) and dataclasses.is_dataclass(stage.summary_type)
        assert not hasattr(stage, "library")  # no "not yet available" mechanism left


def test_a_stage_whose_inputs_do_not_match_its_needs_is_refused_when_declared() -> None:
    def run(inputs: object, cfg: object, out: Path) -> StageResult:  # never called
        raise AssertionError

    with pytest.raises(TypeError, match="NoInputs has fields"):
        Stage("x", "x", 1, (), ("ingest",), NoInputs, Summary, run)  # type: ignore[arg-type]


def test_make_inputs_passes_needs_and_optional_ones_that_ran() -> None:
    interaction = next(s for s in stages() if s.name == "interaction")
    got = interaction.make_inputs({"angles": 1, "motion": 2, "model": 3, "ingest": 4})
    assert (got.angles, got.motion, got.model, got.simulation) == (1, 2, 3, None)
    got = interaction.make_inputs({"angles": 1, "motion": 2, "model": 3, "simulation": 5})
    assert got.simulation == 5
    with pytest.raises(TypeError):  # a missing need is a bug of the runner, not a status
        interaction.make_inputs({"angles": 1})


def test_statuses_are_the_strings_summary_json_always_had(run_dir: Path) -> None:
    assert {s.value for s in StageStatus} == {"ran", "cached", "failed", "skipped", "not run", "disabled"}
    assert json.dumps({"s": StageStatus.NOT_RUN}) == '{"s": "not run"}' and f"{StageStatus.RAN}" == "ran"
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["missing"] == []
    for name, entry in summary["stages"].items():
        assert type(entry["status"]) is str and StageStatus(entry["status"]) in StageStatus, name


def test_summary_json_is_written_from_the_cached_typed_summaries(run_dir: Path) -> None:
    """Second path to the same numbers: each cached stage's pickled summary, turned into JSON, is its entry."""
    summary = json.loads((run_dir / "summary.json").read_text())
    checked = 0
    for name in STAGE_NAMES:
        pkl = run_dir / ".cache" / f"{name}.pkl"
        if not pkl.is_file():
            continue
        with open(pkl, "rb") as fh:
            pickle.load(fh)  # the artifact
            typed = pickle.load(fh)
        entry = dict(summary["stages"][name])
        for key in ("status", "description", "reason"):
            entry.pop(key)
        assert isinstance(typed, Summary)
        assert json.loads(json.dumps(typed.to_json(), allow_nan=False)) == entry, name
        checked += 1
    assert checked >= 7  # ingest ... vhc, model, interaction (control disabled, simulation skipped)


def test_the_report_says_which_stages_have_no_result(run_dir: Path) -> None:
    """The shared run disables control (so simulation is skipped): the report says so under the stage table
    instead of "Every stage ran."."""
    text = (run_dir / "report.md").read_text()
    assert "Stages without a result: control (disabled), simulation (skipped)." in text
    assert "Every stage ran." not in text and "not yet available" not in text


def test_a_report_of_a_stage_without_summary_has_no_headline() -> None:
    report = StageReport("control", "d", StageStatus.DISABLED, "control.enabled = false")
    assert report.headline() == {}
    assert report.to_json() == {"status": "disabled", "description": "d", "reason": "control.enabled = false"}


def test_an_import_error_in_a_stage_is_an_internal_error_with_its_traceback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A library that cannot be imported is a broken installation: ``imupipe run`` exits 1 with the traceback,
    it never reports the stage as "not yet available" and exits 0."""
    from imupipe_cli.main import main

    from imupipe.io import recording

    def broken(*args: object, **kwargs: object) -> object:
        raise ImportError("No module named 'pyarrow'")

    monkeypatch.setattr(recording, "read_recording", broken)
    demo = Path(__file__).resolve().parents[2] / "configs" / "demo.toml"
    code = main(["run", str(demo), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1
    assert "Traceback" in err and "ImportError: No module named 'pyarrow'" in err and "internal error" in err
    assert "not yet available" not in err
