"""control.recorded_max_phases: the recorded-motion check covers at most that many phases, spread evenly, each
entry the same as the full check's, and control.json / the report say how many of how many."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from imupipe.config import load_config
from imupipe.dynamics.recorded_phases import recorded_check, spread_evenly
from imupipe.pipeline.runner import run_pipeline

DEMO = Path(__file__).resolve().parents[2] / "configs" / "demo.toml"


@given(st.integers(0, 400), st.one_of(st.none(), st.integers(1, 50)))
def test_spread_evenly_keeps_the_ends_and_spreads(n: int, k: int | None) -> None:
    idx = spread_evenly(n, k)
    want = n if k is None else min(n, k)
    assert len(idx) == want and idx == sorted(set(idx)) and all(0 <= i < n for i in idx)
    if want >= 2:
        assert idx[0] == 0 and idx[-1] == n - 1
        gaps = [b - a for a, b in zip(idx, idx[1:], strict=False)]
        assert max(gaps) - min(gaps) <= 1  # as even as integers allow


@pytest.fixture(scope="module")
def capped(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("capped") / "run"
    outcome = run_pipeline(
        load_config(DEMO, ("simulation.periods=1", "control.recorded_max_phases=2")),
        out,
        stop_after="control",
    )
    assert not outcome.failed, [r.reason for r in outcome.failed]
    return out


def test_capped_check_is_the_first_and_last_phase_of_the_full_check(capped: Path) -> None:
    control = json.loads((capped / "control.json").read_text())
    phases = [
        p for p in json.loads((capped / "phases.json").read_text())["phases"] if p["kind"] == "sit_to_stand"
    ]
    assert len(phases) == 3
    assert control["recorded_phases"]["checked"] == 2 and control["recorded_phases"]["of"] == 3
    assert "recorded_max_phases" in control["recorded_phases"]["selection"]
    art = {
        n: pickle.loads((capped / ".cache" / f"{n}.pkl").read_bytes()) for n in ("angles", "motion", "model")
    }
    reduced = pickle.loads((capped / ".cache" / "control.pkl").read_bytes()).controller.system.orbit.reduced
    angles = art["angles"]
    assert "shoulder" in angles.available  # the demo has an arm sensor: nothing is held
    # theta = w^T q of the controller's constraint: the fitted one's too (the same generator, other polynomials)
    phases = art["motion"].choice.phases
    full = recorded_check(reduced, art["model"], reduced.vhc, angles, phases, "sit_to_stand")
    assert len(full) == 3
    assert json.dumps(control["recorded"], sort_keys=True) == json.dumps([full[0], full[2]], sort_keys=True)
