"""The control stage keeps the motion stage's generator (a joint, a segment angle, a combination) and picks the
constraint it drives ('auto': the fitted path when a passive-joint motion follows it, else the nearest feasible)."""

from types import SimpleNamespace

import numpy as np
import pytest

from imupipe.config import Config
from imupipe.control.constraint_choice import choose_constraint
from imupipe.dynamics.fitted_constraint import joint_constraint
from imupipe.dynamics.urdf import build_human4
from imupipe.errors import ModelError


def _vhc(generator, weights, coefficients, theta_range=(-1.5, 0.0)):
    pooled = SimpleNamespace(kind="sit_to_stand", theta_range=theta_range, coefficients=lambda: coefficients)
    return SimpleNamespace(generator=generator, weights=weights, pooled=(pooled,))


# thigh-parametrised, ankle + knee = theta (as the vhc stage fits them), and segments the control stage ignores
THIGH = {
    "ankle": [0.3, 0.1, 0.0],
    "knee": [-0.3, 0.9, 0.0],
    "hip": [0.1, -1.0, 0.2],
    "shank": [0.3, 0.1, 0.0],
    "thigh": [0.0, 1.0, 0.0],
    "trunk": [0.1, 0.0, 0.2],
}


def test_a_segment_generator_reaches_the_controller_with_its_weights_and_the_held_shoulder():
    model = build_human4(1.75, 75.0)
    result = joint_constraint(
        _vhc("thigh", {"ankle": 1.0, "knee": 1.0}, THIGH),
        model.joint_names,
        "sit_to_stand",
        {"shoulder": 0.1},
    )
    fitted, theta_range = result.constraint, result.theta_range
    assert fitted.generator == "thigh" and fitted.weights_by_joint() == {"ankle": 1.0, "knee": 1.0}
    assert theta_range == (-1.5, 0.0)
    for th in (-1.2, -0.4):
        q = fitted.phi(th)
        assert q[0] + q[1] == pytest.approx(th, abs=1e-14) and q[3] == pytest.approx(0.1)
        assert q[2] == pytest.approx(np.polynomial.Polynomial(THIGH["hip"])(th))


def test_a_joint_generator_is_unchanged():
    model = build_human4(1.75, 75.0)
    polys = {"ankle": [0.0, 0.1], "hip": [0.0, -1.0], "shoulder": [0.2], "knee": [0.0, 1.0]}
    fitted = joint_constraint(
        _vhc("knee", {"knee": 1.0}, polys), model.joint_names, "sit_to_stand"
    ).constraint
    assert fitted.is_joint_generator and fitted.generator_index == 1


@pytest.mark.parametrize(
    ("generator", "weights", "held", "match"),
    [
        (
            "arm",
            {"ankle": 1.0, "knee": 1.0, "hip": 1.0, "shoulder": 1.0},
            {"shoulder": 0.0},
            "moves the held",
        ),
        ("tibia", {}, {}, "neither a joint of the model"),
        ("combination", {"ankle": 1.0, "elbow": 1.0}, {}, "neither a joint of the model"),
    ],
)
def test_a_generator_the_model_cannot_use_is_refused_in_one_line(generator, weights, held, match):
    model = build_human4(1.75, 75.0)
    coefficients = {**THIGH, "shoulder": [0.0]}
    with pytest.raises(ModelError, match=match) as err:
        joint_constraint(_vhc(generator, weights, coefficients), model.joint_names, "sit_to_stand", held)
    assert "\n" not in str(err.value)


def test_auto_takes_the_fitted_path_where_the_passive_joint_allows_it_and_the_feasible_one_elsewhere():
    from dynamics_cases import DEMO_POLYS, DEMO_RANGE, HUMAN_VHC

    from imupipe.dynamics.reduced import VirtualConstraint

    model = build_human4(1.80, 80.0)
    upright = VirtualConstraint.from_polynomials(model.joint_names, "ankle", HUMAN_VHC)
    auto = Config().control.constraint
    constraint, why = choose_constraint(auto, model, upright, (-0.05, 0.05))
    assert constraint == "fitted" and why.startswith("control.constraint = 'auto': alpha keeps its sign")
    # the demo's fitted sit-to-stand (knee generator): alpha = 0 twice with a passive ankle
    demo = VirtualConstraint.from_polynomials(model.joint_names, "knee", DEMO_POLYS)
    constraint, why = choose_constraint(auto, model, demo, DEMO_RANGE)
    assert constraint == "feasible" and why.count("knee = ") == 2 and "nearest path" in why
    assert choose_constraint("fitted", model, demo, DEMO_RANGE) == ("fitted", "control.constraint = 'fitted'")


def test_the_fitted_plan_starts_where_the_user_says_or_at_the_start_of_the_fitted_range():
    from dynamics_cases import DEMO_POLYS, DEMO_RANGE

    from imupipe.control.constraint_choice import FeasibleSettings, OrbitStart, plan_control
    from imupipe.dynamics.fitted_constraint import FittedConstraint
    from imupipe.dynamics.reduced import VirtualConstraint

    model = build_human4(1.80, 80.0)
    demo = VirtualConstraint.from_polynomials(model.joint_names, "knee", DEMO_POLYS)
    fitted = FittedConstraint(demo, DEMO_RANGE)
    feasible = FeasibleSettings(
        None, False, 0.05, None, 0.25, 0.25, None, {}, 1e3, 30.0, 60, 240
    )  # not used by the fitted constraint

    def plan(start: OrbitStart):
        return plan_control("fitted", start, feasible, model, fitted, None, (), "sit_to_stand")  # type: ignore[arg-type]

    default = plan(OrbitStart(None, 0.3, True))
    assert default.constraint == "fitted" and default.reason == "control.constraint = 'fitted'"
    assert default.theta0_rad == DEMO_RANGE[0] and not default.theta0_given
    assert (default.thetadot0_rad_s, default.theta_end_rad, default.stop_at_rest) == (0.3, None, True)
    assert default.polynomials == demo.polynomials() and default.feasible_block is None
    # the LQR weights: control.Q empty is the identity on the fitted constraint (the feasible defaults are not)
    assert default.q_weights == () and default.q_source == "identity (control.Q empty)"
    weighted = plan_control(
        "fitted",
        OrbitStart(None, 0.3, True),
        feasible,
        model,
        fitted,
        None,
        (),
        "sit_to_stand",
        [2.0] * 7,  # type: ignore[arg-type]
    )
    assert weighted.q_weights == (2.0,) * 7 and weighted.q_source == "control.Q"
    given = plan(OrbitStart(-0.4, 0.0, False))
    assert given.theta0_rad == -0.4 and given.theta0_given and not given.stop_at_rest
