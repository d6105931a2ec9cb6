"""``imupipe control SPEC.toml`` on the cart-pendulum (any URDF + VHC + orbit + weights), and the demo config."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from imupipe_cli.commands import repo_root
from imupipe_cli.main import main

SPEC = """
[model]
urdf = "{urdf}"
passive_joint = "pendulum"
[vhc]
generator = "pendulum"
[vhc.polynomials]
cart = [0.7, -1.5, -0.5, 2.6]
[orbit]
theta0 = 0.1
thetadot0 = 0.0
[lqr]
Q = [1.0, 1.0, 1.0]
R = [1.0]
tol = 1e-6
[simulation]
periods = 2
control_rate_hz = 200.0
"""


@pytest.fixture(scope="module")
def spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("spec") / "spec.toml"
    p.write_text(SPEC.format(urdf=repo_root() / "configs" / "cart_pendulum.urdf"))
    return p


def test_control_chain_on_the_cart_pendulum(
    spec: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "c"
    assert main(["control", str(spec), "-o", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    control = json.loads((out / "control.json").read_text())
    for key in (
        "kind",
        "period_s",
        "open_loop_multipliers",
        "closed_loop_multipliers",
        "riccati_residual",
        "riccati_periodicity_error",
        "max_abs_P",
    ):
        assert key in control, key
    assert control["kind"] == "periodic" and control["period_s"] > 0
    closed = [abs(complex(*m)) for m in control["closed_loop_multipliers"]]
    assert len(closed) == 3 and max(closed) < 1.0
    assert max(abs(complex(*m)) for m in control["open_loop_multipliers"]) >= max(closed)
    assert control["riccati_residual"] < 1e-3
    sim = json.loads((out / "simulation.json").read_text())
    for key in ("orbit_distance_initial", "orbit_distance_final", "periods", "max_abs_torque_nm"):
        assert key in sim, key
    assert sim["periods"] == 2 and sim["orbit_distance_final"] < sim["orbit_distance_initial"]
    assert printed["control"]["kind"] == "periodic"


def test_spec_typo_is_exit_2(spec: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(spec.read_text().replace("theta0 = 0.1", "theta_0 = 0.1"))
    assert main(["control", str(bad), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "theta_0" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_demo_config_is_valid(capsys: pytest.CaptureFixture[str]) -> None:
    demo = repo_root() / "configs" / "demo.toml"
    assert main(["config", "validate", str(demo)]) == 0
    assert main(["config", "show", str(demo)]) == 0
    assert "datasets/demo" in capsys.readouterr().out
