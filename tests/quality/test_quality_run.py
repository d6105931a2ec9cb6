"""The checks in a run: a refusal is exit 2 with one line naming the sensor and the fix, the input untouched and
no orientation written; ``quality.refuse = false`` goes on with the warning in summary.json and the report; the
clean shared run reports every sensor with no warning; the config section mirrors the library."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
from pathlib import Path

import pytest
from imupipe_cli.main import main

from imupipe.config import Config, load_config
from imupipe.errors import ConfigError
from imupipe.pipeline.params import params_from
from imupipe.quality import QualityParams
from imupipe.report.markdown import _section_quality
from imupipe.report.summaries import FusionSummary
from imupipe.synth import SynthConfig, generate_trial, write_trial

sys.path.insert(0, str(Path(__file__).resolve().parent))
from quality_cases import THIGH, dominant_axis  # noqa: E402


def _reverse_column(path: Path, column: str) -> None:
    """Negate one column of an MT Manager export (a gyro axis wired the other way round)."""
    lines = path.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("PacketCounter"))
    j = lines[header].split("\t").index(column)
    for i in range(header + 1, len(lines)):
        cells = lines[i].split("\t")
        if cells[j]:
            cells[j] = repr(-float(cells[j]))
        lines[i] = "\t".join(cells)
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def broken_trial(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    cfg = SynthConfig(seed=0)
    folder = write_trial(generate_trial(cfg), tmp_path_factory.mktemp("broken") / "trial")
    column = f"Gyr_{'XYZ'[dominant_axis(cfg, 'thigh')]}"
    _reverse_column(folder / f"synth_{THIGH}.txt", column)
    return folder, column


def _sha(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.glob("*.txt"))}


def test_a_reversed_gyro_column_is_exit_2_in_one_line(
    broken_trial: tuple[Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder, column = broken_trial
    before = _sha(folder)
    config = folder / "trial.toml"
    out = tmp_path / "out"
    assert main(["run", str(config), "-o", str(out), "--stop-after", "fusion"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    assert f"sensor {THIGH} (thigh)" in err[0] and "reverse the sign of" in err[0] and column in err[0]
    assert "quality.refuse = false" in err[0]
    assert _sha(folder) == before  # the input is never modified
    assert not (out / "orientations.sto").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stages"]["fusion"]["status"] == "failed"
    assert column in summary["failed"]["fusion"]


def test_refuse_false_goes_on_with_the_warning_in_summary_and_report(
    broken_trial: tuple[Path, str], tmp_path: Path
) -> None:
    folder, column = broken_trial
    out = tmp_path / "out"
    argv = ["run", str(folder / "trial.toml"), "-o", str(out), "--stop-after", "fusion"]
    assert main([*argv, "--set", "quality.refuse=false"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    fusion = summary["stages"]["fusion"]
    assert (out / "orientations.sto").is_file()
    assert any(column in w for w in fusion["warnings"])
    assert any(w.startswith(f"fusion: sensor {THIGH} (thigh)") and column in w for w in summary["warnings"])
    assert fusion["quality"]["refusals"] == 0 and fusion["quality"]["warnings"] == len(fusion["warnings"])
    thigh = fusion["quality"]["sensors"][THIGH]["gyro_gravity"]
    assert thigh["explained_by"] == f"{column[-1].lower()} axis reversed"
    typed = (
        FusionSummary(  # the report reads the stage's summary object (issue 16), rebuilt from summary.json
            sensor_stats=fusion["sensors"],
            mode=fusion["headline"]["mode"],
            quality=fusion["quality"],
            quality_warnings=tuple(fusion["warnings"]),
        )
    )
    section = "\n".join(_section_quality(typed))
    assert "## Data quality" in section and f"- warning: sensor {THIGH} (thigh)" in section


def test_the_clean_shared_run_reports_no_quality_warning(run_dir: Path) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    fusion = summary["stages"]["fusion"]
    assert fusion["warnings"] == [] and fusion["quality"]["enabled"] is True
    assert set(fusion["quality"]["sensors"]) == set(fusion["sensors"])
    report = (run_dir / "report.md").read_text()
    assert "## Data quality" in report and "- no warning:" in report


def test_the_config_section_is_the_library_parameters(tmp_path: Path) -> None:
    cfg = Config()
    assert set(cfg.quality.model_dump()) == {f.name for f in dataclasses.fields(QualityParams)}
    assert params_from(cfg.quality, QualityParams) == QualityParams()
    bad = tmp_path / "bad.toml"
    bad.write_text('[input]\npath = "x"\n[quality]\nstill_acc_tol = 0\n')
    with pytest.raises(ConfigError, match="quality.still_acc_tol"):
        load_config(bad)
