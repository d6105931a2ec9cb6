"""The interaction stage in run.rrd: balance series, the beta sweep and the admittance loop, read back."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np

from imupipe.balance.assisted import AssistTrack
from imupipe.balance.interaction import BalanceTrack, InteractionArtifact
from imupipe.viz import paths
from imupipe.viz.interaction import log_interaction
from imupipe.viz.recording import new_recording, save_recording


def _frame(rrd: Path, index: str, contents: str = "/**") -> object:
    from rerun.chunk import RrdReader

    return RrdReader(str(rrd)).stream().collect().reader(index=index, contents=contents).to_pandas()


def _col(df: object, entity: str) -> np.ndarray:
    return np.stack(df[f"{entity}:Scalars:scalars"].dropna().to_numpy())  # type: ignore[index]


def _track(t: np.ndarray, shift: float) -> BalanceTrack:
    zmp = 0.1 * np.sin(t) + shift
    seat = t < 0.5
    return BalanceTrack(
        t,
        0.05 * np.cos(t),
        zmp,
        zmp + 0.001,
        np.where(seat, -0.6, -0.06),
        np.full(t.size, 0.2),
        np.minimum(zmp - np.where(seat, -0.6, -0.06), 0.2 - zmp),
        seat,
        0.02,
    )


def test_log_interaction_round_trip(tmp_path: Path) -> None:
    t = np.linspace(0.0, 2.0, 41)
    rec_track, sim_track = _track(t, 0.0), _track(t[:30], 0.15)
    rows = tuple(
        {
            "beta": b,
            "tracking_rms_deg": 1 + b,
            "interaction_rms_nm": 10 * b,
            "corrective_rms_nm": 5 * b,
            "zmp_margin_min_m": None if b == 0.5 else -b,
        }
        for b in (0.0, 0.5, 1.0)
    )
    dq = np.outer(t, [1.0, 2.0, 3.0, 4.0])
    assist = AssistTrack(t, ("ankle", "knee", "hip", "shoulder"), dq, -dq, 2 * dq)
    art = InteractionArtifact({}, {}, {}, rec_track, sim_track, rows, assist)
    rec = new_recording("test")
    log_interaction(rec, art)
    path = tmp_path / "x.rrd"
    save_recording(rec, path)

    df = _frame(path, paths.TIME, "/balance/**")
    np.testing.assert_allclose(
        _col(df, paths.balance("recorded", "margin")).ravel(), rec_track.margin_m, rtol=1e-6
    )
    zmp = _col(df, paths.balance("recorded", "zmp"))
    np.testing.assert_allclose(zmp[:, 0], rec_track.zmp_x_m, atol=1e-9)
    np.testing.assert_allclose(zmp[:, 1], rec_track.zmp_cart_table_x_m, atol=1e-9)
    support = _col(df, paths.balance("recorded", "support"))
    assert support[0, 0] == -0.6 and support[-1, 0] == -0.06  # the seat widens the polygon while on it
    risk = _col(df, paths.balance("recorded", "risk")).ravel()
    np.testing.assert_array_equal(risk, (rec_track.margin_m < 0.02).astype(float))

    sim = _frame(path, paths.SIM_TIME, "/balance/**")
    np.testing.assert_allclose(
        _col(sim, paths.balance("simulated", "com")).ravel(), sim_track.com_x_m, rtol=1e-6
    )
    assert len(sim) == 30

    beta = _frame(path, paths.BETA, "/interaction/beta/**")
    assert beta[paths.BETA].tolist() == [0, 500, 1000]
    np.testing.assert_allclose(_col(beta, paths.beta_metric("tracking_rms_deg")).ravel(), [1.0, 1.5, 2.0])
    margin = np.stack(beta[f"{paths.beta_metric('zmp_margin_min_m')}:Scalars:scalars"].to_numpy()).ravel()
    assert margin[0] == 0.0 and np.isnan(margin[1]) and margin[2] == -1.0  # None (no margin) as NaN

    loop = _frame(path, paths.ASSIST_TIME, "/interaction/assist/**")
    np.testing.assert_allclose(_col(loop, paths.assist("dq", "hip")).ravel(), 3 * t, rtol=1e-6)
    np.testing.assert_allclose(_col(loop, paths.assist("wearer", "knee")).ravel(), 4 * t, rtol=1e-6)


def test_the_run_records_the_interaction_stage(run_dir: Path) -> None:
    """The shared run (no simulation): recorded balance equals the stage's artifact; the sweep is there."""
    art = pickle.loads((run_dir / ".cache" / "interaction.pkl").read_bytes())
    df = _frame(run_dir / "run.rrd", paths.TIME, "/balance/**")
    margin = _col(df, paths.balance("recorded", "margin")).ravel()
    np.testing.assert_allclose(margin, art.recorded.margin_m, rtol=1e-6, equal_nan=True)
    doc = json.loads((run_dir / "balance.json").read_text())
    assert abs(np.nanmin(margin) - doc["zmp_margin_min_m"]) < 1e-9
    from imupipe.viz.view import entity_paths

    entities = set(entity_paths(run_dir / "run.rrd"))
    assert paths.balance("recorded", "zmp") in entities
    assert paths.beta_metric("tracking_rms_deg") in entities
    assert not any(e.startswith(f"{paths.BALANCE}/simulated") for e in entities)  # control disabled
    beta = _frame(run_dir / "run.rrd", paths.BETA, "/interaction/beta/**")
    rows = json.loads((run_dir / "transparency.json").read_text())["rows"]
    np.testing.assert_allclose(
        _col(beta, paths.beta_metric("tracking_rms_deg")).ravel(),
        [r["tracking_rms_deg"] for r in rows],
        rtol=1e-9,
    )
