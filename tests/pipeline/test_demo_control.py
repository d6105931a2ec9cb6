"""The demo's control and simulation stages (human4, passive ankle, the fitted sit-to-stand VHC)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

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
    _check_singular_points(tmp_path / "demo", control)


def _check_singular_points(out: Path, control: dict) -> None:
    """Each reported zero of alpha, for each passive joint, is a zero of B_perp M(Phi) Phi' recomputed here
    from the exported URDF and the VHC in control.json (no imupipe reduced-dynamics code), with the sign of
    -gamma/beta deciding ``passable``."""
    import numpy as np
    import numpy.polynomial.polynomial as P
    import pinocchio as pin

    validity = control["validity"]
    model = pin.buildModelFromUrdf(str(out / "model.urdf"))
    data = model.createData()
    names = list(model.names[1:])
    gen = control["generator"]
    polys = control["vhc_polynomials"]

    def phi(theta: float, d: int) -> np.ndarray:
        coef = [[0.0, 1.0] if j == gen else polys[j] for j in names]
        return np.array([P.polyval(theta, P.polyder(c, d) if d else c) for c in coef])

    assert set(validity["passive_joint_survey"]) == set(names)
    for joint, points in validity["passive_joint_survey"].items():
        p = names.index(joint)
        for pt in points:
            th = pt["theta"]
            mass = pin.crba(model, data, phi(th, 0))
            mass = np.triu(mass) + np.triu(mass, 1).T
            scale = np.linalg.norm(mass[p]) * np.linalg.norm(phi(th, 1))
            assert abs(mass[p] @ phi(th, 1)) < 1e-7 * scale
            gravity = pin.computeGeneralizedGravity(model, data, phi(th, 0))[p]
            assert pt["gamma"] == pytest.approx(gravity, rel=1e-8, abs=1e-9)
            assert pt["passable"] == (-pt["gamma"] / pt["beta"] >= 0)
    allowed = [j for j, pts in validity["passive_joint_survey"].items() if all(pt["passable"] for pt in pts)]
    assert validity["passive_joints_allowing_the_path"] == allowed
    passive = control["passive_joint"]
    assert [pt["theta"] for pt in validity["singular_points"]] == [
        pt["theta"] for pt in validity["passive_joint_survey"][passive]]
