"""The plausibility checks of every reader (:mod:`imupipe.io.plausible`) against their plain formulations: the
rows beyond a limit (the one-pass test without a temporary decides as ``max |value| <= limit`` does) and the
orientations that are not rotations (the in-place norm test), on blocks with NaN, infinities and values at the
limits."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from imupipe.io.plausible import (
    MAX_ABS_ACC_MPS2,
    MAX_ABS_GYR_RAD_S,
    MAX_ABS_MAG_AU,
    QUAT_NORM_TOL,
    implausible_rows,
    not_unit_quaternion_rows,
)

LIMITS = {"Acc": MAX_ABS_ACC_MPS2, "Gyr": MAX_ABS_GYR_RAD_S, "Mag": MAX_ABS_MAG_AU}


def _values(limit: float):
    """Floats around a limit: ordinary ones, the limit itself and just past it, NaN and both infinities."""
    return st.one_of(
        st.floats(-2 * limit, 2 * limit, allow_nan=False),
        st.sampled_from([limit, -limit, np.nextafter(limit, np.inf), -np.nextafter(limit, np.inf)]),
        st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -0.0]),
    )


@st.composite
def blocks(draw):
    n = draw(st.integers(0, 12))
    out = {}
    for name, limit in LIMITS.items():
        if draw(st.booleans()):
            out[name] = np.array(
                draw(st.lists(_values(limit), min_size=3 * n, max_size=3 * n)), dtype=float
            ).reshape(n, 3)
    return out


@settings(max_examples=300, deadline=None)
@given(b=blocks())
def test_implausible_rows_are_the_rows_beyond_a_limit(b):
    rows, what = implausible_rows({k: v.copy() for k, v in b.items()})
    expected = sorted(
        {
            int(r)
            for name, v in b.items()
            for r in np.flatnonzero((np.abs(np.nan_to_num(v, nan=0.0)) > LIMITS[name]).any(axis=1))
        }
    )
    assert rows.tolist() == expected
    assert (what is None) == (not expected)
    if expected:
        assert "beyond" in what


@settings(max_examples=300, deadline=None)
@given(
    rows=st.lists(
        st.one_of(
            st.lists(st.floats(-1.5, 1.5, allow_nan=False), min_size=4, max_size=4),
            st.just([np.nan] * 4),
            st.just([1.0, 0.0, 0.0, np.inf]),
            st.just([np.sqrt(1.0 + QUAT_NORM_TOL), 0.0, 0.0, 0.0]),
        ),
        max_size=12,
    )
)
def test_not_unit_quaternion_rows_are_those_off_the_unit_norm(rows):
    quat = np.array(rows, dtype=float).reshape(-1, 4)
    before = quat.copy()
    bad, holding = not_unit_quaternion_rows(quat)
    with np.errstate(invalid="ignore", over="ignore"):
        norm2 = np.einsum("ij,ij->i", quat, quat)  # the same sum order: only the in-place test differs
        expected = np.flatnonzero(~(np.abs(norm2 - 1.0) <= QUAT_NORM_TOL) & ~np.isnan(norm2))
    assert bad.tolist() == expected.tolist() and holding == int(np.sum(~np.isnan(norm2)))
    np.testing.assert_array_equal(quat, before)  # the input is not modified
