"""``run_control_spec``: the contract's ``imupipe control SPEC.toml`` on the seed's cart-pendulum."""

import json
import re
import tomllib
import typing
from pathlib import Path

import numpy as np
import pytest

from imupipe.config import load_config
from imupipe.config.schema import ControlConfig, SimulationConfig
from imupipe.config.spec import (
    ControlSpec,
    LqrSpec,
    OrbitSpec,
    SpecSimulationConfig,
    VhcSpec,
    load_control_spec,
)
from imupipe.errors import ConfigError, SingularityError
from imupipe.pipeline.control_spec import run_control_spec

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _cart_pendulum(**simulation):
    spec = tomllib.loads((CONFIGS / "cart_pendulum.toml").read_text())
    spec["simulation"].update(simulation)
    return spec


def test_cart_pendulum_spec_writes_the_contract_documents(tmp_path):
    spec = _cart_pendulum(periods=5)
    spec["lqr"]["n_grid"] = 201
    control, simulation = run_control_spec(spec, tmp_path, base_dir=CONFIGS)
    assert json.loads((tmp_path / "control.json").read_text()) == control
    assert json.loads((tmp_path / "simulation.json").read_text()) == simulation
    for key in (
        "kind",
        "period_s",
        "open_loop_multipliers",
        "closed_loop_multipliers",
        "riccati_residual",
        "riccati_periodicity_error",
        "max_abs_P",
        "riccati_solve_time_s",
        "K_table",
    ):
        assert key in control
    assert control["kind"] == "periodic"
    assert control["period_s"] == pytest.approx(1.3647423, rel=1e-6)
    mu = np.array([complex(*p) for p in control["closed_loop_multipliers"]])
    assert np.all(np.abs(mu) < 1.0) and len(mu) == 3
    assert np.allclose([complex(*p) for p in control["open_loop_multipliers"]], 1.0, atol=1e-6)
    assert control["riccati_residual"] < 1e-6 and control["riccati_periodicity_error"] < 1e-9
    assert control["K_table"]["points"] == 201
    assert simulation["periods"] == 5
    assert simulation["orbit_distance_final"] < 0.1 * simulation["orbit_distance_initial"]
    assert simulation["max_abs_torque_nm"] <= 50.0 and simulation["within_capacity"] is True
    assert set(simulation["rms_torque_nm"]) == {"cart"}
    # Reruns give the same bytes (the Riccati wall time aside).
    again, _ = run_control_spec(spec, tmp_path / "again", base_dir=CONFIGS)
    assert (tmp_path / "again" / "simulation.json").read_bytes() == (
        tmp_path / "simulation.json"
    ).read_bytes()
    assert {k: v for k, v in again.items() if k != "riccati_solve_time_s"} == {
        k: v for k, v in control.items() if k != "riccati_solve_time_s"
    }


def test_unknown_and_missing_keys_name_themselves(tmp_path):
    spec = _cart_pendulum()
    spec["lqr"]["Qdiag"] = [1.0]
    with pytest.raises(ConfigError, match="'lqr.Qdiag'"):
        run_control_spec(spec, tmp_path, base_dir=CONFIGS)
    spec = _cart_pendulum()
    del spec["orbit"]["theta0"]
    with pytest.raises(ConfigError, match="orbit.theta0"):
        load_control_spec(spec)
    bad = tmp_path / "bad.toml"
    bad.write_text("[model\n")
    with pytest.raises(ConfigError, match="bad.toml"):
        load_control_spec(bad)


def test_the_seeds_own_start_reaches_alpha_zero(tmp_path):
    """Seed 004 Table 4.2 starts at (theta, thetad) = (0.6, -0.3): alpha(theta) = 0 at theta = 1.628 rad."""
    spec = _cart_pendulum()
    spec["orbit"].update(theta0=0.6, thetadot0=-0.3)
    with pytest.raises(SingularityError, match="alpha"):
        run_control_spec(spec, tmp_path, base_dir=CONFIGS)
    assert not (tmp_path / "control.json").exists()


def test_human4_config_is_valid():
    spec = load_control_spec(CONFIGS / "human4_control.toml")
    assert spec.model.builtin == "human4" and spec.model.urdf is None
    assert len(spec.lqr.Q) == 7 and len(spec.lqr.R) == 3


def test_a_relative_urdf_is_resolved_against_the_spec_file(tmp_path, monkeypatch):
    """The cart-pendulum spec names its URDF relative to configs/; read from another working directory."""
    monkeypatch.chdir(tmp_path)
    spec = load_control_spec(CONFIGS / "cart_pendulum.toml")
    assert Path(spec.model.urdf) == (CONFIGS / "cart_pendulum.urdf").resolve()
    as_mapping = tomllib.loads((CONFIGS / "cart_pendulum.toml").read_text())
    assert Path(load_control_spec(as_mapping, base_dir=CONFIGS).model.urdf) == Path(spec.model.urdf)
    assert Path(load_control_spec(as_mapping).model.urdf) == (tmp_path / "cart_pendulum.urdf").resolve()


# ----- the spec's schema is the run's where they share a key --------------------------------------------------
SHARED = {  # spec section.key -> (run section model, run key)
    ("orbit", "thetadot0"): (ControlConfig, "thetadot0_rad_s"),
    ("orbit", "stop_at_rest"): (ControlConfig, "stop_at_rest"),
    ("lqr", "Q"): (ControlConfig, "Q"),
    ("lqr", "R"): (ControlConfig, "R"),
    ("lqr", "n_grid"): (ControlConfig, "n_grid"),
    ("lqr", "tol"): (ControlConfig, "riccati_tol"),
    **{("simulation", k): (SimulationConfig, k) for k in SimulationConfig.model_fields if k != "mode"},
}
SPEC_SECTIONS = {"orbit": OrbitSpec, "lqr": LqrSpec, "simulation": SpecSimulationConfig}


@pytest.mark.parametrize(("where", "run"), list(SHARED.items()), ids=lambda v: ".".join(map(str, v)))
def test_a_shared_key_has_the_runs_default_bounds_and_text(where, run):
    spec_field = SPEC_SECTIONS[where[0]].model_fields[where[1]]
    run_field = run[0].model_fields[run[1]]
    assert spec_field.get_default(call_default_factory=True) == run_field.get_default(
        call_default_factory=True
    )
    assert spec_field.metadata == run_field.metadata and spec_field.description == run_field.description
    assert spec_field.annotation == run_field.annotation


def test_bounds_refuse_the_same_values_in_a_spec_as_in_a_run(tmp_path):
    """lqr.n_grid >= 16 and simulation.mass_mismatch <= 0.9, as control.n_grid and the run's simulation."""
    for key, value in (("lqr.n_grid", 15), ("simulation.mass_mismatch", 0.95), ("lqr.tol", 0.0)):
        section, name = key.split(".")
        spec = _cart_pendulum()
        spec.setdefault(section, {})[name] = value
        with pytest.raises(ConfigError, match=f"'{key}'"):
            load_control_spec(spec, base_dir=CONFIGS)
        run_key = {"lqr.n_grid": "control.n_grid", "lqr.tol": "control.riccati_tol"}.get(key, key)
        with pytest.raises(ConfigError, match=f"'{run_key}'"):
            load_config(None, [f"{run_key}={value}"])


def test_the_spec_default_mode_is_continuous_and_the_runs_sampled():
    assert (
        load_control_spec(
            {"vhc": {"generator": "ankle", "polynomials": {}}, "orbit": {"theta0": 0.03}}
        ).simulation.mode
        == "continuous"
    )
    assert load_config(None).simulation.mode == "sampled"
    for name in ("cart_pendulum", "human4_control", "human4_rest_to_rest"):  # the configs state it
        assert tomllib.loads((CONFIGS / f"{name}.toml").read_text())["simulation"]["mode"] == "continuous"


def test_every_spec_field_is_documented():
    """The rule of the run's schema (tests/pipeline/test_config_documented.py): a unit, a typical value, what
    None and 0 mean."""
    problems = []
    for section in (ControlSpec, VhcSpec, OrbitSpec, LqrSpec, SpecSimulationConfig):
        for name, field in section.model_fields.items():
            desc = field.description or ""
            where = f"{section.__name__}.{name}"
            if not re.match(r"^\[[^\]]+\] \S", desc):
                problems.append(f"{where}: no unit in brackets")
            if not field.examples:
                problems.append(f"{where}: no typical value")
            if type(None) in typing.get_args(field.annotation) and "None" not in desc:
                problems.append(f"{where}: None allowed, not explained")
            if any(getattr(m, "ge", None) == 0 for m in field.metadata) and "0" not in desc:
                problems.append(f"{where}: 0 allowed, not explained")
    assert not problems, problems


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda s: s.pop("vhc"), "missing key 'vhc'"),
        (lambda s: s["vhc"].pop("polynomials"), "missing key 'vhc.polynomials'"),
        (lambda s: s.update(control={"n_grid": 201}), "unknown key 'control'"),
        (
            lambda s: s["model"].pop("passive_joint"),
            "missing key 'model.passive_joint' \\(required with model.urdf\\)",
        ),
        (
            lambda s: s["lqr"].update(torque_limit_nm=-1.0),
            "'lqr.torque_limit_nm\\[0\\]': Input should be greater than 0",
        ),
        (
            lambda s: s["lqr"].update(torque_limit_nm="big"),
            "'lqr.torque_limit_nm': Input should be a valid list",
        ),
        (lambda s: s["simulation"].update(mode="discrete"), "'simulation.mode'"),
        (lambda s: s.update(lqr=[1.0]), "'lqr'"),
    ],
)
def test_a_bad_spec_is_one_line_naming_the_key(change, match):
    spec = _cart_pendulum()
    change(spec)
    with pytest.raises(ConfigError, match=match) as err:
        load_control_spec(spec, base_dir=CONFIGS)
    assert "\n" not in str(err.value) and str(err.value).startswith("control spec: ")


def test_a_spec_file_that_is_missing_or_not_toml_names_itself(tmp_path):
    with pytest.raises(ConfigError, match="nothing.toml: no such config file"):
        load_control_spec(tmp_path / "nothing.toml")
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe")
    with pytest.raises(ConfigError, match="binary.toml"):
        load_control_spec(tmp_path / "binary.toml")


def test_a_spec_given_twice_is_not_modified(tmp_path):
    """The mapping a caller passes is read, never changed (its relative urdf stays relative)."""
    spec = _cart_pendulum()
    before = json.dumps(spec, sort_keys=True)
    load_control_spec(spec, base_dir=CONFIGS)
    assert json.dumps(spec, sort_keys=True) == before
