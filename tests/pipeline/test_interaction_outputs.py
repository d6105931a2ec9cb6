"""balance.json and admittance.json in a run's folder: contract keys, and values checked independently."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from imupipe.balance.admittance import AdmittanceParams, frequency_check


def test_balance_json(run_dir: Path) -> None:
    doc = json.loads((run_dir / "balance.json").read_text())
    assert {"zmp_margin_min_m", "support_polygon_m", "falling_risk_intervals"} <= set(doc)
    lo, hi = doc["support_polygon_m"]["standing"]
    assert lo < 0 < hi
    rec = doc["recorded"]
    # Quiet standing and seated rests dominate: the ZMP stays within a metre of the ankle, and the cart-table
    # approximation is close to the multibody ZMP for this slow motion.
    assert -1.0 < rec["zmp_x_range_m"][0] < rec["zmp_x_range_m"][1] < 1.0
    assert rec["zmp_multibody_vs_cart_table_rms_m"] < 0.05
    # Every risk interval is reported with its minimum margin below the threshold.
    for iv in doc["falling_risk_intervals"]:
        assert iv["start_s"] <= iv["end_s"]
        assert iv["min_margin_m"] is None or iv["min_margin_m"] < doc["margin_threshold_m"]
    assert doc["zmp_margin_min_m"] == min(
        [iv["min_margin_m"] for iv in doc["falling_risk_intervals"] if iv["min_margin_m"] is not None]
        or [doc["zmp_margin_min_m"]]
    )


def test_admittance_json(run_dir: Path) -> None:
    doc = json.loads((run_dir / "admittance.json").read_text())
    assert {"parameters", "conditions", "passive"} <= set(doc)
    p = AdmittanceParams(**doc["parameters"])
    assert doc["passive"] == frequency_check(p).passive  # the default loop is in an exact-condition case
    assert all(np.isfinite(c["value"]) for c in doc["conditions"].values())
