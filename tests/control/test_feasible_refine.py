"""The feasible motion does not depend on the collocation grid: the least rate ramps up from a rest end at the
motion's own acceleration (``feasible_nlp.y_floor``), and a solution that fails a check between the grid points is
solved again on a grid twice as fine, started from it (``feasible.solve_refined``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from dynamics_cases import DEMO_POLYS, DEMO_RANGE

from imupipe.control import feasible
from imupipe.control.feasible import CollocationError, FeasibleVhcProblem, solve_refined
from imupipe.control.feasible_nlp import Attempt, y_floor
from imupipe.dynamics.urdf import build_human4
from imupipe.errors import ModelError


@pytest.fixture(scope="module")
def model():
    return build_human4(1.80, 80.0)


def test_the_floor_is_the_rate_of_a_motion_accelerating_from_each_rest_end(model):
    lo, hi = DEMO_RANGE
    p = FeasibleVhcProblem(model, "knee", DEMO_POLYS, lo, hi, min_rate_rad_s=0.5, min_rest_accel_rad_s2=2.0)
    th = np.linspace(lo, hi, 41)
    np.testing.assert_allclose(y_floor(p, th, 0.1), np.minimum(0.25, 4.0 * (th - lo)), rtol=0, atol=1e-15)
    both = dataclasses.replace(p, end_at_rest=True)
    np.testing.assert_allclose(
        y_floor(both, th, 0.1), np.minimum.reduce([np.full(th.size, 0.25), 4.0 * (th - lo), 4.0 * (hi - th)])
    )
    moving = dataclasses.replace(
        p, start_rate_rad_s=0.6
    )  # a start at speed: the plain floor from the start on
    np.testing.assert_allclose(y_floor(moving, th, 0.1), 0.25)
    # no rest acceleration: the floor is reached within one interval, the formulation before the ramp
    stiff = dataclasses.replace(p, min_rest_accel_rad_s2=0.0)
    h = (hi - lo) / 40
    assert y_floor(stiff, np.array([lo, lo + 0.5 * h, lo + h, lo + 2 * h]), h) == pytest.approx(
        [0.0, 0.125, 0.25, 0.25]
    )


def test_a_fast_motion_from_rest_is_the_same_motion_on_two_grids(model):
    """A fast rise (least rate 0.6 rad/s) from rest: with the floor from the first node the coarse solution
    failed its own check by integration and a finer grid asked for twice the start acceleration; with the ramp
    both grids give one motion, checked."""
    lo, hi = DEMO_RANGE
    base = FeasibleVhcProblem(
        model,
        "knee",
        DEMO_POLYS,
        lo,
        hi,
        min_rate_rad_s=0.6,
        max_rate_rad_s=2.5,
        alpha_sign=1,
        n_intervals=40,
    )
    coarse = base.solve()
    fine = dataclasses.replace(base, n_intervals=80).solve()
    for r in (coarse, fine):
        assert r.y_max_rel_diff <= base.check_tol
        assert np.all(r.thetadot_sq >= y_floor(base, r.theta, 0.0) * (1 - 1e-6) - 1e-9)
    assert fine.orbit_duration_s == pytest.approx(coarse.orbit_duration_s, rel=2e-3)
    for joint, rms in coarse.rms_deviation_deg.items():
        assert fine.rms_deviation_deg[joint] == pytest.approx(rms, abs=0.05)


def _attempt(sign: int = 1) -> Attempt:
    return Attempt(sign, True, "Solve_Succeeded", 3, 1.0, np.zeros((3, 6)), np.ones(5), {}, 0.1)


def test_the_grid_is_doubled_from_the_last_solution_until_the_check_passes(model, monkeypatch):
    calls: list[tuple[int, Attempt | None]] = []
    passing = object()

    def solve(self, warm=None):
        calls.append((self.n_intervals, warm))
        if self.n_intervals < 200:
            raise CollocationError(f"check fails at {self.n_intervals}", _attempt(-1 if warm else 1))
        return passing

    monkeypatch.setattr(feasible.FeasibleVhcProblem, "solve", solve)
    problem = FeasibleVhcProblem(model, "knee", DEMO_POLYS, *DEMO_RANGE, n_intervals=50)
    assert solve_refined(problem, max_intervals=400) is passing
    assert [n for n, _ in calls] == [50, 100, 200]
    assert calls[0][1] is None and calls[1][1].sign == 1 and calls[2][1].sign == -1  # each from the last


def test_the_last_failure_names_every_grid_tried_and_other_refusals_pass_through(model, monkeypatch):
    def failing(self, warm=None):
        raise CollocationError(f"check fails at {self.n_intervals}", _attempt())

    monkeypatch.setattr(feasible.FeasibleVhcProblem, "solve", failing)
    problem = FeasibleVhcProblem(model, "knee", DEMO_POLYS, *DEMO_RANGE, n_intervals=60)
    with pytest.raises(CollocationError) as err:
        solve_refined(problem, max_intervals=240)
    assert str(err.value) == (
        "check fails at 240 (with 60, 120, 240 collocation intervals; a larger control.feasible_max_intervals"
        " may pass)"
    )
    with pytest.raises(CollocationError, match=r"^check fails at 60 \(with 60 collocation"):
        solve_refined(problem, max_intervals=60)  # no refinement

    def no_path(self, warm=None):
        raise ModelError("feasible VHC: no path found")

    monkeypatch.setattr(feasible.FeasibleVhcProblem, "solve", no_path)
    with pytest.raises(ModelError, match="no path found") as err2:
        solve_refined(problem)
    assert not isinstance(err2.value, CollocationError)
