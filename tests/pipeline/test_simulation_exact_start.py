"""The simulation document of a finite motion that does not converge carries the same loop from the motion's exact
start (``control_chain.simulate``): the verdict can then tell the sampled hold from the start's offset."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest

from imupipe.pipeline import control_chain


class _Result:
    def __init__(self, x0: float, x1: float) -> None:
        self.doc = {
            "arrived": True,
            "transverse_norm_initial": x0,
            "transverse_norm_at_arrival": x1,
            "arrival_delay_s": -0.33,
            "period_s": 1.19,
            "max_abs_torque_nm": 345.0,
        }

    def to_json(self) -> dict[str, Any]:
        return dict(self.doc)


def _run(monkeypatch: pytest.MonkeyPatch, perturbed_arrival: float, **options: Any) -> tuple[dict, list]:
    calls: list[dict[str, Any]] = []

    def fake(artifact: Any, **kw: Any) -> _Result:
        calls.append(kw)
        return _Result(0.11, perturbed_arrival) if kw["perturbation_rad"] else _Result(0.0, 0.156)

    monkeypatch.setattr(control_chain, "closed_loop", fake)
    artifact = SimpleNamespace(controller=SimpleNamespace(period_s=1.19), doc={})
    kw: dict[str, Any] = {"periods": 1, "perturbation_rad": 0.02, "mass_mismatch": 0.0, "seed": 0}
    _, doc = control_chain.simulate(artifact, control_rate_hz=1000.0, **{**kw, **options})  # type: ignore[arg-type]
    return doc, calls


def test_a_failing_finite_motion_is_run_again_from_its_exact_start(monkeypatch):
    doc, calls = _run(monkeypatch, 0.158)
    assert [c["perturbation_rad"] for c in calls] == [0.02, 0.0]
    assert doc["exact_start"] == {
        "control_rate_hz": 1000.0,
        "arrived": True,
        "transverse_norm_at_arrival": 0.156,
        "max_abs_torque_nm": 345.0,
    }
    assert doc["converging"] is False and "zero-order hold at 1000 Hz leaves it" in doc["verdict"]


@pytest.mark.parametrize(
    ("arrival", "options"),
    [
        (0.01, {}),  # converges: nothing to explain
        (0.158, {"hold_compensation": True}),  # the hold is compensated already
        (0.158, {"mode": "continuous"}),  # no hold at all
    ],
)
def test_no_second_run_when_the_hold_cannot_be_the_cause(monkeypatch, arrival, options):
    doc, calls = _run(monkeypatch, arrival, **options)
    assert len(calls) == 1 and "exact_start" not in doc
