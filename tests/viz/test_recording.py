"""run.rrd read back: the entity tree mirrors the stages and the logged values are the data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from imupipe.viz import paths
from imupipe.viz.log import VhcPhaseSeries, log_gains, log_orbit, log_simulation, log_vhc
from imupipe.viz.recording import new_recording, save_recording
from imupipe.viz.stick import SEGMENT_FRACTIONS, stick_points


def _read(rrd: Path) -> pd.DataFrame:
    from rerun.chunk import RrdReader

    return RrdReader(str(rrd)).stream().collect().reader(index="time").to_pandas()


def _read_static(rrd: Path) -> pd.DataFrame:
    from rerun.chunk import RrdReader

    return RrdReader(str(rrd)).stream().collect().reader(index=None).to_pandas()


@pytest.fixture(scope="module")
def frame(run_dir: Path) -> pd.DataFrame:
    """The raw signals only (the whole recording joined on one index is slow to build)."""
    from rerun.chunk import RrdReader

    return (
        RrdReader(str(run_dir / "run.rrd"))
        .stream()
        .collect()
        .reader(index="time", contents="/raw/**")
        .to_pandas()
    )


@pytest.fixture(scope="module")
def entities(run_dir: Path) -> set[str]:
    from imupipe.viz.view import entity_paths

    return set(entity_paths(run_dir / "run.rrd"))


def test_raw_signals_per_sensor_match_the_trial(run_dir: Path, frame: pd.DataFrame) -> None:
    from imupipe.config import load_config
    from imupipe.io.trial import read_trial

    cfg = load_config(run_dir / "config.resolved.toml")
    trial = read_trial(cfg.input.path, rate_hz=cfg.input.rate_hz, sensors=dict(cfg.input.sensors))
    t = frame["time"].dt.total_seconds().to_numpy()
    for dev, s in trial.sensors.items():
        for kind, arr in (("acc", s.acc_in_sensor_mps2), ("gyr", s.gyr_in_sensor_rad_s)):
            col = f"{paths.raw(dev, kind)}:Scalars:scalars"
            assert col in frame.columns, col
            rows = frame[col].notna().to_numpy()
            logged = np.stack(frame.loc[rows, col].to_numpy())
            expected = np.asarray(arr)[np.searchsorted(trial.time_s, t[rows].round(6))]
            np.testing.assert_allclose(logged, expected, rtol=1e-6, atol=1e-6, equal_nan=True)


def test_entities_mirror_the_stages(run_dir: Path, entities: set[str]) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    assert any(e.startswith(paths.RAW + "/") for e in entities)
    status = {n: s["status"] for n, s in summary["stages"].items()}
    if status["fusion"] in ("ran", "cached"):
        assert any(e.endswith("/orientation") and e.startswith(paths.FUSION) for e in entities)
        assert any(e.endswith("/gating") and e.startswith(paths.FUSION) for e in entities)
    if status["angles"] in ("ran", "cached"):
        assert paths.body("recorded") in entities
        assert any(e.startswith(paths.KINEMATICS + "/") for e in entities)
    if status["vhc"] in ("ran", "cached"):
        assert paths.body("vhc") in entities
        assert any(e.startswith(paths.VHC + "/") and e.endswith("/fit") for e in entities)
    assert not summary["warnings"], summary["warnings"]


def test_log_functions_round_trip(tmp_path: Path) -> None:
    rec = new_recording("test")
    theta = np.linspace(-1.4, 0.0, 50)
    knee = 0.5 * theta + 0.1 * theta**2
    log_vhc(
        rec,
        [
            VhcPhaseSeries(
                label="sit_to_stand 1",
                time_s=np.linspace(0.0, 1.0, theta.size),
                generator="thigh",
                theta_rad=theta,
                q_rad={"knee": knee},
                coefficients={"knee": [0, 0.5, 0.1]},
            )
        ],
    )
    t = np.linspace(0, 2, 21)
    log_orbit(rec, np.sin(t), np.cos(t))
    log_gains(rec, t, np.ones((21, 3, 7)) * np.arange(7))
    log_simulation(
        rec, t, np.exp(-t), {"knee": 10 * t}, {"ankle": 0 * t, "knee": t, "hip": -t, "shoulder": 0 * t}
    )
    path = tmp_path / "x.rrd"
    save_recording(rec, path)
    static = _read_static(path)
    pts = np.stack(static[f"{paths.vhc_data('knee')}:Points2D:positions"].dropna().iloc[0])
    np.testing.assert_allclose(pts[:, 1], knee, rtol=1e-6)
    assert f"{paths.vhc_fit('knee')}:LineStrips2D:strips" in static.columns
    from rerun.chunk import RrdReader

    sim = RrdReader(str(path)).stream().collect().reader(index=paths.SIM_TIME).to_pandas()
    dist = np.stack(sim[f"{paths.sim_distance()}:Scalars:scalars"].to_numpy()).ravel()
    np.testing.assert_allclose(dist, np.exp(-t), rtol=1e-6)
    gains = RrdReader(str(path)).stream().collect().reader(index=paths.ORBIT_TIME).to_pandas()
    k1 = np.stack(gains[f"{paths.control_gain(1)}:Scalars:scalars"].to_numpy())
    np.testing.assert_allclose(k1, np.arange(7)[None, :].repeat(21, 0), rtol=1e-6)


def test_stick_figure_geometry() -> None:
    lengths = {k: v * 1.8 for k, v in SEGMENT_FRACTIONS.items()}
    upright = stick_points(np.zeros((1, 4)), lengths)[0]
    np.testing.assert_allclose(upright[:, 0], 0.0, atol=1e-12)
    assert upright[3, 2] == pytest.approx(lengths["shank"] + lengths["thigh"] + lengths["trunk"])
    assert upright[4, 2] == pytest.approx(upright[3, 2] - lengths["arm"])
    seated = stick_points(np.array([[0.3, -1.45, 0.15, 0.15]]), lengths)[0]
    assert seated[1, 0] > 0  # knee forward of the ankle
    assert seated[2, 0] < seated[1, 0]  # hip behind the knee


def test_kinematics_values_are_the_angles(run_dir: Path) -> None:
    from rerun.chunk import RrdReader

    from imupipe.report.figures import read_angles_csv

    angles = read_angles_csv(run_dir / "angles.csv")
    df = (
        RrdReader(str(run_dir / "run.rrd"))
        .stream()
        .collect()
        .reader(index="time", contents="/kinematics/**")
        .to_pandas()
    )
    for name in ("knee", "thigh"):
        col = f"{paths.kinematics(name)}:Scalars:scalars"
        logged = np.stack(df[col].to_numpy()).ravel()
        t = df["time"].dt.total_seconds().to_numpy()
        np.testing.assert_allclose(t, angles["time_s"], atol=1e-6)
        np.testing.assert_allclose(logged, angles[name], atol=1e-6)


def test_phase_portrait_levels_are_level_sets_of_the_first_integral(tmp_path: Path) -> None:
    from dynamics_cases import cart

    from imupipe.viz.log import level_set_strips, log_phase_portrait

    orbit = cart().orbit
    integral = orbit.integral
    h0 = float(integral.first_integral(orbit.theta0, orbit.thetadot0))
    scale = float(np.max(np.exp(integral.psi_series(orbit.theta)) * orbit.thetadot**2))
    strips = level_set_strips(integral, h0 + scale * np.array([-0.5, 0.0, 0.5]), integral.domain)
    assert {h for h, _ in strips} == {h0 - 0.5 * scale, h0, h0 + 0.5 * scale}
    for h, s in strips:
        np.testing.assert_allclose(integral.first_integral(s[:, 0], s[:, 1]), h, atol=1e-9 * scale)
    # the orbit's own level passes through the orbit: |thetad*| at the orbit's theta
    own = [s for h, s in strips if h == h0 and s[1, 1] > 0]
    th = orbit.theta[(orbit.theta > min(s[0, 0] for s in own)) & (orbit.theta < max(s[-1, 0] for s in own))]
    curve = np.interp(th, own[0][:, 0], own[0][:, 1])
    rate = np.interp(th, np.sort(orbit.theta), np.abs(orbit.thetadot)[np.argsort(orbit.theta)])
    np.testing.assert_allclose(curve, rate, atol=0.02 * np.abs(orbit.thetadot).max())

    rec = new_recording("portrait")
    log_phase_portrait(rec, integral, orbit.theta, orbit.thetadot, [0.05])
    path = tmp_path / "p.rrd"
    save_recording(rec, path)
    static = _read_static(path)
    logged = static[f"{paths.control_levels()}:LineStrips2D:strips"].dropna().iloc[0]
    assert len(logged) >= 9  # nine levels, two branches each where real
    line = np.stack(static[f"{paths.control_singular()}:LineStrips2D:strips"].dropna().iloc[0][0])
    np.testing.assert_allclose(line[:, 0], 0.05)
