"""The observability argument behind issue 4's missed 1.0 deg VHC target (``benchmarks/bench_artefact.py``).

An oracle that knows the true kinematics, segment lengths and mounting positions estimates each segment's
in-plane skin artefact from the measured accelerations. Checked here: its sensitivity matrix against the closed
form of a point on the shank, the oracle working when it is handed the artefact's exact time course (so the
machinery can find an artefact), and the claim itself on a seed nobody tuned to: with a generic smooth time
course the estimate is worse than the artefact for the trunk and the arm.
"""

from __future__ import annotations

import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from _benchmarks import load_benchmark

from imupipe.synth import SynthConfig
from imupipe.synth import kinematics as chain

bench = load_benchmark("bench_artefact")


@cache
def rows(seed: int) -> list[dict[str, Any]]:
    with tempfile.TemporaryDirectory() as d:
        return bench.run_seed(SynthConfig(seed=seed), Path(d))


def test_sensitivity_matches_the_closed_form_of_a_shank_point() -> None:
    """p = r e(φ), e = (sin φ, cos φ): p'' = r (φ'' e⊥ - φ'² e), e⊥ = (cos φ, -sin φ). Perturbing φ by c b(t):
    dp''/dc = r (b'' e⊥ - 2 φ' b' e - φ'' b e - φ'² b e⊥)."""
    body = chain.make_body(1.75, heading_rad=0.7)
    t = np.linspace(0.0, 2.0, 41)
    phi, dphi, ddphi = 0.3 * np.sin(t), 0.3 * np.cos(t), -0.3 * np.sin(t)
    q = np.column_stack([phi, np.zeros((t.size, 3))])
    qd = np.column_stack([dphi, np.zeros((t.size, 3))])
    qdd = np.column_stack([ddphi, np.zeros((t.size, 3))])
    b, db, ddb = t**2, 2.0 * t, 2.0 * np.ones_like(t)
    r = 0.27
    a = bench.sensitivity(body, [("shank", np.array([0.0, 0.0, r]))], q, qd, qdd, [(b, db, ddb)])
    e = np.column_stack([np.sin(phi), np.cos(phi)])
    e_perp = np.column_stack([np.cos(phi), -np.sin(phi)])
    expected = r * (
        ddb[:, None] * e_perp
        - 2.0 * (dphi * db)[:, None] * e
        - (ddphi * b)[:, None] * e
        - (dphi**2 * b)[:, None] * e_perp
    )
    np.testing.assert_allclose(a[:, 0].reshape(t.size, 2), expected, rtol=1e-6, atol=1e-7)
    # a distal segment's angle does not move a shank point
    np.testing.assert_allclose(a[:, 1:], 0.0, atol=1e-9)


def test_oracle_finds_an_artefact_whose_time_course_it_is_given() -> None:
    """Handed the synthetic bump exactly, the accelerometers pin the shank's and thigh's artefacts down to a
    fraction of their size: the oracle can see what is there to be seen."""
    exact = [r for r in rows(203) if r["basis"] == "exact" and r["segment"] in ("shank", "thigh")]
    err = np.array([r["error_deg"] for r in exact])
    art = np.array([r["artefact_deg"] for r in exact])
    assert err.size == 12
    assert np.median(err / art) < 0.6, (err, art)


def test_a_generic_artefact_is_not_observable_for_trunk_and_arm() -> None:
    """With a generic smooth time course (sines vanishing at both rests) the oracle's estimate of the trunk's and
    the arm's artefact is larger than the artefact itself in most transitions: correcting would add error."""
    generic = [r for r in rows(203) if r["basis"] != "exact" and r["segment"] in ("trunk", "arm")]
    worse = [r["error_deg"] > r["artefact_deg"] for r in generic]
    assert len(worse) == 24
    assert sum(worse) >= 18, sum(worse)
