"""Session fixtures shared by the pipeline, CLI, viz and report tests: one synthetic trial and one pipeline run."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _imupipe_runs as runs  # noqa: E402


@pytest.fixture(scope="session")
def base_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.getbasetemp() / "imupipe_shared"


@pytest.fixture(scope="session")
def trial_dir(base_dir: Path) -> Path:
    return runs.synth_trial(base_dir)


@pytest.fixture(scope="session")
def trial_config(base_dir: Path) -> Path:
    return runs.trial_config(base_dir)


@pytest.fixture(scope="session")
def run_dir(base_dir: Path) -> Path:
    return runs.pipeline_run(base_dir)
