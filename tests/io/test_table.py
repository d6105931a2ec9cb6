"""Column-mapped tables: the example config on its fixture, one file per sensor, counter columns, a real Movella DOT
export read as a table, units and signs, and every error naming its file (and line/column or config key)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from format_fixtures import vendor_table
from imupipe_cli.main import main
from xsens_fixture_paths import MOVELLA_DOT, one_line

from imupipe.config import load_config
from imupipe.errors import InputFormatError
from imupipe.io.recording import read_recording
from imupipe.io.table import read_table
from imupipe.io.table_layout import TableLayout, TableSensor, layout_from_mapping
from imupipe.io.trial import read_trial, summarise
from imupipe.io.xsens_text import read_export

ROOT = Path(__file__).resolve().parents[2]
DEMO_SENSORS = {"00B4A1C2": "shank", "00B4A1D7": "thigh", "00B4A1E3": "trunk", "00B4A1F0": "arm"}
EXCERPT = ROOT / "tests" / "fixtures" / "table" / "lab_export_excerpt.csv"
XYZ = ("x", "y", "z")


def test_example_config_reads_its_fixture_as_the_demo_trial(tmp_path):
    """configs/lab_table.toml on the stored excerpt gives the demo's first 150 samples (9 significant digits), and
    the excerpt is what format_fixtures writes from datasets/demo."""
    demo = read_trial(ROOT / "datasets" / "demo", sensors=DEMO_SENSORS)
    regenerated = vendor_table(demo, tmp_path / "x.csv", rows=150, digits=9)
    assert regenerated.read_bytes() == EXCERPT.read_bytes()
    cfg = load_config(ROOT / "configs" / "lab_table.toml")
    table = read_recording(
        cfg.input.path, format=cfg.input.format, table=layout_from_mapping(cfg.input.table.model_dump()),
        sensors=cfg.input.sensors,
    )  # fmt: skip
    assert table.rate_hz == 100.0 and table.n_samples == 150
    for k, (dev, segment) in enumerate(DEMO_SENSORS.items(), start=1):
        got, ref = table.sensors[f"imu{k}"], demo.sensors[dev]
        assert table.sensor_of_segment(segment) == f"imu{k}"
        np.testing.assert_array_equal(got.valid, ref.valid[:150])
        for attr in (
            "acc_in_sensor_mps2",
            "gyr_in_sensor_rad_s",
            "mag_in_sensor_au",
            "global_from_sensor_quat_wxyz",
        ):
            np.testing.assert_allclose(getattr(got, attr), getattr(ref, attr)[:150], rtol=1e-8, atol=1e-9)


def test_one_file_per_sensor_time_in_ms_starting_apart(tmp_path):
    rate = 50.0
    for name, start in (("a", 0), ("b", 7)):
        k = np.arange(start, start + 100)
        rows = "".join(f"{1000.0 * kk / rate + 1e3},{kk},{-kk},{2 * kk}\n" for kk in k)
        (tmp_path / f"{name}.csv").write_text("t_ms,gx,gy,gz\n" + rows)
    layout = TableLayout(
        sensors=tuple(TableSensor(n, file=f"{n}.csv", gyr=("gx", "gy", "gz"), gyr_sign=(1, 1, -1)) for n in "ab"),
        time_column="t_ms", time_unit="ms",
    )  # fmt: skip
    trial = read_recording(tmp_path, table=layout)
    assert trial.rate_hz == rate and trial.n_samples == 93 and trial.counter[0] == 7  # the common span
    np.testing.assert_array_equal(trial.sensors["a"].gyr_in_sensor_rad_s[0], [7, -7, -14])
    np.testing.assert_array_equal(trial.sensors["b"].gyr_in_sensor_rad_s[0], [7, -7, -14])
    assert all(r.timing["jitter_max_s"] < 1e-9 for r in trial.reports)


def test_time_jitter_is_reported_and_rate_measured(tmp_path):
    rng = np.random.default_rng(4)
    t = np.arange(500) / 148.148 + rng.uniform(-0.2, 0.2, 500) / 148.148  # Delsys-like rate, 20 % jitter
    rows = "".join(f"{tt:.9f},0,0,1\n" for tt in t)
    (tmp_path / "j.csv").write_text("time,ax,ay,az\n" + rows)
    layout = TableLayout(
        sensors=(TableSensor("s", acc=("ax", "ay", "az"), acc_sign=(1, 1, 1)),), acc_unit="g"
    )
    trial = read_recording(tmp_path / "j.csv", table=layout)
    assert trial.rate_hz == pytest.approx(148.148, rel=2e-4) and trial.n_samples == 500
    jitter = summarise(trial)["rate_jitter_max_s"]
    assert 0.1 / 148.148 < jitter < 0.25 / 148.148
    np.testing.assert_allclose(trial.sensors["s"].acc_in_sensor_mps2[:, 2], 9.80665)


def test_counter_column_needs_a_rate(tmp_path):
    (tmp_path / "c.tsv").write_text("n\tax\tay\taz\n0\t1\t2\t3\n1\t1\t2\t3\n3\t1\t2\t3\n")
    layout = TableLayout(
        sensors=(TableSensor("s", acc=("ax", "ay", "az")),), time_column="", counter_column="n"
    )
    trial = read_recording(tmp_path / "c.tsv", table=layout, rate_hz=10.0)
    assert trial.n_samples == 4 and trial.reports[0].dropped_packets == 1 and trial.rate_source == "config"
    with pytest.raises(InputFormatError, match="sample rate") as info:
        read_recording(tmp_path / "c.tsv", table=layout)
    assert "c.tsv" in str(info.value)


def test_movella_dot_export_read_as_a_table_agrees_with_the_export_reader():
    layout = TableLayout(
        sensors=(TableSensor("dot", acc=tuple(f"Acc_{a}" for a in "XYZ"), gyr=tuple(f"Gyr_{a}" for a in "XYZ")),),
        time_column="SampleTimeFine", time_unit="us", skip_rows=6, gyr_unit="deg/s",
    )  # fmt: skip
    (rec,) = read_table(MOVELLA_DOT, layout)
    export = read_export(MOVELLA_DOT)
    assert rec.rate_hz == 120.0 and rec.counter.tolist() == list(range(20))
    np.testing.assert_allclose(rec.gyr_in_sensor_rad_s, export.gyr_in_sensor_rad_s, rtol=1e-15)
    np.testing.assert_allclose(rec.acc_in_sensor_mps2, export.acc_in_sensor_mps2, rtol=1e-15)


def test_cut_last_line_and_impossible_value(tmp_path):
    body = "".join(f"{k / 100:.2f},0.000100,0.000200,0.000300\n" for k in range(30))
    body = body.replace("0.10,0.000100", "0.10,inf", 1)
    p = tmp_path / "cut.csv"
    p.write_text("time,gx,gy,gz\n" + body + "0.30,0.000100,0.0002")
    layout = TableLayout(sensors=(TableSensor("s", gyr=("gx", "gy", "gz")),))
    trial = read_recording(p, table=layout)
    assert trial.n_samples == 30 and trial.reports[0].masked_rows == 1 and not trial.sensors["s"].valid[10]
    assert any("line 32" in w and "cut" in w for w in trial.warnings)
    assert any("line 12" in w and "gx = inf" in w for w in trial.warnings)


GOOD = "time,ax,ay,az\n0.00,1,2,3\n0.01,1,2,3\n0.02,1,2,3\n"
LAYOUT = TableLayout(sensors=(TableSensor("s", acc=("ax", "ay", "az")),))


@pytest.mark.parametrize(
    ("text", "layout", "expected"),
    [
        (GOOD.replace("ay", "AY"), LAYOUT, "line 1: no column 'ay'"),
        (GOOD.replace("0.01,1,2", "0.01,1,x2"), LAYOUT, "line 3, column ay: 'x2' is not a number"),
        (GOOD.replace("0.02", "0.005"), LAYOUT, "line 4: time does not increase"),
        (GOOD.replace("0.01,1,2,3", "0.01,1,2"), LAYOUT, "line 3: 3 comma-separated fields, expected 4"),
        ("time,ax,ay,az\n0.00,,,\n0.01,,,\n", LAYOUT, "sensor s: every row of its columns"),
        ("", LAYOUT, "empty file"),
        (GOOD, dataclasses.replace(LAYOUT, skip_rows=9), "fewer lines than input.table.skip_rows"),
        (GOOD, dataclasses.replace(LAYOUT, acc_unit="furlong/s^2"), "input.table.acc_unit"),
        (
            GOOD,
            TableLayout(sensors=(TableSensor("s", acc=("ax", "ay")),)),
            "input.table.sensors.s.acc: expected 3",
        ),
        (
            GOOD,
            TableLayout(sensors=(TableSensor("s", acc=("ax", "ay", "az"), acc_sign=(1, 2, 1)),)),
            "acc_sign",
        ),
        (GOOD, TableLayout(sensors=(TableSensor("s"),)), "input.table.sensors.s: no columns"),
        (GOOD, TableLayout(), "input.table.sensors: no sensor"),
        (GOOD, dataclasses.replace(LAYOUT, delimiter=",", decimal=","), "both ','"),
    ],
)
def test_errors_name_the_file_or_key(tmp_path, text, layout, expected):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputFormatError) as info:
        read_table(p, layout)
    message = str(info.value)
    assert one_line(message) and expected in message
    assert str(p) in message or "input.table" in message


def test_samples_between_the_slots_of_the_given_rate(tmp_path):
    p = tmp_path / "irregular.csv"
    p.write_text(GOOD + "0.035,1,2,3\n")
    with pytest.raises(InputFormatError) as info:
        read_table(p, LAYOUT, rate_hz=100.0)
    assert (
        "line 5" in str(info.value)
        and "too irregular for one rate" in str(info.value)
        and str(p) in str(info.value)
    )


def test_sensor_file_in_a_folder(tmp_path):
    with pytest.raises(InputFormatError, match="name the sensor's file"):
        read_table(tmp_path, LAYOUT)
    layout = TableLayout(sensors=(TableSensor("s", file="nope.csv", acc=XYZ),))
    with pytest.raises(InputFormatError, match="nope.csv"):
        read_table(tmp_path, layout)


def test_example_config_runs_its_ingest_from_the_command_line(tmp_path):
    out = tmp_path / "out"
    assert (
        main(["run", str(ROOT / "configs" / "lab_table.toml"), "-o", str(out), "--stop-after", "ingest"]) == 0
    )
    ingest = json.loads((out / "summary.json").read_text())["stages"]["ingest"]
    assert ingest["rate_source"] == "time column" and ingest["n_sensors"] == 4 and ingest["masked_rows"] == 0
    assert {s["device_id_source"] for s in ingest["sensors"]} == {"table"}
    assert {s["segment"] for s in ingest["sensors"]} == {"shank", "thigh", "trunk", "arm"}


def test_table_format_without_columns_is_refused():
    with pytest.raises(InputFormatError, match="input.table.sensors"):
        read_recording(EXCERPT, format="table")


def _quat_table(tmp_path: Path, bad_rows: int) -> Path:
    rows = ["time,qw,qx,qy,qz"]
    for k in range(20):
        w = 3.0 if k < bad_rows else 1.0  # norm 3: not a rotation
        rows.append(f"{k / 100:.2f},{w},0,0,0")
    p = tmp_path / "quat.csv"
    p.write_text("\n".join(rows) + "\n")
    return p


QUAT_LAYOUT = TableLayout(sensors=(TableSensor("s", quat_wxyz=("qw", "qx", "qy", "qz")),))


def test_orientation_rows_that_are_not_rotations_are_masked_until_they_are_half(tmp_path):
    (rec,) = read_table(_quat_table(tmp_path, 3), QUAT_LAYOUT)
    assert rec.masked_rows.tolist() == [0, 1, 2] and np.isnan(rec.global_from_sensor_quat_wxyz[:3]).all()
    p = _quat_table(tmp_path, 10)  # 10 of 20: the columns are not quaternions
    with pytest.raises(InputFormatError) as err:
        read_table(p, QUAT_LAYOUT)
    msg = str(err.value)
    assert one_line(msg)
    assert msg == f"{p}: line 2: sensor s: columns qw, qx, qy, qz are not a unit quaternion (10 of 20 rows)"
