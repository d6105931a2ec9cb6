"""Per-phase degree choice of the VHC fit (nested fits against the angles' uncertainty, select_degree).

select_degree finds the true degree of a synthetic polynomial relation and matches numpy's own least-squares
fit of that degree; fit_vhc with q_std raises the degree only where the cubic cannot follow the relation, keeps
the pooled (controller's) fits at ``degree``, holds sum_j w_j phi_j = theta with mixed degrees, and without
q_std (or with max_degree None) is the seed's fixed cubic bit for bit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "motion"))

from motion_truth import make_case  # noqa: E402

from imupipe.motion.generator import choose_generator  # noqa: E402
from imupipe.motion.phases import detect_phases  # noqa: E402
from imupipe.vhc.basis import scale  # noqa: E402
from imupipe.vhc.degree import select_degree  # noqa: E402
from imupipe.vhc.fit import VhcParams, fit_vhc  # noqa: E402

LO, HI = -1.6, -0.05  # a thigh-like theta range [rad]


def theta_samples(n: int = 300) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)
    return LO + (HI - LO) * (3 * s**2 - 2 * s**3)


def legendre_relation(theta: np.ndarray, degree: int, rng: np.random.Generator) -> np.ndarray:
    """A random polynomial of exactly ``degree`` in the scaled theta: every Legendre coefficient >= 0.1 rad."""
    coef = rng.uniform(0.1, 0.3, degree + 1) * rng.choice([-1.0, 1.0], degree + 1)
    return np.polynomial.legendre.legval(scale(theta, LO, HI), coef)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(3, 7), st.floats(0.05, 0.5))
def test_the_true_degree_of_a_polynomial_relation_is_found(seed, degree, noise_deg):
    """White noise of sigma, the uncertainty given 1.5 sigma (q_std bounds the white noise from above): every
    lower degree misses the top fit by the true top term (coefficient >= 0.1 rad >> sigma); the true one
    differs from it by fitted noise only (chi-square, far below the 99 % quantile at 1/2.25 of its scale)."""
    rng = np.random.default_rng(seed)
    th = theta_samples()
    sigma = np.deg2rad(noise_deg)
    y = legendre_relation(th, degree, rng) + sigma * rng.standard_normal(th.size)
    f = select_degree(th, y, LO, HI, min_degree=3, max_degree=9, noise_rad=1.5 * sigma)
    assert f.degree == degree
    # the chosen fit is the plain least squares of that degree: numpy's Polynomial.fit as the reference
    ref = np.polynomial.Polynomial.fit(th, y, degree)
    grid = np.linspace(LO, HI, 51)
    assert np.max(np.abs(f(grid) - ref(grid))) < 1e-9


def test_an_exact_cubic_stays_cubic_and_a_relation_beyond_max_degree_gets_max_degree():
    th = theta_samples()
    rng = np.random.default_rng(3)
    assert (
        select_degree(
            th, legendre_relation(th, 3, rng), LO, HI, min_degree=3, max_degree=9, noise_rad=0.0
        ).degree
        == 3
    )
    y9 = legendre_relation(th, 9, rng)
    f = select_degree(th, y9, LO, HI, min_degree=3, max_degree=6, noise_rad=np.deg2rad(0.1))
    assert f.degree == 6
    ref = np.polynomial.Polynomial.fit(th, y9, 6)
    assert np.max(np.abs(f(th) - ref(th))) < 1e-9


def test_degrees_the_samples_cannot_determine_are_not_tried():
    th = np.linspace(LO, HI, 6)  # six samples: degree 5 at most
    y = np.sin(4 * th)
    f = select_degree(th, y, LO, HI, min_degree=3, max_degree=9, noise_rad=1e-12)
    assert f.degree == 5 and np.max(np.abs(f(th) - y)) < 1e-9


def test_rest_points_are_kept_at_every_degree():
    th = theta_samples()
    y = legendre_relation(th, 6, np.random.default_rng(5))
    rest = [(LO, 0.2), (HI, -0.1)]
    f = select_degree(th, y, LO, HI, min_degree=3, max_degree=8, noise_rad=np.deg2rad(0.05), rest=rest)
    assert f.degree > 3
    assert f(np.array([LO, HI])) == pytest.approx([0.2, -0.1], abs=1e-10)


def bumped_case(bump_deg: float = 3.0):
    """The kinematic truth case with a degree-5 term of ``bump_deg`` in the shoulder's relation to theta
    (and in the arm, trunk + shoulder), per transition."""
    case = make_case(4)
    phases = detect_phases(case.time_s, case.q, case.qd).transitions
    choice = choose_generator(case.time_s, case.q, case.q_std, phases)
    q = {k: v.copy() for k, v in case.q.items()}
    for ph in choice.phases:
        sl = slice(ph.start_index, ph.end_index + 1)
        th = ph.theta.theta_rad
        lo, hi = np.nanmin(th), np.nanmax(th)
        bump = np.deg2rad(bump_deg) * np.polynomial.legendre.legval(scale(th, lo, hi), [0, 0, 0, 0, 0, 1.0])
        q["shoulder"][sl] += bump
        q["arm"][sl] += bump
    # q_std bounds the white noise of q and of theta carried by the slope (about 1.4 sigma for a slope 1)
    q_std = {k: 1.5 * v for k, v in case.q_std.items()}
    return case, choice, q, q_std


def test_fit_vhc_raises_the_degree_only_where_the_cubic_cannot_follow():
    case, choice, q, q_std = bumped_case()
    vhc = fit_vhc(case.time_s, q, case.qd, choice, q_std=q_std)
    assert vhc.degree == 3
    raised = []  # the cubic coordinates: a 99 % test raises a true degree rarely (here 1 of 30)
    for fit in vhc.phases:
        degrees = fit.diagnostics["degrees"]
        assert degrees["shoulder"] == 5 and degrees["arm"] == 5, degrees
        raised += [(k, d) for k, d in degrees.items() if k not in ("shoulder", "arm") and d != 3]
        assert len(fit.coefficients()["shoulder"]) == 6 and len(fit.coefficients()["knee"]) == 4
        assert fit.to_json()["degrees"] == degrees
    assert len(raised) <= 2 and all(d == 4 for _, d in raised), raised
    for pooled in vhc.pooled:  # the controller's constraint keeps vhc.degree
        assert all(f.degree == 3 for f in pooled.functions.values())
        assert "degrees" not in pooled.diagnostics


def test_fit_vhc_without_q_std_or_max_degree_is_the_fixed_cubic():
    case, choice, q, q_std = bumped_case()
    plain = fit_vhc(case.time_s, q, case.qd, choice)
    fixed = fit_vhc(case.time_s, q, case.qd, choice, q_std=q_std, params=VhcParams(max_degree=None))
    for a, b in zip(plain.phases, fixed.phases, strict=True):
        assert a.coefficients() == b.coefficients()
        assert all(f.degree == 3 for f in a.functions.values())
    assert [p.coefficients() for p in plain.pooled] == [p.coefficients() for p in fixed.pooled]


def test_mixed_degrees_still_hold_the_combination_generator_exactly():
    """thigh = ankle + knee: a degree-5 term in the knee alone lifts the ankle's correction to degree 5 too, and
    ankle + knee = theta holds to rounding."""
    case = make_case(4)
    phases = detect_phases(case.time_s, case.q, case.qd).transitions
    choice = choose_generator(case.time_s, case.q, case.q_std, phases)
    assert choice.name == "thigh" and choice.weights == {"ankle": 1.0, "knee": 1.0}
    q = {k: v.copy() for k, v in case.q.items()}
    for ph in choice.phases:
        sl = slice(ph.start_index, ph.end_index + 1)
        th = ph.theta.theta_rad
        x = scale(th, np.nanmin(th), np.nanmax(th))
        q["knee"][sl] += np.deg2rad(3.0) * np.polynomial.legendre.legval(x, [0, 0, 0, 0, 0, 1.0])
    vhc = fit_vhc(case.time_s, q, case.qd, choice, q_std={k: 1.5 * v for k, v in case.q_std.items()})
    for fit in vhc.phases:
        assert fit.diagnostics["degrees"]["knee"] == 5
        assert fit.functions["ankle"].degree == fit.functions["knee"].degree == 5
        grid = np.linspace(*fit.theta_range, 41)
        assert np.max(np.abs(fit.functions["ankle"](grid) + fit.functions["knee"](grid) - grid)) < 1e-12


def test_nan_uncertainty_keeps_the_configured_degree():
    case, choice, q, q_std = bumped_case()
    q_std["shoulder"] = np.full_like(q_std["shoulder"], np.nan)
    vhc = fit_vhc(case.time_s, q, case.qd, choice, q_std=q_std)
    assert all(f.diagnostics["degrees"]["shoulder"] == 3 for f in vhc.phases)
    assert all(f.diagnostics["degrees"]["arm"] == 5 for f in vhc.phases)
