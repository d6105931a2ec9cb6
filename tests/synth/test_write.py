"""Writing a trial: MT Manager exports readable by imupipe.io, contract truth files, trial.toml, the demo."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from imupipe.io.mvnx import read_mvnx
from imupipe.io.trial import read_trial
from imupipe.io.xsens_text import read_export
from imupipe.synth import SynthConfig, generate_trial, synthesize, write_trial

DEMO = Path(__file__).resolve().parents[2] / "datasets" / "demo"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    trial = generate_trial(SynthConfig(seed=4, n_repetitions=2, counter_start=65300))
    out = write_trial(trial, tmp_path_factory.mktemp("synth"), mvnx=True)
    return trial, out


def test_exports_round_trip_through_read_trial(written):
    trial, out = written
    synced = read_trial(out)
    assert synced.rate_hz == trial.rate_hz and synced.global_frame == "NWU"
    np.testing.assert_array_equal(synced.counter, trial.counter[trial.common])
    np.testing.assert_allclose(synced.time_s, trial.time_s[trial.common], atol=1e-9)
    for dev, s in trial.sensors.items():
        got = synced.sensors[dev]
        kept = s.kept[trial.common]
        np.testing.assert_array_equal(got.valid, kept)
        np.testing.assert_allclose(
            got.acc_in_sensor_mps2[kept], s.acc_in_sensor_mps2[trial.common][kept], atol=1e-6
        )
        np.testing.assert_allclose(
            got.gyr_in_sensor_rad_s[kept], s.gyr_in_sensor_rad_s[trial.common][kept], atol=1e-6
        )
        assert np.isnan(got.gyr_in_sensor_rad_s[~kept]).all()


def test_files_hold_only_kept_rows_with_wrapping_counter(written):
    trial, out = written
    for dev, s in trial.sensors.items():
        rec = read_export(out / f"synth_{dev}.txt")
        assert rec.device_id == dev and rec.rate_hz == trial.rate_hz
        assert rec.n_rows == s.kept.sum()
        np.testing.assert_array_equal(rec.counter, trial.counter[s.kept])
        assert np.any(np.diff(rec.counter_raw) < 0)  # wrapped past 65535
        assert rec.counter_raw.max() <= 65535


def test_truth_files_follow_the_contract(written):
    trial, out = written
    angles = pd.read_csv(out / "truth" / "angles.csv")
    assert list(angles.columns) == [
        "time_s",
        "ankle",
        "knee",
        "hip",
        "shoulder",
        "shank",
        "thigh",
        "trunk",
        "arm",
    ]
    assert angles["time_s"].iloc[0] == 0.0 and len(angles) == trial.common.sum()
    np.testing.assert_allclose(angles[["ankle", "knee", "hip", "shoulder"]], trial.q[trial.common], atol=1e-6)
    np.testing.assert_allclose(angles["thigh"], angles["ankle"] + angles["knee"], atol=3e-7)
    truth = json.loads((out / "truth" / "truth.json").read_text())
    assert [set(p) for p in truth["phases"]] == [{"kind", "start_s", "end_s"}] * 4
    assert truth["generator"] == "thigh" and truth["seed"] == 4
    for ph in truth["vhc"]["phases"]:
        assert set(ph["coefficients"]) == {"ankle", "knee", "hip", "shoulder"}
        inside = (angles["time_s"] >= ph["start_s"]) & (angles["time_s"] <= ph["end_s"])
        theta = angles.loc[inside, "thigh"].to_numpy()
        lo, hi = ph["theta_range"]
        assert lo - 1e-6 <= theta.min() and theta.max() <= hi + 1e-6
        for joint, c in ph["coefficients"].items():
            np.testing.assert_allclose(
                np.polynomial.polynomial.polyval(theta, c), angles.loc[inside, joint], atol=2e-6
            )
    for dev, s in truth["sensors"].items():
        np.testing.assert_allclose(
            s["sensor_from_segment_quat_wxyz"], trial.sensors[dev].sensor_from_segment_quat_wxyz
        )
    assert set(truth["segment_lengths_m"]) == {"shank", "thigh", "trunk", "arm"}
    assert -np.pi <= truth["heading_rad"] <= np.pi


def test_trial_toml_runs_the_pipeline_input(written):
    trial, out = written
    cfg = tomllib.loads((out / "trial.toml").read_text())
    assert cfg["input"]["rate_hz"] == 100.0
    assert cfg["input"]["sensors"] == {dev: s.segment for dev, s in trial.sensors.items()}
    assert (out / cfg["input"]["path"]).resolve() == out.resolve()


def test_mvnx_holds_the_true_motion(written):
    trial, out = written
    data = read_mvnx(out / "synth.mvnx")
    assert data.frame_rate_hz == trial.rate_hz and data.n_frames == trial.common.sum()
    knee_flexion_deg = data.data["jointAngle"][:, 3 * 1 + 2]
    np.testing.assert_allclose(knee_flexion_deg, -np.degrees(trial.q[trial.common, 1]), atol=1e-9)
    np.testing.assert_allclose(
        data.data["orientation"][:, :4], trial.world_from_segment_quat_wxyz["shank"][trial.common]
    )


def test_synthesize_is_deterministic_per_seed(tmp_path):
    cfg = SynthConfig(n_repetitions=1)
    a = synthesize(tmp_path / "a", seed=7, config=cfg)
    b = synthesize(tmp_path / "b", seed=7, config=cfg)
    c = synthesize(tmp_path / "c", seed=8, config=cfg)
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert len(files) == 7
    for rel in files:
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel
    assert (a / "truth" / "angles.csv").read_bytes() != (c / "truth" / "angles.csv").read_bytes()


def test_bundled_demo_is_small_and_regenerates_identically(tmp_path):
    files = sorted(p.relative_to(DEMO) for p in DEMO.rglob("*") if p.is_file() and p.name != "README.md")
    assert sum((DEMO / f).stat().st_size for f in files) < 3_000_000
    fresh = synthesize(tmp_path / "demo", seed=0)
    fresh_files = sorted(p.relative_to(fresh) for p in fresh.rglob("*") if p.is_file())
    assert files == fresh_files
    # Numerically identical (tolerances of the written precision, so another BLAS may differ in the last digit).
    for rel in files:
        old, new = DEMO / rel, fresh / rel
        if rel.suffix == ".txt":
            a, b = read_export(old), read_export(new)
            np.testing.assert_array_equal(a.counter, b.counter)
            assert a.columns == b.columns
            for col in a.columns[2:]:
                np.testing.assert_allclose(a.data[col], b.data[col], atol=2.1e-6, err_msg=f"{rel}:{col}")
        elif rel.suffix == ".csv":
            np.testing.assert_allclose(pd.read_csv(old), pd.read_csv(new), atol=2.1e-7, err_msg=str(rel))
        elif rel.suffix == ".json":
            _assert_json_close(json.loads(old.read_text()), json.loads(new.read_text()), str(rel))
        else:
            assert old.read_text() == new.read_text(), rel
    truth = json.loads((DEMO / "truth" / "truth.json").read_text())
    assert len(truth["sensors"]) == 4 and truth["rate_hz"] == 100.0
    span = truth["phases"][-1]["end_s"]
    assert 30.0 < span < 60.0


def _assert_json_close(a, b, where):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), where
        for k in a:
            _assert_json_close(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_json_close(x, y, f"{where}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert b == pytest.approx(a, rel=1e-9, abs=1e-12), where
    else:
        assert a == b, where


def test_angles_frame_matches_written_csv(written):
    trial, out = written
    frame = trial.angles_frame()
    np.testing.assert_allclose(pd.read_csv(out / "truth" / "angles.csv"), frame, atol=1e-7)
    np.testing.assert_allclose(
        frame["arm"], frame[["ankle", "knee", "hip", "shoulder"]].sum(axis=1), atol=1e-12
    )
