"""Seed 003's closed-form passivity conditions against an independent frequency-domain positive-real test."""

import numpy as np
import pytest

from imupipe.balance.admittance import (
    AdmittanceParams,
    admittance_report,
    apparent_admittance,
    frequency_check,
    passivity_conditions,
)
from imupipe.balance.assist import AssistParams, admittance_step, variable_gains
from imupipe.errors import ConfigError


def _random(rng, **kw):
    base = dict(
        m_r=rng.uniform(0.5, 5),
        b_r=rng.uniform(0.1, 10),
        m_ps=rng.uniform(0, 1),
        k_r=rng.uniform(1, 20),
        k_p=rng.uniform(0.1, 5),
    )
    base.update(kw)
    return AdmittanceParams(**base)


def _verdicts(make, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        p = make(rng)
        conds = [c for c in passivity_conditions(p).values() if c.applies]
        assert conds, p
        out.append((all(c.satisfied for c in conds), frequency_check(p).passive))
    return out


EXACT = {
    "inertia (3.48-3.49)": lambda r: _random(r, m_v=r.uniform(0.1, 8), k_i=r.choice([0.0, r.uniform(0, 3)])),
    "damping (3.51-3.52)": lambda r: _random(r, m_v=0.0, b_v=r.uniform(0.1, 50), k_i=r.uniform(0, 50)),
    "stiffness (3.54)": lambda r: _random(r, m_v=0.0, k_v=r.uniform(1, 1000), k_i=r.uniform(0, 5)),
    "feed-forward (3.56-3.57)": lambda r: _random(
        r,
        m_v=r.uniform(0.1, 8),
        k_i=r.uniform(0, 3),
        mu_ff=r.uniform(0, 0.05),
        beta_ff=r.uniform(0, 0.2),
        g_f=r.uniform(0, 2),
    ),
    "force filter (3.61)": lambda r: _random(r, m_v=r.uniform(0.1, 8), tau_f=r.uniform(0, 0.01)),
    "post-sensor compensation, fast (3.64)": lambda r: _random(
        r, m_v=r.uniform(0.1, 8), mu_c=r.uniform(0, 1), tau_c=1e-6
    ),
}


@pytest.mark.parametrize("case", sorted(EXACT))
def test_closed_form_equals_frequency_check(case):
    verdicts = _verdicts(EXACT[case], 120, seed=sorted(EXACT).index(case))
    assert all(a == b for a, b in verdicts)
    if "stiffness" not in case:  # k_v < 0 is rejected up front, so eq. 3.54 always holds there
        # Both outcomes occur, so the agreement is not trivial.
        assert {a for a, _ in verdicts} == {True, False}


def test_post_sensor_compensation_with_lag_is_only_necessary():
    # With a slow compensation filter, eq. 3.64 (a low-frequency result) is necessary but not sufficient.
    verdicts = _verdicts(
        lambda r: _random(r, m_v=r.uniform(0.1, 8), mu_c=r.uniform(0, 1), tau_c=r.uniform(0.001, 0.05)),
        150,
        3,
    )
    assert not any(fc and not cf for cf, fc in verdicts)


def test_mass_damper_condition_is_sufficient():
    verdicts = _verdicts(
        lambda r: _random(r, m_v=r.uniform(0.1, 8), b_v=r.uniform(0.1, 50), k_i=r.uniform(0, 10)), 150, 4
    )
    assert not any(cf and not fc for cf, fc in verdicts)
    assert any(cf for cf, _ in verdicts) and any(not cf for cf, _ in verdicts)


def test_baseline_transfer_function_is_eq_3_45():
    p = AdmittanceParams(m_r=2.0, b_r=3.0, m_ps=0.4, k_r=5.0, k_p=1.5, k_i=0.7, m_v=2.5)
    kp, ki = p.K_p, p.K_I
    s = np.array([0.3j, 2.0 + 1j, 17j, 1e3j])
    a2 = p.m_v * (p.m_r + p.m_ps)
    a1 = p.b_r * p.m_v + (p.m_ps + p.m_v) * kp
    a0 = (p.m_ps + p.m_v) * ki
    expected = (p.m_v * s**2 + kp * s + ki) / (s * (a2 * s**2 + a1 * s + a0))
    np.testing.assert_allclose(apparent_admittance(p)(s), expected, rtol=1e-12)
    # k_I > 0 with pure virtual inertia is never passive (eq. 3.49), whatever m_v.
    assert not frequency_check(p).passive
    assert not admittance_report(p)["passive"]


def test_report_shape_and_bad_parameters():
    rep = admittance_report(AdmittanceParams())
    assert set(rep) >= {"parameters", "conditions", "passive"}
    assert rep["passive"] is True and rep["frequency_check"]["passive"] is True
    with pytest.raises(ConfigError):
        AdmittanceParams(m_v=0.0)


def test_variable_gains_follow_intention():
    p = AssistParams()
    b, k = variable_gains(np.array([5.0, -5.0]), np.array([10.0, 10.0]), np.array([1.0, 1.0]), p)
    assert b[0] == pytest.approx(p.damping_pos_nms + 0.5 * p.alpha_pos)
    assert b[1] == pytest.approx(p.damping_neg_nms - 0.5 * p.alpha_neg)
    assert k[0] > p.stiffness_pos_nm > k[1]


def test_share_cap_bounds_the_gains_where_the_required_torque_vanishes():
    th, tid, qd = np.array([5.0, 5.0, -5.0]), np.array([1e-9, 10.0, 1e-9]), np.array([1.0, 1.0, 1.0])
    b_free, _ = variable_gains(th, tid, qd, AssistParams())
    assert b_free[0] > 1e6  # the bare ratio diverges
    p = AssistParams(max_share=2.0)
    b, k = variable_gains(th, tid, qd, p)
    assert b[0] == pytest.approx(p.damping_pos_nms + 2.0 * p.alpha_pos)
    assert k[0] == pytest.approx(p.stiffness_pos_nm + 2.0 * p.beta_pos)
    assert b[1] == b_free[1]  # below the cap nothing changes
    assert b[2] == pytest.approx(max(p.damping_neg_nms - 2.0 * p.alpha_neg, p.min_damping_nms))
    with pytest.raises(ConfigError):
        AssistParams(max_share=0.0)


@pytest.mark.parametrize("inertia", [0.0, 0.5])
def test_admittance_step_converges_to_static_deflection(inertia):
    dq, dqd = np.zeros(1), np.zeros(1)
    b, k, torque = np.array([5.0]), np.array([50.0]), np.array([2.0])
    for _ in range(20000):
        dq, dqd = admittance_step(dq, dqd, torque, b, k, dt_s=1e-3, inertia_kg_m2=inertia)
    np.testing.assert_allclose(dq, torque / k, rtol=1e-6)
