"""Shared, session-wide pipeline runs for tests/pipeline, cli, viz and report (run once, reused by all).

Each conftest of those folders puts ``tests/`` on ``sys.path`` and wraps these helpers in fixtures. Runs go to
pytest's session base temp folder, so the second caller finds the first caller's folder (and its stage cache).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from imupipe.config import Config, load_config


def synth_trial(base: Path, seed: int = 0) -> Path:
    """A synthetic trial folder (MT exports + truth + trial.toml), written once per session and seed."""
    from imupipe.synth import synthesize

    out = base / f"trial_seed{seed}"
    if not (out / "trial.toml").is_file():
        synthesize(out, seed=seed)
    return out


def trial_config(base: Path, seed: int = 0) -> Path:
    """A run config for the synthetic trial (its trial.toml [input], plus a fast simulation)."""
    trial = synth_trial(base, seed)
    cfg = base / f"config_seed{seed}.toml"
    if not cfg.is_file():
        inp = tomllib.loads((trial / "trial.toml").read_text())["input"]
        sensors = "\n".join(f'{k} = "{v}"' for k, v in inp["sensors"].items())
        cfg.write_text(
            f'[input]\npath = "{trial.name}"\nrate_hz = {inp["rate_hz"]}\n\n[input.sensors]\n{sensors}\n\n'
            "[control]\nenabled = false\n"
        )
    return cfg


def config(base: Path, seed: int = 0, overrides: tuple[str, ...] = ()) -> Config:
    return load_config(trial_config(base, seed), overrides)


STOP_AFTER = None


def pipeline_run(base: Path) -> Path:
    """The reference run (seed 0) every test folder inspects; computed once per session.

    The control chain costs about a minute of CPU on a human trial (the Riccati solve along a 5 s orbit), so
    the shared config sets ``control.enabled = false``; tests/cli runs the control chain on the cart-pendulum
    spec instead.
    """
    from imupipe.pipeline.runner import run_pipeline

    out = base / "run_seed0"
    if not (out / "summary.json").is_file():
        run_pipeline(config(base), out, argv=["pytest"])
    return out
