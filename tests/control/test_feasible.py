"""The nearest VHC a passive joint allows: unchanged when the fitted path is feasible, a checked new path for the
demo's sit-to-stand with a passive ankle, a clear error when no path exists."""

from __future__ import annotations

import numpy as np
import pytest
from dynamics_cases import CART_PHI, DEMO_POLYS, DEMO_RANGE

from imupipe.control.feasible import FeasibleVhcProblem
from imupipe.control.feasible_nlp import solve_signs
from imupipe.dynamics.chain import cart_pendulum_chain
from imupipe.dynamics.orbit import integrate_orbit
from imupipe.dynamics.reduced import VirtualConstraint, reduced_dynamics
from imupipe.dynamics.singular import singular_points
from imupipe.dynamics.symbolic_rnea import passive_row_function
from imupipe.dynamics.urdf import build_human4, model_from_chain
from imupipe.errors import ModelError


def _cart():
    return model_from_chain(cart_pendulum_chain(), passive_joint="pendulum")


@pytest.mark.parametrize("passive", ["ankle", "hip"])
def test_passive_row_matches_pinocchio(passive):
    model = build_human4(1.80, 80.0, passive_joint=passive)
    vhc = VirtualConstraint.from_polynomials(model.joint_names, "knee", DEMO_POLYS)
    reduced = reduced_dynamics(model, vhc)
    f = passive_row_function(model)
    for th in np.linspace(-1.7, 0.0, 7):
        got = np.asarray(f(vhc.phi(th), vhc.phi(th, 1), vhc.phi(th, 2)), float).ravel()
        want = np.array(reduced.coefficients(th))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-10)


def test_a_feasible_fitted_path_is_returned_unchanged():
    model = _cart()
    polys = {"cart": list(CART_PHI)}
    vhc = VirtualConstraint.from_polynomials(model.joint_names, "pendulum", polys)
    reduced = reduced_dynamics(model, vhc)
    assert singular_points(reduced, -0.08, 0.08) == ()
    result = FeasibleVhcProblem(
        model, "pendulum", polys, -0.08, 0.08, start_rate_rad_s=0.5, n_intervals=40
    ).solve()
    # equal as functions over the range (monomial coefficients of a narrow range amplify 1e-10 changes)
    th = np.linspace(-0.08, 0.08, 101)
    new = np.polynomial.Polynomial(result.polynomials["cart"])(th)
    np.testing.assert_allclose(new, np.polynomial.Polynomial(CART_PHI)(th), atol=1e-8)
    assert len(result.polynomials["cart"]) == 6  # fitted degree + 2
    assert result.rms_deviation_deg["cart"] < 1e-6 and result.max_deviation_deg["cart"] < 1e-6
    # the duration of the original path's own orbit, computed independently
    original = integrate_orbit(reduced, -0.08, 0.5, theta_end=0.08)
    assert result.orbit_duration_s == pytest.approx(original.period_s, rel=1e-6)
    assert result.duration_s == pytest.approx(original.period_s, rel=1e-3)
    assert result.rate_max_rel_diff < 1e-5
    assert result.thetadot[0] == pytest.approx(0.5) and np.all(result.thetadot > 0.05)


@pytest.fixture(scope="module")
def demo_result():
    model = build_human4(1.80, 80.0)
    problem = FeasibleVhcProblem(model, "knee", DEMO_POLYS, *DEMO_RANGE, max_rate_rad_s=2.5)
    return model, problem, problem.solve()


def test_one_programme_solves_each_sign_as_a_fresh_one_would(demo_result):
    # the programme is built once and solved per sign: no solve may inherit the previous one's iterate,
    # multipliers or sign (the other order, and each sign on a programme of its own, give the same optimum)
    _, problem, _ = demo_result
    both = {a.sign: a for a in solve_signs(problem, (-1, 1))}
    for sign in (1, -1):
        (alone,) = solve_signs(problem, (sign,))
        assert alone.success and both[sign].success
        assert both[sign].objective == pytest.approx(alone.objective, rel=1e-9)
        np.testing.assert_allclose(both[sign].legendre, alone.legendre, atol=1e-8)
        np.testing.assert_allclose(both[sign].y, alone.y, atol=1e-8)
    assert both[1].objective != pytest.approx(both[-1].objective, rel=1e-3)  # two different programmes


def test_the_demo_path_is_infeasible_with_a_passive_ankle():
    model = build_human4(1.80, 80.0)
    vhc = VirtualConstraint.from_polynomials(model.joint_names, "knee", DEMO_POLYS)
    points = singular_points(reduced_dynamics(model, vhc), *DEMO_RANGE)
    assert [round(p.theta, 2) for p in points] == [-1.0, -0.14] and not any(p.passable for p in points)


def test_the_nearest_feasible_path_is_checked_and_reported(demo_result):
    model, problem, r = demo_result
    lo, hi = DEMO_RANGE
    assert singular_points(reduced_dynamics(model, r.vhc), lo, hi) == ()
    assert r.alpha_min_rel >= 0.99 * problem.alpha_margin  # the margin holds on the grid, nearly so between
    assert r.orbit.kind == "finite" and r.orbit.theta[-1] == pytest.approx(hi, abs=1e-6)
    assert r.rate_max_rel_diff < 1e-3
    assert r.duration_s == pytest.approx(r.orbit_duration_s, rel=1e-2)
    # a real change: the fitted path is not feasible, so the new one differs from it
    assert set(r.rms_deviation_deg) == {"ankle", "hip", "shoulder"}
    assert max(r.rms_deviation_deg.values()) > 0.5
    assert all(r.max_deviation_deg[j] >= r.rms_deviation_deg[j] for j in r.rms_deviation_deg)
    inside = r.thetadot_sq[1:]
    assert np.all(inside >= problem.min_rate_rad_s**2 * (1 - 1e-6)) and r.thetadot_sq[0] == pytest.approx(
        0, abs=1e-9
    )
    assert np.all(np.sqrt(r.thetadot_sq) <= 2.5 * (1 + 1e-6))
    assert len(r.attempts) == 2 and r.ipopt_status == "Solve_Succeeded"
    doc = r.to_json()
    assert doc["check"]["alpha_zeros_in_range"] == 0 and doc["degree"] == 5


def test_the_ankle_needs_no_torque_along_the_new_motion(demo_result):
    """Independent of the reduced dynamics: inverse dynamics of the full model (Pinocchio) along the orbit."""
    model, _, r = demo_result
    vhc, orbit = r.vhc, r.orbit
    p = model.passive_index
    worst, scale = 0.0, 0.0
    for t in np.linspace(0.0, orbit.period_s, 41):
        th, thd, thdd = orbit.state(t)
        q, qd = vhc.phi(th), vhc.phi(th, 1) * thd
        qdd = vhc.phi(th, 2) * thd**2 + vhc.phi(th, 1) * thdd
        tau = model.inverse_dynamics(q, qd, qdd)
        worst = max(worst, abs(tau[p]))
        scale = max(scale, float(np.max(np.abs(tau))))
    assert scale > 50.0 and worst < 1e-6 * scale


def test_an_impossible_request_raises_with_the_reason():
    """From rest with the pendulum horizontal, alpha = m l^2 whatever the cart path, and gravity pulls it down:
    no path lifts it from there."""
    model = _cart()
    problem = FeasibleVhcProblem(model, "pendulum", {"cart": [0.0, 0.5]}, np.pi / 2, 1.0)
    with pytest.raises(ModelError) as err:
        problem.solve()
    msg = str(err.value)
    assert "feasible VHC: pendulum from 1.571 to 1 rad from rest" in msg
    assert "no path found" in msg and "alpha > 0" in msg and "alpha < 0" in msg
    assert "rest-end" in msg and "\n" not in msg


def test_bad_requests_are_refused_before_solving():
    model = _cart()
    with pytest.raises(ModelError, match="must be finite and differ"):
        FeasibleVhcProblem(model, "pendulum", {"cart": [0.0, 0.5]}, 0.3, 0.3)
    with pytest.raises(ModelError, match="below the fitted degree"):
        FeasibleVhcProblem(model, "pendulum", {"cart": list(CART_PHI)}, -0.1, 0.1, degree=2).solve()
    with pytest.raises(ModelError, match="alpha_sign"):
        FeasibleVhcProblem(model, "pendulum", {"cart": [0.0, 0.5]}, -0.1, 0.1, alpha_sign=0)
