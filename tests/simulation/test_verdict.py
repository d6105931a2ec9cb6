"""simulation.json's verdict: converging or not, in words and numbers, for each kind of result."""

import pytest

from imupipe.simulation.verdict import closed_loop_verdict


@pytest.mark.parametrize(
    ("doc", "converging", "words"),
    [
        (
            {"status": "diverged", "reason": "distance to the orbit 10.1 exceeds the bound 10"},
            False,
            "10.1 exceeds",
        ),
        (
            {
                "status": "completed",
                "arrived": True,
                "transverse_norm_initial": 0.13,
                "transverse_norm_at_arrival": 0.02,
                "arrival_delay_s": -0.3,
            },
            True,
            "converges: |x_perp| 0.13 at the start, 0.02 at the arrival (0.3 s early)",
        ),
        (
            {
                "status": "completed",
                "arrived": True,
                "transverse_norm_initial": 0.13,
                "transverse_norm_at_arrival": 0.7,
                "arrival_delay_s": 0.2,
            },
            False,
            "does not converge within the motion: |x_perp| 0.13 at the start, 0.7 at the arrival (0.2 s late)",
        ),
        (
            {
                "status": "completed",
                "arrived": False,
                "transverse_norm_initial": 0.1,
                "transverse_norm_at_arrival": 0.05,
            },
            False,
            "does not arrive",
        ),
        (
            {"status": "completed", "orbit_distance_per_period": [0.08, 0.02, 0.004]},
            True,
            "0.08 in the first",
        ),
        ({"status": "completed", "orbit_distance_per_period": [0.01, 0.02]}, False, "does not converge to"),
        ({"status": "completed", "orbit_distance_per_period": [0.01]}, None, "no trend"),
    ],
)
def test_verdicts(doc, converging, words):
    out = closed_loop_verdict(doc, 0.02)
    assert out["converging"] is converging
    assert words in out["verdict"] and "\n" not in out["verdict"]
    if converging is not None and doc.get("status") != "diverged":
        assert "from 0.02 rad off every joint" in out["verdict"]


@pytest.mark.parametrize(
    ("x0", "x1", "delay_s", "cause"),
    [
        (
            0.127,
            0.775,
            -1.85,
            "too little authority over its timing",
        ),  # default trial today: 1.85 of 3.13 s early
        (0.127, 0.775, -0.3, "other control.Q / control.R weights"),  # not early enough to blame the timing
        (0.143, 0.2, 0.4, "other control.Q / control.R weights"),  # late
        (0.0, 0.019, 0.0, "zero-order hold"),  # the exact start at 1 kHz: the hold's floor
        (0.02, 0.023, -0.2, "zero-order hold"),
    ],
)
def test_a_finite_motion_that_does_not_converge_names_the_likely_cause(x0, x1, delay_s, cause):
    doc = {
        "status": "completed",
        "arrived": True,
        "period_s": 3.13,
        "transverse_norm_initial": x0,
        "transverse_norm_at_arrival": x1,
        "arrival_delay_s": delay_s,
    }
    out = closed_loop_verdict(doc, 0.02)
    assert out["converging"] is False
    assert cause in out["verdict"] and "\n" not in out["verdict"]
    others = {
        "too little authority over its timing",
        "other control.Q / control.R weights",
        "zero-order hold",
    }
    assert not any(c in out["verdict"] for c in others - {cause})  # one cause, not a list of guesses
    # the timing's authority grows with the feasible motion's rate: its floor is named as a remedy only there
    assert ("control.feasible_min_rate_floor_rad_s" in out["verdict"]) == (
        cause == "too little authority over its timing"
    )


def test_a_converging_motion_has_no_advice():
    doc = {
        "status": "completed",
        "arrived": True,
        "period_s": 3.13,
        "transverse_norm_initial": 0.01,
        "transverse_norm_at_arrival": 0.005,
        "arrival_delay_s": -1.0,
    }
    out = closed_loop_verdict(doc)
    assert out["converging"] is True and out["verdict"].endswith("(1 s early)")


def _failing(exact: dict | None) -> dict:
    doc = {
        "status": "completed",
        "arrived": True,
        "transverse_norm_initial": 0.11,
        "transverse_norm_at_arrival": 0.158,
        "arrival_delay_s": -0.33,
        "period_s": 1.19,
    }
    if exact is not None:
        doc["exact_start"] = exact
    return doc


def test_a_loop_whose_exact_start_arrives_as_far_off_is_blamed_on_the_hold():
    """The momentum rise with arms forward (5xSTS, seed 308): from +0.02 0.11 -> 0.158, from the exact start
    0 -> 0.156 at 1 kHz: the hold, not the offset (with simulation.hold_compensation the loop converges)."""
    out = closed_loop_verdict(
        _failing({"arrived": True, "transverse_norm_at_arrival": 0.156, "control_rate_hz": 1000.0}), 0.02
    )
    assert out["converging"] is False
    assert out["verdict"].endswith(
        "(0.33 s early): from the motion's exact start the same sampled loop arrives at |x_perp| 0.156, so the"
        " zero-order hold at 1000 Hz leaves it, not the start's offset (simulation.hold_compensation = true"
        " evaluates the law half a sample ahead; a higher simulation.control_rate_hz lowers it)"
    )


@pytest.mark.parametrize(
    "exact",
    [
        None,
        {
            "arrived": True,
            "transverse_norm_at_arrival": 0.004,
            "control_rate_hz": 1000.0,
        },  # the hold adds little
        {"arrived": False, "diverged": "closed loop: distance to the orbit 11 > 10"},
    ],
)
def test_otherwise_the_verdict_names_the_start(exact):
    out = closed_loop_verdict(_failing(exact), 0.02)
    assert out["converging"] is False
    assert (
        "zero-order hold" not in out["verdict"] and "runs the body ahead through the motion" in out["verdict"]
    )
