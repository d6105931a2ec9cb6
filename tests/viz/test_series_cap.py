"""Long per-sample series are logged at every k-th sample, at most MAX_SERIES_ROWS rows (issue 15: a 60-minute
recording in full cost ~0.9 GB of memory); short ones, and rows already chosen to draw a line, in full."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from imupipe.viz import log as vizlog
from imupipe.viz import paths
from imupipe.viz.recording import new_recording, save_recording


def _read(rrd: Path, contents: str) -> pd.DataFrame:
    from rerun.chunk import RrdReader

    return RrdReader(str(rrd)).stream().collect().reader(index=paths.TIME, contents=contents).to_pandas()


@given(st.integers(0, 10**7), st.integers(1, 10**6))
def test_the_step_is_the_smallest_that_keeps_the_cap(n: int, cap: int) -> None:
    k = vizlog.series_step(n, cap)
    assert k >= 1 and math.ceil(n / k) <= cap  # rows logged: indices 0, k, 2k, ... < n
    if k > 1:
        assert math.ceil(n / (k - 1)) > cap  # one step less would log too many
    if n <= cap:
        assert k == 1


@pytest.mark.parametrize("n", [80, 100, 101, 1000])
def test_a_long_series_is_logged_at_every_kth_sample(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, n: int):
    monkeypatch.setattr(vizlog, "MAX_SERIES_ROWS", 100)
    t = np.arange(n) * 0.01
    values = np.column_stack([np.sin(t), np.cos(3 * t), t])
    rec = new_recording("cap")
    vizlog._scalars(rec, "/raw/s/acc", t, values, ["x", "y", "z"])
    vizlog._scalars(rec, "/fusion/s/gating", t, values[:, :2], ["acc", "mag"], every_row=True)
    path = tmp_path / "cap.rrd"
    save_recording(rec, path)
    frame = _read(path, "/**")
    k = 1 if n <= 100 else math.ceil(n / 100)
    col = "/raw/s/acc:Scalars:scalars"
    rows = frame[col].notna().to_numpy()
    assert rows.sum() == len(range(0, n, k)) <= 100
    np.testing.assert_allclose(np.stack(frame.loc[rows, col].to_numpy()), values[::k], rtol=1e-12)
    got_t = frame.loc[rows, paths.TIME].to_numpy().astype("timedelta64[ns]").astype(np.int64) / 1e9
    np.testing.assert_allclose(got_t, t[::k], atol=1e-9)
    assert frame["/fusion/s/gating:Scalars:scalars"].notna().sum() == n  # every row given


def test_the_orientation_and_the_stick_figure_keep_the_cap(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    from types import SimpleNamespace

    monkeypatch.setattr(vizlog, "MAX_SERIES_ROWS", 50)
    n = 230
    t = np.arange(n) * 0.01
    q = np.column_stack([np.cos(t / 2), np.sin(t / 2), 0 * t, 0 * t])
    q[7] = np.nan  # a sample without orientation stays out, the stride still counts it
    sensor = SimpleNamespace(world_from_sensor_quat_wxyz=q)
    fusion = SimpleNamespace(time_s=t, sensors={"00B4": sensor})
    angles = SimpleNamespace(
        time_s=t,
        available=["trunk", "thigh"],
        q={"trunk": 0.1 * t, "thigh": -0.2 * t, "shank": 0 * t, "arm": 0 * t},
    )
    rec = new_recording("cap2")
    vizlog.log_fusion(rec, fusion)
    vizlog.log_angles(rec, angles)
    path = tmp_path / "cap2.rrd"
    save_recording(rec, path)
    frame = _read(path, "/**")
    k = math.ceil(n / 50)
    quat = f"{paths.fusion_orientation('00B4')}:Transform3D:quaternion"
    assert frame[quat].notna().sum() == len(range(0, n, k))  # index 7 is not a multiple of k = 5
    body = f"{paths.body('recorded')}:LineStrips3D:strips"
    assert frame[body].notna().sum() == len(range(0, n, k))
    trunk = f"{paths.kinematics('trunk')}:Scalars:scalars"
    got = np.concatenate(frame.loc[frame[trunk].notna(), trunk].to_numpy())
    np.testing.assert_allclose(got, 0.1 * t[::k], rtol=1e-12)
