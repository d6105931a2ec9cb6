"""``"auto"`` takes the arm (shoulder, arm segment) as the motion generator only when no coordinate of the legs and
trunk is monotonic enough: an arm that moves monotonically is a strategy (pushing on armrests), not the rise."""

from __future__ import annotations

import numpy as np
from motion_truth import make_case

from imupipe.motion.generator import ARM_COORDINATES, choose_generator
from imupipe.motion.phases import detect_phases

BODY = ("ankle", "knee", "hip", "shank", "thigh", "trunk")


def _with_monotone_arm(case, bump_body: bool):
    """The case with its shoulder twice the measured thigh angle (monotone in every phase, its uncertainty twice the
    thigh's, the others exact cubics of it: the residuals tie and the SNR, twice the thigh's range over twice its
    noise, would not decide against it); with ``bump_body`` a 0.3-rad reversal in the middle of every transition on
    every coordinate of the legs and trunk."""
    q = {k: v.copy() for k, v in case.q.items()}
    q_std = {k: v.copy() for k, v in case.q_std.items()}
    q["shoulder"] = 2.0 * case.q["thigh"]
    q_std["shoulder"] = 2.0 * case.q_std["thigh"]
    q["arm"] = q["trunk"] + q["shoulder"]
    phases = detect_phases(case.time_s, case.q, case.qd).transitions
    if bump_body:
        for ph in phases:
            mid = (ph.start_index + ph.end_index) // 2
            k = np.arange(case.time_s.size)
            bump = 0.3 * np.exp(-0.5 * ((k - mid) / 4.0) ** 2)
            for name in BODY:
                sign = 1.0 if (q[name][ph.end_index] < q[name][ph.start_index]) else -1.0
                q[name] = q[name] + sign * bump  # against the motion: a reversal
    return q, q_std, phases


def test_a_monotone_arm_does_not_displace_the_thigh():
    case = make_case(0)
    q, q_std, phases = _with_monotone_arm(case, bump_body=False)
    choice = choose_generator(case.time_s, q, q_std, phases)
    assert all(ph.scores["shoulder"].monotonic for ph in choice.phases)  # a candidate the old rule ranked
    assert choice.name == "thigh" and choice.name not in ARM_COORDINATES
    assert set(choice.constraint_residual_rad) <= set(BODY)


def test_the_arm_serves_when_no_body_coordinate_can():
    case = make_case(0)
    q, q_std, phases = _with_monotone_arm(case, bump_body=True)
    choice = choose_generator(case.time_s, q, q_std, phases)
    assert choice.name == "shoulder"
    assert not any(all(ph.scores[n].monotonic for ph in choice.phases) for n in BODY)
