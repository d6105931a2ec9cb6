"""balance.json of a simulated closed loop that diverged: the ZMP metres off the feet is flagged non-physical with
its cause (the divergence), not counted as falling risk (issue 12: a margin of -395 m reported as a fall)."""

from types import SimpleNamespace

import numpy as np

from imupipe.balance.interaction import _simulated
from imupipe.balance.zmp import SupportGeometry
from imupipe.dynamics.urdf import build_human4


def _diverging_loop():
    """Standing sway for 1 s, then every joint blowing up exponentially (rate 12/s) - a loop leaving its orbit."""
    t = np.arange(0.0, 1.6, 0.001)
    grow = np.where(t > 1.0, np.expm1(12.0 * np.clip(t - 1.0, 0, None)), 0.0)
    base = 0.02 * np.sin(2.0 * t)
    q = np.column_stack([base + 0.02 * grow, -0.03 * grow, 0.05 * grow, 0.0 * grow])
    qd = np.gradient(q, t, axis=0)
    return SimpleNamespace(t_s=t, q=q, qd=qd)


def test_a_diverged_loop_has_non_physical_zmp_outside_the_falling_risk():
    model = build_human4(1.75, 75.0)
    sim = _diverging_loop()
    reason = "distance to the orbit 10.1 exceeds the bound 10"
    track, doc = _simulated(model, sim, ("diverged", reason), None, SupportGeometry())
    nonphys = doc["non_physical"]
    assert nonphys["samples"] > 0 and nonphys["intervals"] and nonphys["intervals_total"] >= 1
    assert all(
        i["start_s"] >= 0.99 for i in nonphys["intervals"]
    )  # only in the blow-up (from its kink at 1 s)
    causes = " ".join(i["cause"] for i in nonphys["intervals"])
    assert "floor pulling the body down" in causes and "outside the support" in causes
    worst = min(i["zmp_margin_min_m"] for i in nonphys["intervals"] if i["zmp_margin_min_m"] is not None)
    assert worst < -SupportGeometry().zmp_physical_limit_m
    # the minimum margin and the risk come from the physical samples only
    assert doc["zmp_margin_min_m"] >= -SupportGeometry().zmp_physical_limit_m
    mask = track.nonphysical
    assert mask is not None and mask.sum() == nonphys["samples"]
    assert not np.any(track.risk & mask)
    for r in doc["falling_risk_intervals"]:
        inside = (sim.t_s >= r["start_s"]) & (sim.t_s <= r["end_s"])
        assert not mask[inside].all()
    text = nonphys["diagnosis"]
    assert "diverged" in text and reason in text and "not a balance finding" in text and "\n" not in text
