"""The feasible design's range of motion: limits enforced along the path, a folded posture no longer returned,
a path outside refused with the joint, its angle and the limit, bad limits refused in one line."""

from __future__ import annotations

import numpy as np
import pytest
from dynamics_cases import CART_PHI

from imupipe.config import validate
from imupipe.control.feasible import FeasibleVhcProblem, _result
from imupipe.control.feasible_nlp import solve_signs
from imupipe.control.feasible_rom import DEFAULT_ROM_DEG, joint_limits, posture_extremes_deg, rom_excesses
from imupipe.dynamics.chain import cart_pendulum_chain
from imupipe.dynamics.reduced import VirtualConstraint
from imupipe.dynamics.urdf import build_human4, model_from_chain
from imupipe.errors import ConfigError, ModelError

# The fitted sit-to-stand of `imupipe synth --seed 31` (control.json feasible_constraint, every default but
# [input]): generator thigh = ankle + knee, passive ankle; the programme's own inputs of that run.
SYNTH31_POLYS = {
    "ankle": [0.0012822489795647346, -0.32261976296678996, 0.27503821917648424, 0.24058420716566042],
    "hip": [-0.006816448353943072, -1.9996105867582397, 0.45012584738946937, 0.7084166228823301],
    "shoulder": [0.006813556773591467, 0.7461572640221396, -0.03180733744315278, -0.2756337309913312],
}
SYNTH31 = {
    "theta_start": -1.54325758513569,
    "theta_end": 0.0006149438537417685,
    "generator_weights": {"ankle": 1.0, "knee": 1.0},
    "min_rate_rad_s": 0.1718332196134596,
    "max_rate_rad_s": 1.4433264636952634,
    "alpha_sign": -1,
}


def _synth31(**options):
    model = build_human4(1.75, 75.0)
    return FeasibleVhcProblem(model, "thigh", SYNTH31_POLYS, **{**SYNTH31, **options})


@pytest.fixture(scope="module")
def unlimited():
    problem = _synth31(rom_deg={})
    (attempt,) = solve_signs(problem, (-1,))
    return problem, attempt


def test_without_limits_the_other_sign_of_alpha_folds_the_trunk_onto_the_thighs(unlimited):
    """The measurement of CLOSED_LOOP_START.md, as the premise of the fix: alpha < 0 without limits returns hip
    flexion ~169 deg and a knee hyperextended ~16 deg (evaluated here on the returned polynomials)."""
    problem, attempt = unlimited
    r = _result(problem, attempt, [attempt])
    posture = posture_extremes_deg(r.vhc, problem.bounds)
    assert posture["hip"][1] > 150.0 and posture["knee"][1] > 10.0
    assert r.to_json()["rom_deg"] == {}


def test_with_the_default_limits_the_path_stays_physiological():
    """The same programme with the default range of motion: the path's every joint, evaluated independently on
    a dense grid of its polynomials, stays inside (to the check's 0.1 deg), and it still runs (the check by
    integration passed)."""
    problem = _synth31()
    r = problem.solve()
    posture = posture_extremes_deg(r.vhc, problem.bounds, points=5001)
    for joint, (low, high) in DEFAULT_ROM_DEG.items():
        assert low - 0.1 <= posture[joint][0] and posture[joint][1] <= high + 0.1, joint
    assert r.alpha_sign == -1 and r.orbit.kind == "finite"
    doc = r.to_json()
    assert doc["rom_deg"]["hip"] == [-30.0, 125.0] and doc["posture_deg"]["hip"] == pytest.approx(
        posture["hip"], abs=0.05
    )


def test_a_returned_path_outside_the_limits_is_refused_with_the_joint_the_angle_and_the_limit(unlimited):
    """The check after the solve, on the folded path (the unlimited programme's optimum) as if ipopt had returned
    it for the limited problem: one line naming the hip, its angle and the 125 deg limit."""
    problem, attempt = unlimited
    limited = _synth31()
    with pytest.raises(ModelError) as err:
        _result(limited, attempt, [attempt])
    msg = str(err.value)
    hip_max = posture_extremes_deg(_result(problem, attempt, [attempt]).vhc, problem.bounds)["hip"][1]
    assert "leaves the range of motion" in msg and f"hip {hip_max:.1f} deg > 125 deg" in msg
    assert "control.feasible_rom_deg" in msg and "\n" not in msg


def test_rom_excesses_against_a_closed_form():
    """A straight path hip = -2 knee over knee in [-1.5, 0] rad: the hip passes 125 deg at knee = -62.5 deg and
    peaks at 3 rad = 171.9 deg at knee = -1.5 rad; over knee in [-0.2, 0.2] the knee passes its 5 deg at 0.2 rad
    = 11.5 deg while the hip (-22.9 deg at worst) stays inside."""
    model = build_human4(1.75, 75.0)
    vhc = VirtualConstraint.from_polynomials(
        model.joint_names, "knee", {"ankle": [0.0], "hip": [0.0, -2.0], "shoulder": [0.0]}
    )
    limits = joint_limits(model.joint_names, DEFAULT_ROM_DEG)
    (worst,) = rom_excesses(vhc, limits, (-1.5, 0.0))
    assert worst.joint == "hip" and worst.limit_deg == pytest.approx(125.0)
    assert worst.angle_deg == pytest.approx(np.degrees(3.0)) and worst.theta_rad == pytest.approx(-1.5)
    assert worst.excess_deg == pytest.approx(np.degrees(3.0) - 125.0)
    assert "hip 171.9 deg > 125 deg at theta = -1.5 rad" == worst.describe()
    assert rom_excesses(vhc, limits, (-0.99 * np.radians(62.5), 0.0)) == []
    (knee,) = rom_excesses(vhc, limits, (-0.2, 0.2))
    assert knee.joint == "knee" and knee.limit_deg == pytest.approx(5.0)
    assert knee.angle_deg == pytest.approx(np.degrees(0.2))
    assert rom_excesses(vhc, limits, (-0.2, 0.2), tol_deg=np.degrees(0.2) - 4.9) == []


def test_a_generator_range_outside_its_limits_is_refused_before_solving():
    model = model_from_chain(cart_pendulum_chain(), passive_joint="pendulum")
    problem = FeasibleVhcProblem(
        model,
        "pendulum",
        {"cart": list(CART_PHI)},
        -0.08,
        0.08,
        start_rate_rad_s=0.5,
        rom_deg={"pendulum": [-2, 2]},
    )
    with pytest.raises(
        ModelError, match=r"generator's fitted range leaves its range of motion \(pendulum 4\.6 deg"
    ):
        problem.solve()


def test_a_limit_on_a_free_joint_moves_the_path_inside_it():
    """The cart-pendulum's feasible fitted path, with the cart limited below its fitted excursion: the result
    stays inside the limit (the fitted path did not) and still runs; unlimited it is returned unchanged."""
    model = model_from_chain(cart_pendulum_chain(), passive_joint="pendulum")
    polys = {"cart": list(CART_PHI)}
    fitted = VirtualConstraint.from_polynomials(model.joint_names, "pendulum", polys)
    cart = posture_extremes_deg(fitted, (-0.08, 0.08))["cart"]
    high = cart[0] + 0.8 * (cart[1] - cart[0])
    r = FeasibleVhcProblem(
        model,
        "pendulum",
        polys,
        -0.08,
        0.08,
        start_rate_rad_s=0.5,
        n_intervals=40,
        rom_deg={"cart": [-1e3, high]},
    ).solve()
    got = posture_extremes_deg(r.vhc, (-0.08, 0.08), points=5001)["cart"]
    assert got[1] <= high + 0.1 and cart[1] > high + 1.0
    assert r.orbit.kind == "finite"


@pytest.mark.parametrize("value", [[10.0, -10.0], [1.0], [0.0, float("nan")]])
def test_bad_limits_are_refused_in_one_line(value):
    model = build_human4(1.75, 75.0)
    with pytest.raises(ModelError, match=r"range of motion of 'hip'") as err:
        joint_limits(model.joint_names, {"hip": value})
    assert "\n" not in str(err.value)


def test_bad_limits_in_the_config_name_the_key():
    with pytest.raises(ConfigError, match=r"c\.toml:.*feasible_rom_deg\.hip.*lowest < highest"):
        validate({"control": {"feasible_rom_deg": {"hip": [125.0, -30.0]}}}, "c.toml")
    with pytest.raises(ConfigError, match=r"c\.toml: key 'control\.feasible_rom_deg\.hip"):
        validate({"control": {"feasible_rom_deg": {"hip": [1.0, 2.0, 3.0]}}}, "c.toml")
    assert validate({"control": {"feasible_rom_deg": {}}}, "c.toml").control.feasible_rom_deg == {}
