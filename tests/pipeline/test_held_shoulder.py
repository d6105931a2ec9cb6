"""No arm sensor (shank, thigh, trunk: a common set-up): the control stage holds the shoulder at
``control.shoulder_if_unmeasured_rad`` and says so; any other missing joint is refused in one line naming why."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from imupipe.config import load_config
from imupipe.dynamics.driven_angles import model_angles
from imupipe.errors import ModelError
from imupipe.fusion import fuse_trial
from imupipe.io.trial import read_trial
from imupipe.kinematics import compute_angles
from imupipe.synth import SynthConfig, default_sensors, generate_trial, write_trial


def _angles(segments: tuple[str, ...], folder: Path) -> Any:
    synth = generate_trial(SynthConfig(seed=7, n_repetitions=1, sensors=default_sensors(segments)))
    trial_dir = write_trial(synth, folder / "_".join(segments))
    trial = read_trial(trial_dir, sensors={dev: s.segment for dev, s in synth.sensors.items()})
    return compute_angles(trial, fuse_trial(trial))


class _Model:
    joint_names = ("ankle", "knee", "hip", "shoulder")


def test_the_shoulder_is_held_relative_to_the_trunk(tmp_path_factory: pytest.TempPathFactory) -> None:
    angles = _angles(("shank", "thigh", "trunk"), tmp_path_factory.mktemp("held"))
    assert "shoulder" not in angles.available and "arm" not in angles.available
    completed, held = model_angles(angles, _Model.joint_names, 0.2)
    assert held == {"shoulder": 0.2}
    assert {"shoulder", "arm"} <= set(completed.available) and "shoulder" not in completed.unavailable
    np.testing.assert_array_equal(completed.q["shoulder"], 0.2)
    np.testing.assert_array_equal(completed.q["arm"], angles.q["trunk"] + 0.2)
    np.testing.assert_array_equal(completed.qd["arm"], angles.qd["trunk"])
    np.testing.assert_array_equal(completed.qd["shoulder"], 0.0)
    for name in angles.available:  # the measured angles are untouched
        np.testing.assert_array_equal(completed.q[name], angles.q[name])
    # a measured shoulder is never replaced
    full = _angles(("shank", "thigh", "trunk", "arm"), tmp_path_factory.mktemp("full"))
    same, none_held = model_angles(full, _Model.joint_names, 0.2)
    assert same is full and none_held == {}


def test_a_missing_hip_is_refused_naming_the_trunk(tmp_path_factory: pytest.TempPathFactory) -> None:
    angles = _angles(("shank", "thigh"), tmp_path_factory.mktemp("nohip"))
    with pytest.raises(ModelError) as err:
        model_angles(angles, _Model.joint_names, 0.0)
    message = str(err.value)
    assert "\n" not in message and "['hip', 'shoulder']" in message and "no sensor mapped to trunk" in message


def test_control_and_balance_run_without_an_arm_sensor(tmp_path: Path) -> None:
    """The whole chain on a three-sensor trial: control.json records the held shoulder and the fitted constraint
    holds it constant; balance.json is computed with the same held shoulder and says so."""
    from imupipe.pipeline.runner import run_pipeline

    synth = generate_trial(
        SynthConfig(seed=8, n_repetitions=2, sensors=default_sensors(("shank", "thigh", "trunk")))
    )
    trial_dir = write_trial(synth, tmp_path / "trial")
    inp = tomllib.loads((trial_dir / "trial.toml").read_text())["input"]
    sensors = "\n".join(f'{k} = "{v}"' for k, v in inp["sensors"].items())
    demo = (Path(__file__).resolve().parents[2] / "configs" / "demo.toml").read_text()
    cfg_file = tmp_path / "run.toml"
    cfg_file.write_text(
        f'[input]\npath = "trial"\nrate_hz = {inp["rate_hz"]}\n\n[input.sensors]\n{sensors}\n\n[vhc]'
        + demo.split("[vhc]", 1)[1]
    )
    out = tmp_path / "out"
    run_pipeline(
        load_config(cfg_file, ("simulation.periods=1",)), out, argv=["pytest"], stop_after="interaction"
    )
    control = json.loads((out / "control.json").read_text())
    assert control["held_joints"]["shoulder"]["value_rad"] == 0.0
    assert control["feasible_constraint"]["fitted_vhc_polynomials"]["shoulder"] == [0.0]
    assert control["riccati_residual"] < 1e-6
    balance = json.loads((out / "balance.json").read_text())
    assert balance["held_joints"]["shoulder"]["value_rad"] == 0.0
    assert isinstance(balance["zmp_margin_min_m"], float) and "unavailable" not in balance
