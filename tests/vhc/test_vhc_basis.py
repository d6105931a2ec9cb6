"""The scaled Legendre basis: exact conversion to contract monomials, analytic derivatives, constrained
least squares, conditioning against raw powers of theta."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imupipe.vhc.basis import (
    SyncFunction,
    constrained_lstsq,
    legendre_design,
    monomial_design,
    monomial_roundoff_bound,
    particular_and_null_space,
    polyval_monomial,
)

# Subnormal coefficients have an absolute rounding floor (5e-324) that no relative bound covers.
coefs = st.lists(st.floats(-3, 3, allow_subnormal=False), min_size=1, max_size=8)
ranges = st.tuples(st.floats(-2.0, 1.0), st.floats(0.2, 2.0))


@settings(max_examples=60, deadline=None)
@given(coefs, ranges)
def test_monomial_conversion_is_exact(c, rng):
    lo, width = rng
    f = SyncFunction(lo, lo + width, np.array(c))
    th = np.linspace(lo, lo + width, 17)
    mono = f.monomial_coefficients()
    bound = monomial_roundoff_bound(mono, lo, lo + width) + 1e-14 * np.sum(np.abs(c))
    assert np.max(np.abs(polyval_monomial(mono, th) - f(th))) <= bound
    assert mono.size == len(c)


@settings(max_examples=40, deadline=None)
@given(coefs, ranges, st.floats(0.05, 0.95))
def test_derivatives_match_central_differences(c, rng, frac):
    lo, width = rng
    f = SyncFunction(lo, lo + width, np.array(c))
    th = np.array([lo + frac * width])
    h = 1e-5 * width
    fd1 = (f(th + h) - f(th - h)) / (2 * h)
    fd2 = (f(th + h) - 2 * f(th) + f(th - h)) / h**2
    scale = 1.0 + np.max(np.abs(c)) * 10.0 ** len(c) / width**2
    assert np.allclose(f.d1(th), fd1, atol=1e-6 * scale)
    assert np.allclose(f.d2(th), fd2, atol=1e-3 * scale)


def test_identity():
    f = SyncFunction.identity(-1.45, 0.02, 3)
    th = np.linspace(-1.45, 0.02, 9)
    assert np.allclose(f(th), th) and np.allclose(f.d1(th), 1.0) and np.allclose(f.d2(th), 0.0)
    assert np.allclose(f.monomial_coefficients(), [0, 1, 0, 0], atol=1e-15)


def test_constrained_lstsq_equals_kkt_and_meets_the_constraints():
    rng = np.random.default_rng(3)
    a, b = rng.standard_normal((50, 4)), rng.standard_normal(50)
    c, d = rng.standard_normal((2, 4)), rng.standard_normal(2)
    x = constrained_lstsq(a, b, c, d)
    kkt = np.block([[a.T @ a, c.T], [c, np.zeros((2, 2))]])
    ref = np.linalg.solve(kkt, np.concatenate([a.T @ b, d]))[:4]
    assert np.allclose(c @ x, d) and np.allclose(x, ref)
    assert np.allclose(constrained_lstsq(a, b), np.linalg.lstsq(a, b, rcond=None)[0])


@pytest.mark.parametrize("degree", range(1, 8))
def test_scaled_basis_is_well_conditioned(degree):
    th = np.linspace(-1.45, 0.0, 250)
    cond_legendre = np.linalg.cond(legendre_design(th, -1.45, 0.0, degree))
    cond_monomial = np.linalg.cond(monomial_design(th, degree))
    assert cond_legendre < 6.0
    assert cond_monomial > cond_legendre
    if degree >= 5:
        assert cond_monomial > 1e3


def test_particular_and_null_space_parametrise_every_solution():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(2, 5))
    c = np.vstack([a, a[0] + a[1]])  # rank 2: the third row is dependent
    d = c @ rng.normal(size=5)
    xp, null = particular_and_null_space(c, d)
    assert null.shape == (5, 3)
    np.testing.assert_allclose(null.T @ null, np.eye(3), atol=1e-12)
    for z in rng.normal(size=(4, 3)):
        np.testing.assert_allclose(c @ (xp + null @ z), d, atol=1e-12)
    np.testing.assert_allclose(xp, np.linalg.pinv(c) @ d, atol=1e-12)  # the minimum-norm solution
