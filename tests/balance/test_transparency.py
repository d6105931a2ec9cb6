"""Transparency: the limits of eq. 4.66-4.67 and a beta sweep on a two-link leg."""

import numpy as np
import pinocchio as pin
import pytest

from imupipe.balance.transparency import (
    AssistedSimParams,
    WearerModel,
    beta_sweep,
    mixed_reference,
    simulate_assisted,
)
from imupipe.balance.zmp import SupportGeometry
from imupipe.errors import ConfigError


def test_mixed_reference_limits():
    rng = np.random.default_rng(0)
    j = np.eye(3) + 0.2 * rng.normal(size=(3, 3))
    u, qd_p = rng.normal(size=3), rng.normal(size=3)
    r_u = np.diag([1.0, 0.0, 0.0])
    eye = np.eye(3)
    # Tutoring: the cycle alone.
    np.testing.assert_allclose(mixed_reference(u, qd_p, j, r_u, eye, 0.0), np.linalg.solve(j, u))
    # Full authority (eq. 4.69-4.70): the wearer's own velocities.
    np.testing.assert_allclose(mixed_reference(u, qd_p, j, np.zeros((3, 3)), eye, 1.0), qd_p)
    with pytest.raises(ConfigError):
        mixed_reference(u, qd_p, j, r_u, eye, 1.5)


def _leg():
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "ankle")
    model.appendBodyToJoint(
        j1, pin.Inertia(8.0, np.array([0, 0, 0.25]), np.diag([0.1, 0.1, 0.01])), pin.SE3.Identity()
    )
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0, 0, 0.45])), "knee")
    model.appendBodyToJoint(
        j2, pin.Inertia(50.0, np.array([0, 0, 0.4]), np.diag([2.0, 2.0, 0.2])), pin.SE3.Identity()
    )
    return model


def _plan():
    t = np.linspace(0, 2, 201)
    s = 10 * (t / 2) ** 3 - 15 * (t / 2) ** 4 + 6 * (t / 2) ** 5
    sd = (30 * (t / 2) ** 2 - 60 * (t / 2) ** 3 + 30 * (t / 2) ** 4) / 2
    sdd = (60 * (t / 2) - 180 * (t / 2) ** 2 + 120 * (t / 2) ** 3) / 4
    amp = np.array([0.3, -0.6])
    return t, np.outer(s, amp), np.outer(sd, amp), np.outer(sdd, amp)


def test_tutoring_tracks_and_transparency_trades_tracking_for_compliance():
    model = _leg()
    t, q, qd, qdd = _plan()
    wearer = WearerModel(share=0.3, delay_s=0.05, noise_nm=0.5)  # gives the share the controller expects
    rows = beta_sweep(
        model,
        t,
        q,
        qd,
        qdd,
        wearer=wearer,
        params=AssistedSimParams(dt_s=0.002),
        betas=(0.0, 1.0),
        support=SupportGeometry(),
    )
    tutoring, transparent = rows
    assert tutoring["tracking_rms_deg"] < 1.0
    # With beta = 1 the wearer's excess torque moves the leg off the plan, and the exoskeleton pushes less.
    assert transparent["tracking_rms_deg"] > tutoring["tracking_rms_deg"]
    assert np.isfinite(tutoring["zmp_margin_min_m"])


def test_pushed_simulation_that_falls_is_flagged():
    model = _leg()
    t, q, qd, qdd = _plan()
    # A wearer who pushes the whole leg forward far beyond the plan, with a transparent exoskeleton: the ZMP
    # leaves the foot (negative margin).
    lean = q + np.outer(np.clip(t, 0, None), [0.25, 0.0])
    r = simulate_assisted(
        model,
        t,
        lean,
        qd + np.array([0.25, 0.0]),
        qdd,
        wearer=WearerModel(share=0.0, noise_nm=0.0),
        params=AssistedSimParams(beta=0.0),
        support=SupportGeometry(),
    )
    assert r.zmp_margin_min_m < 0


def test_inertia_scaled_inner_loop_and_its_corrective_torque():
    """bandwidth_rad_s > 0: gains M(q) w^2, M(q) 2 zeta w; the corrective torque is the exoskeleton torque less
    its feed-forward share of the inverse dynamics (recomputed here with RNEA)."""
    model = _leg()
    data = model.createData()
    t, q, qd, qdd = _plan()
    p = AssistedSimParams(bandwidth_rad_s=20.0, dt_s=0.002, nominal_share=0.3)
    r = simulate_assisted(
        model, t, q, qd, qdd, wearer=WearerModel(share=0.5, delay_s=0.0, noise_nm=0.0), params=p
    )
    tid = np.array(
        [
            pin.rnea(
                model,
                data,
                r.q_des[k],
                np.array([np.interp(r.time_s[k], t, qd[:, j]) for j in range(2)]),
                np.array([np.interp(r.time_s[k], t, qdd[:, j]) for j in range(2)]),
            )
            for k in range(len(r.time_s))
        ]
    )
    np.testing.assert_allclose(r.tau_corrective_nm, r.tau_exo_nm - 0.7 * tid, atol=1e-9)
    # tutoring against a wearer who gives 0.2 of the inverse dynamics too much: the feedback takes it back
    # (quasi-statically the corrective torque is minus the excess), and the plan is tracked within a few deg
    excess = 0.2 * tid
    late = r.time_s > 0.5
    assert np.corrcoef(r.tau_corrective_nm[late].ravel(), -excess[late].ravel())[0, 1] > 0.9
    assert np.degrees(r.tracking_rms_rad) < 5.0
    assert np.all(r.dq_rad[0] == 0.0) and r.damping_nms.min() >= AssistedSimParams().assist.min_damping_nms


def test_assisted_params_are_checked():
    with pytest.raises(ConfigError, match="beta"):
        AssistedSimParams(beta=1.2)
    with pytest.raises(ConfigError, match="too coarse"):
        AssistedSimParams(bandwidth_rad_s=300.0, dt_s=0.002)
