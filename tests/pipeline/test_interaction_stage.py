"""The interaction stage: seat support in the run, the simulated block (replayed, diverged, absent), the
admittance loop and the beta sweep, reproducibility."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from imupipe.balance.interaction import InteractionArtifact, interaction_documents
from imupipe.config import Config, load_config
from imupipe.conventions import JOINTS
from imupipe.pipeline._09_interaction import InteractionInputs, run, settings
from imupipe.pipeline.artifacts import SimulationArtifact


def write_interaction(
    model: object, angles: object, motion: object, cfg: Config, out: Path, **kwargs: object
) -> InteractionArtifact:
    """The interaction stage's documents (the library call the stage makes)."""
    return interaction_documents(model, angles, motion.phases, settings(cfg), **kwargs)  # type: ignore[arg-type,attr-defined]


@pytest.fixture(scope="module")
def artifacts(run_dir: Path) -> tuple:
    def load(name: str) -> object:
        return pickle.loads((run_dir / ".cache" / f"{name}.pkl").read_bytes())

    return load("model"), load("angles"), load("motion")


@pytest.fixture(scope="module")
def cfg(run_dir: Path) -> Config:
    return load_config(run_dir / "config.resolved.toml")


def test_seat_counts_until_seat_off_and_from_seat_on(run_dir: Path) -> None:
    bal = json.loads((run_dir / "balance.json").read_text())
    phases = json.loads((run_dir / "phases.json").read_text())["phases"]
    seat = bal["seat"]
    rises = [p for p in phases if p["kind"] == "sit_to_stand"]
    falls = [p for p in phases if p["kind"] == "stand_to_sit"]
    assert len(seat["seat_off_s"]) == len(rises) and len(seat["seat_on_s"]) == len(falls)
    for p, off in zip(rises, seat["seat_off_s"], strict=True):
        assert p["start_s"] < off < p["end_s"]  # the hip leaves the seat during the rise, not at its start
        # still on the seat: no falling risk between the start of the rise and seat-off
        assert not any(
            iv["start_s"] < off and iv["end_s"] > p["start_s"] for iv in bal["falling_risk_intervals"]
        )
    for p, on in zip(falls, seat["seat_on_s"], strict=True):
        assert p["start_s"] < on < p["end_s"]
        assert not any(
            iv["end_s"] > on and iv["start_s"] < p["end_s"] for iv in bal["falling_risk_intervals"]
        )
    assert bal["recorded"]["seat_support_fraction"] > bal["recorded"]["seated_fraction"]


def test_no_simulation_is_said_not_nan(run_dir: Path) -> None:
    text = (run_dir / "balance.json").read_text()
    assert "NaN" not in text
    sim = json.loads(text)["simulated"]
    assert sim["status"] == "none" and "no closed-loop simulation" in sim["reason"]


def test_transparency_table_and_admittance_loop(run_dir: Path, cfg: Config) -> None:
    doc = json.loads((run_dir / "transparency.json").read_text())
    rows = doc["rows"]
    assert [r["beta"] for r in rows] == cfg.transparency.betas
    assert doc["phase"]["kind"] == cfg.control.phase
    adm = json.loads((run_dir / "admittance.json").read_text())
    assert {"parameters", "conditions", "passive", "loop"} <= set(adm)
    loop = adm["loop"]
    one = next(r for r in rows if r["beta"] == 1.0)
    assert loop["tracking_rms_deg"] == one["tracking_rms_deg"]  # the loop is the beta = 1 run
    # the wearer gives more than the exoskeleton expects: the admittance yields (dq != 0), and letting it move
    # the plan (beta = 1) costs tracking of the plan
    assert cfg.wearer.share > cfg.transparency.nominal_share
    assert max(loop["peak_dq_deg"].values()) > 0.1
    assert rows[-1]["tracking_rms_deg"] > rows[0]["tracking_rms_deg"]
    lo_b, hi_b = loop["damping_range_nms"]
    assert cfg.assist.min_damping_nms <= lo_b <= hi_b


def test_a_wearer_who_gives_exactly_the_expected_share_is_not_deviated(
    artifacts: tuple, cfg: Config, tmp_path: Path
) -> None:
    model, angles, motion = artifacts
    share = cfg.transparency.nominal_share
    c = cfg.model_copy(
        update={"wearer": cfg.wearer.model_copy(update={"share": share, "delay_s": 0.0, "noise_nm": 0.0})}
    )
    art = write_interaction(model, angles, motion, c, tmp_path)
    loop = art.admittance["loop"]
    assert all(v == 0.0 for v in loop["peak_dq_deg"].values())  # T~_h = 0 exactly: dq stays 0
    rows = art.transparency["rows"]
    assert all(r == {**rows[0], "beta": r["beta"]} for r in rows)  # beta has nothing to blend in
    assert rows[0]["tracking_rms_deg"] < 1.0  # the inner loop with the full inverse dynamics tracks the plan


def _replay(angles: object, start: int, stop: int) -> SimpleNamespace:
    t = np.asarray(angles.time_s)[start:stop]  # type: ignore[attr-defined]
    q, qd, _ = angles.stacked(JOINTS)  # type: ignore[attr-defined]
    return SimpleNamespace(t_s=t - t[0], q=q[start:stop], qd=qd[start:stop])


def test_simulated_block_of_a_replayed_recording_matches_the_recorded_balance(
    artifacts: tuple, cfg: Config, tmp_path: Path
) -> None:
    """Second method: a 'simulation' that replays the recorded standing-up gives the recorded ZMP (finite
    differences of qd instead of the smoother's qdd)."""
    from imupipe.balance.zmp import balance_series

    model, angles, motion = artifacts
    rise = motion.phases.of_kind("sit_to_stand")[0]
    a, b = rise.end_index + 20, rise.end_index + 220  # quiet standing after the rise: off the seat
    art = write_interaction(
        model, angles, motion, cfg, tmp_path, sim=_replay(angles, a, b), sim_status=("completed", "")
    )
    sim = art.balance["simulated"]
    assert sim["status"] == "completed" and sim["samples"] == b - a
    q, qd, qdd = angles.stacked(JOINTS)
    ref = balance_series(model.pin_model, angles.time_s[a:b], q[a:b], qd[a:b], qdd[a:b])
    lo, hi = sim["zmp_x_range_m"]
    assert abs(lo - ref.zmp_x_m.min()) < 0.01 and abs(hi - ref.zmp_x_m.max()) < 0.01
    assert sim["seat_support_fraction"] == 0.0
    geometry = art.balance["support_polygon_m"]["standing"]
    expected = min(ref.zmp_x_m.min() - geometry[0], geometry[1] - ref.zmp_x_m.max())
    assert abs(sim["zmp_margin_min_m"] - expected) < 0.01
    assert art.simulated is not None
    np.testing.assert_allclose(art.simulated.com_x_m, ref.com_m[:, 0], atol=1e-12)  # positions: no derivative


def test_diverged_and_missing_simulations_say_why(artifacts: tuple, cfg: Config, tmp_path: Path) -> None:
    model, angles, motion = artifacts
    diverged = ("diverged", "distance 11 exceeds 10")
    part = write_interaction(
        model, angles, motion, cfg, tmp_path, sim=_replay(angles, 100, 160), sim_status=diverged
    )
    sim = part.balance["simulated"]
    assert sim["status"] == "diverged" and "divergence" in sim["reason"] and sim["samples"] == 60
    none = write_interaction(model, angles, motion, cfg, tmp_path, sim=None, sim_status=diverged)
    sim = none.balance["simulated"]
    assert sim["status"] == "diverged" and "before its first sample" in sim["reason"]
    assert "zmp_margin_min_m" not in sim


def test_outputs_are_byte_identical(artifacts: tuple, cfg: Config, tmp_path: Path) -> None:
    model, angles, motion = artifacts
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        run(InteractionInputs(angles, motion, model), cfg, tmp_path / d)
    for name in ("balance.json", "admittance.json", "transparency.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_disabled_transparency(artifacts: tuple, cfg: Config, tmp_path: Path) -> None:
    model, angles, motion = artifacts
    c = cfg.model_copy(update={"transparency": cfg.transparency.model_copy(update={"enabled": False})})
    art = write_interaction(model, angles, motion, c, tmp_path)
    assert art.transparency["status"] == "disabled" and art.admittance["loop"]["status"] == "disabled"
    assert art.sweep == () and art.assist is None
    assert {"parameters", "conditions", "passive"} <= set(art.admittance)


def test_the_stage_takes_the_simulation_status_from_its_artifact_not_from_a_file(
    artifacts: tuple, cfg: Config, tmp_path: Path
) -> None:
    """The simulation stage hands on its status and reason with its samples (no simulation.json is read): a
    loop that diverged before its first sample is said so in balance.json and in the stage's summary."""
    model, angles, motion = artifacts
    (tmp_path / "simulation.json").write_text('{"status": "completed"}')  # a stale file must not be believed
    sim = SimulationArtifact("diverged", "distance 11 exceeds 10", None)
    result = run(InteractionInputs(angles, motion, model, sim), cfg, tmp_path)
    block = json.loads((tmp_path / "balance.json").read_text())["simulated"]
    assert block == {
        "status": "diverged",
        "reason": "the closed loop diverged before its first sample (distance 11 exceeds 10)",
    }
    assert result.summary.headline()["simulated"] == "diverged"
    assert result.outputs == ("balance.json", "admittance.json", "transparency.json")
