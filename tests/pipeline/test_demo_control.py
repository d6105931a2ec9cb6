"""The demo's control and simulation stages (human4, passive ankle, the fitted sit-to-stand VHC)."""

from __future__ import annotations

import json
from pathlib import Path

from imupipe.config import load_config
from imupipe.pipeline.runner import run_pipeline

DEMO = Path(__file__).resolve().parents[2] / "configs" / "demo.toml"


def test_demo_finishes_and_says_where_its_orbit_lies(tmp_path: Path) -> None:
    outcome = run_pipeline(load_config(DEMO, ("simulation.periods=1",)), tmp_path / "demo")
    assert not outcome.failed, [r.reason for r in outcome.failed]
    control = json.loads((tmp_path / "demo" / "control.json").read_text())
    validity = control["validity"]
    lo, hi = validity["theta_range_fitted"]
    o_lo, o_hi = validity["orbit_theta_range"]
    assert validity["orbit_within_fitted_range"] == (lo <= o_lo and o_hi <= hi)
    assert validity["diagnosis"]
    sim = json.loads((tmp_path / "demo" / "simulation.json").read_text())
    assert sim["status"] in ("completed", "diverged")
    if sim["status"] == "diverged":
        assert sim["reason"] and sim["diverged_at_s"] > 0.001  # not at the first step: I(start) = 0
    assert sim["orbit_distance_initial"] < 0.1
