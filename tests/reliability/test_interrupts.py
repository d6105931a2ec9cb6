"""Finding 1 of issue 14: Ctrl-C (or SIGTERM) inside the feasible-constraint NLP ends the run with exit 130 and
one line; the interrupted ipopt solve is never taken as a failed attempt, never written, never cached."""

from __future__ import annotations

import json
import os
import re
import signal
import threading
import time
from pathlib import Path

import pytest
from _proc import DEMO, Child, temp_files

from imupipe.config import load_config
from imupipe.control.feasible import FeasibleVhcProblem
from imupipe.control.feasible_nlp import solve_for_sign
from imupipe.dynamics.urdf import build_human4
from imupipe.interrupts import Terminated, native_interrupts, terminate_as_interrupt
from imupipe.pipeline.runner import run_pipeline

# The demo's pooled sit-to-stand VHC (as in tests/control/test_feasible.py): generator knee over [-1.7458, 0] rad.
DEMO_POLYS = {
    "ankle": [0.0041163251352, -0.170506082855, 0.256900502379, 0.148359883809],
    "hip": [0.0159876712115, -1.16195559846, 0.873338128106, 0.57610142612],
    "shoulder": [-0.0170801081787, 0.351049732627, -0.503544727607, -0.34337934942],
}
DEMO_RANGE = (-1.7458160532603486, 0.0)


def _problem() -> FeasibleVhcProblem:
    return FeasibleVhcProblem(build_human4(1.80, 80.0), "knee", DEMO_POLYS, *DEMO_RANGE, max_rate_rad_s=2.5)


def _signal_later(sig: int, delay_s: float) -> threading.Timer:
    timer = threading.Timer(delay_s, lambda: os.kill(os.getpid(), sig))
    timer.start()
    return timer


def test_sigint_inside_ipopt_raises_instead_of_returning_a_failed_attempt(
    capfd: pytest.CaptureFixture[str],
) -> None:
    """One solve takes ~2 s (setup ~0.02 s before ipopt): the signal lands inside casadi, which swallows it."""
    problem = _problem()
    timer = _signal_later(signal.SIGINT, 0.5)
    try:
        with pytest.raises(KeyboardInterrupt):
            attempt = solve_for_sign(problem, 1)
            pytest.fail(
                f"the interrupted solve came back as an attempt: {attempt.status}"
            )  # pragma: no cover
    finally:
        timer.cancel()
    # casadi saw the interrupt itself (its own warning): the signal came in during the native solve
    assert "KeyboardInterruptException" in capfd.readouterr().err


def test_sigterm_inside_ipopt_raises_terminated(capfd: pytest.CaptureFixture[str]) -> None:
    problem = _problem()
    with terminate_as_interrupt():
        timer = _signal_later(signal.SIGTERM, 0.5)
        try:
            with pytest.raises(Terminated):
                solve_for_sign(problem, -1)
        finally:
            timer.cancel()
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the test process's handler is back
    assert "KeyboardInterruptException" in capfd.readouterr().err


def test_native_interrupts_records_and_restores() -> None:
    before = signal.getsignal(signal.SIGINT)
    with native_interrupts() as caught:
        assert signal.getsignal(signal.SIGINT) is not before
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the handler runs at the next bytecode
    assert caught == [signal.SIGINT]
    assert signal.getsignal(signal.SIGINT) is before
    # an ignored SIGINT stays ignored: nothing is installed for it
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with native_interrupts() as caught:
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)
        assert caught == []
    finally:
        signal.signal(signal.SIGINT, before)


def _upstream(folder: Path) -> Path:
    """A demo folder with every stage before control done (cached), so the child reaches the NLP quickly."""
    outcome = run_pipeline(load_config(DEMO), folder, stop_after="model")
    assert not outcome.failed
    return folder


def _interrupt_the_nlp(folder: Path, sig: int) -> Child:
    child = Child(
        ["run", str(DEMO), "-o", str(folder), "--stop-after", "control"], env={"IMUPIPE_TEST_MARK_SOLVE": "1"}
    )
    child.wait_for("test-hook: ipopt solve")
    time.sleep(0.5)
    child.signal(sig)
    assert child.finish(120) == 130, child.err
    assert not any("Traceback" in x for x in child.err), child.err
    assert any("KeyboardInterruptException" in x for x in child.err), "the signal did not land inside ipopt"
    assert not (folder / "control.json").exists()
    cache = json.loads((folder / ".cache" / "manifest.json").read_text())
    assert "control" not in cache and "model" in cache
    assert json.loads((folder / "manifest.json").read_text())["complete"] is False
    assert temp_files(folder) == []
    return child


def test_ctrl_c_during_the_nlp_is_exit_130_and_the_next_run_solves_both_signs(tmp_path: Path) -> None:
    """The probe of the issue: SIGINT to the process group ~0.5 s into the first ipopt solve. Before: exit 0 and
    control.json on the other sign of alpha (the interrupted attempt counted as failed), kept by the cache."""
    folder = _upstream(tmp_path / "demo")
    child = _interrupt_the_nlp(folder, signal.SIGINT)
    assert child.own_lines() == ["imupipe: interrupted"], child.err
    # the next run without --force computes control afresh: both signs converge, the closer one is kept
    outcome = run_pipeline(load_config(DEMO), folder, stop_after="control")
    assert outcome.status("control") == "ran" and outcome.status("model") == "cached"
    feasible = json.loads((folder / "control.json").read_text())["feasible_constraint"]
    assert len(feasible["attempts"]) == 2
    assert all("Solve_Succeeded" in a for a in feasible["attempts"]), feasible["attempts"]
    objective = {
        (1 if a.startswith("alpha > 0") else -1): float(re.search(r"objective ([0-9.e+-]+) deg", a)[1])
        for a in feasible["attempts"]
    }
    assert feasible["alpha_sign"] == min(objective, key=objective.__getitem__)
    assert json.loads((folder / "manifest.json").read_text())["complete"] is True


def test_sigterm_during_the_nlp_takes_the_same_path(tmp_path: Path) -> None:
    child = _interrupt_the_nlp(_upstream(tmp_path / "demo"), signal.SIGTERM)
    assert child.own_lines() == ["imupipe: terminated (SIGTERM)"], child.err
