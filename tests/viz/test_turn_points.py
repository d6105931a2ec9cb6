"""A sensor's orientation is logged where it turned by more than ORIENTATION_TOLERANCE_RAD since the last row
logged: rerun shows the latest row at or before the time in view, so the view stays within the tolerance of the
fused orientation at every sample (issue 15: the fusion stage's rerun logging at a bounded cost)."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from imupipe.viz import log as vizlog
from imupipe.viz import paths
from imupipe.viz.recording import new_recording, save_recording


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between rotations given as (N, 4) quaternions in the same component order [rad]."""
    dot = np.abs(np.sum(a * b, axis=1)) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


def _walk(rng: np.random.Generator, n: int, step_rad: float) -> np.ndarray:
    """(n, 4) wxyz: a random walk of rotations, still stretches and turns, with scale noise on the norm."""
    steps = rng.normal(0.0, step_rad, (n, 3)) * (rng.random((n, 1)) < 0.5)
    rot = Rotation.identity()
    out = np.empty((n, 4))
    for i in range(n):
        rot = Rotation.from_rotvec(steps[i]) * rot
        out[i] = np.roll(rot.as_quat(), 1) * (1.0 + 0.01 * rng.random())
    return out


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 300),
    tol=st.floats(1e-4, 0.2),
    step=st.sampled_from([1e-4, 2e-3, 3e-2]),
)
def test_every_row_is_within_the_tolerance_of_the_row_logged_for_it(
    seed: int, n: int, tol: float, step: float
):
    rng = np.random.default_rng(seed)
    q = _walk(rng, n, step)
    q[rng.random(n) < 0.1] = np.nan
    keep = vizlog.turn_points(q, tol)
    finite = np.flatnonzero(np.isfinite(q).all(axis=1))
    assert np.isfinite(q[keep]).all()
    if finite.size == 0:
        assert keep.size == 0
        return
    assert keep[0] == finite[0] and keep[-1] == finite[-1]
    shown = keep[np.searchsorted(keep, finite, side="right") - 1]  # the latest row logged at or before each
    assert np.all(_angle(q[finite], q[shown]) <= tol + 1e-7)
    # and no row is logged that the one before it already showed within the tolerance (the last excepted)
    assert np.all(_angle(q[keep[1:-1]], q[keep[:-2]]) > tol - 1e-7)


def test_a_still_sensor_needs_few_rows_and_the_recording_shows_the_fusion_within_the_tolerance(
    tmp_path: Path,
):
    """Still, a 90 degree turn in 1 s, still: the recording read back, taken latest-at at every sample time, is
    within ORIENTATION_TOLERANCE_RAD (plus float32) of the fused orientation; the still stretches cost few rows."""
    rate_hz, n = 100.0, 1000
    t = np.arange(n) / rate_hz
    s = np.clip((t - 4.0) / 1.0, 0.0, 1.0)
    angle = 0.5 * math.pi * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
    noise = 2e-4 * np.random.default_rng(0).normal(size=(n, 3))  # the jitter of a fused orientation at rest
    rot = Rotation.from_rotvec(noise) * Rotation.from_rotvec(np.outer(angle, [0.0, 1.0, 0.0]))
    wxyz = np.roll(rot.as_quat(), 1, axis=1)
    fusion = SimpleNamespace(time_s=t, sensors={"00B4": SimpleNamespace(world_from_sensor_quat_wxyz=wxyz)})
    rec = new_recording("turn")
    vizlog.log_fusion(rec, fusion)
    path = tmp_path / "turn.rrd"
    save_recording(rec, path)
    from rerun.chunk import RrdReader

    frame = RrdReader(str(path)).stream().collect().reader(index=paths.TIME, contents="/**").to_pandas()
    col = f"{paths.fusion_orientation('00B4')}:Transform3D:quaternion"
    rows = frame[col].notna().to_numpy()
    got_t = frame.loc[rows, paths.TIME].to_numpy().astype("timedelta64[ns]").astype(np.int64) / 1e9
    got_xyzw = np.stack([np.concatenate(list(v)).astype(float) for v in frame.loc[rows, col]])
    assert rows.sum() < 0.4 * n  # the two still stretches (8 of 10 s) need a handful of rows
    shown = np.searchsorted(got_t, t + 1e-9, side="right") - 1
    assert shown.min() == 0
    err = _angle(np.roll(wxyz, -1, axis=1), got_xyzw[shown])
    assert err.max() <= vizlog.ORIENTATION_TOLERANCE_RAD + 1e-6
    pd.testing.assert_index_equal(pd.Index(sorted(got_t)), pd.Index(got_t))
