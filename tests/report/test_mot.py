"""OpenSim .mot: the header OpenSim 4.6 reads, ISB signs, degrees; parsed back the way OpenSim's reader does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from imupipe.conventions import ISB_SIGN
from imupipe.errors import InputFormatError
from imupipe.io.opensim_mot import OPENSIM_COORDINATE, read_mot, write_mot


def test_header_and_isb_degrees(tmp_path: Path) -> None:
    t = np.arange(5) / 100.0
    seated = {"ankle": np.full(5, 0.3), "knee": np.full(5, -1.75), "hip": np.full(5, 1.6)}
    path = tmp_path / "a.mot"
    write_mot(path, t, seated)
    lines = path.read_text().splitlines()
    assert lines[1:5] == ["version=1", "nRows=5", "nColumns=4", "inDegrees=yes"]
    end = lines.index("endheader")
    assert any("ISB" in line and "degrees" in line for line in lines[:end])
    assert lines[end + 1].split("\t") == ["time", "ankle_angle_r", "knee_angle_r", "hip_flexion_r"]
    table = read_mot(path)
    assert table.metadata["inDegrees"] == "yes"
    np.testing.assert_allclose(table.column("time"), t)
    # seated: knee flexed (contract knee < 0 -> ISB flexion +), hip flexed, ankle dorsiflexed
    assert table.column(OPENSIM_COORDINATE["knee"])[0] == pytest.approx(np.degrees(1.75), abs=1e-5)
    assert table.column(OPENSIM_COORDINATE["hip"])[0] == pytest.approx(np.degrees(1.6), abs=1e-5)
    assert table.column(OPENSIM_COORDINATE["ankle"])[0] == pytest.approx(np.degrees(0.3), abs=1e-5)
    assert ISB_SIGN["knee"] == -1.0


def test_nan_and_round_trip_of_all_joints(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    t = np.arange(50) / 100.0
    q = {j: rng.normal(size=50) for j in ("ankle", "knee", "hip", "shoulder")}
    q["hip"][3] = np.nan
    write_mot(tmp_path / "b.mot", t, q)
    table = read_mot(tmp_path / "b.mot")
    for j, v in q.items():
        np.testing.assert_allclose(
            table.column(OPENSIM_COORDINATE[j]), ISB_SIGN[j] * np.degrees(v), atol=5e-7, equal_nan=True
        )


def test_bad_inputs(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="not joints"):
        write_mot(tmp_path / "c.mot", np.zeros(2), {"thigh": np.zeros(2)})
    bad = tmp_path / "d.mot"
    bad.write_text("x\nversion=1\nnRows=3\nnColumns=2\nendheader\ntime\tq\n0\t1\n")
    with pytest.raises(InputFormatError, match="nRows"):
        read_mot(bad)


def test_run_writes_a_mot_matching_angles_csv(run_dir: Path) -> None:
    if not (run_dir / "angles.csv").is_file():
        assert not (run_dir / "angles.mot").exists()
        return
    from imupipe.report.figures import read_angles_csv

    angles = read_angles_csv(run_dir / "angles.csv")
    table = read_mot(run_dir / "angles.mot")
    np.testing.assert_allclose(table.column("time"), angles["time_s"], atol=1e-6)
    for j, name in OPENSIM_COORDINATE.items():
        if name in table.labels:
            np.testing.assert_allclose(
                table.column(name), ISB_SIGN[j] * np.degrees(angles[j]), atol=1e-5, equal_nan=True
            )
