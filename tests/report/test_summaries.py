"""The stages' typed summaries: headline keys that do not apply are left out (as the stages always did), the
values that could not be measured stay (as null), and the order is the report's."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from imupipe.report.status import RunReport, StageReport, StageStatus
from imupipe.report.summaries import (
    SIMULATION_HEADLINE,
    ControlSummary,
    FusionSummary,
    InteractionSummary,
    ModelSummary,
    SimulationSummary,
)
from imupipe.report.table import report_headline, stage_headline

fraction = st.one_of(st.none(), st.floats(0.0, 1.0))


@given(st.integers(0, 50), fraction, fraction)
def test_fusion_headline_leaves_out_what_does_not_apply(
    rows: int, acc: float | None, mag: float | None
) -> None:
    s = FusionSummary({"a": {}, "b": {}}, "9axis", {"enabled": True}, ("w",), rows, acc, mag)
    h = s.headline()
    assert list(h)[:2] == ["sensors", "mode"] and h["sensors"] == 2
    assert ("rows_without_orientation" in h) == (rows > 0)
    assert ("max_acc_gated_fraction" in h) == (acc is not None)
    assert ("max_mag_gated_fraction" in h) == (mag is not None)
    assert list(s.to_json()) == ["sensors", "headline", "quality", "warnings"] and s.warnings == ("w",)


def test_simulation_figures_keep_nulls_and_drop_what_the_document_lacks() -> None:
    doc = {
        "converging": False,
        "distance_at_divergence": None,  # measured as not finite: null, kept
        "status": "diverged",
        "reason": "distance 11 exceeds 10",
        "peak_torque_nm": {"knee": 1.0},  # not a headline figure
    }
    s = SimulationSummary.from_simulation_json(doc)
    assert list(s.headline()) == ["status", "reason", "distance_at_divergence", "converging"]
    assert s.headline()["distance_at_divergence"] is None and s.status == "diverged"
    assert set(s.headline()) <= set(SIMULATION_HEADLINE)


def test_control_summary_from_its_document() -> None:
    doc = {
        "generator": "thigh",
        "kind": "finite_horizon",
        "period_s": 3.0,
        "riccati_residual": 1e-10,
        "closed_loop_multipliers": [[0.3, 0.4], [0.1, 0.0]],
        "constraint": "feasible",
        "validity": {"orbit_within_fitted_range": True, "passive_joints_allowing_the_path": []},
        "feasible_constraint": {"rms_deviation_deg": {"ankle": 1.234, "knee": 2.0}},
    }
    s = ControlSummary.from_control_json(doc, 0.5)
    h = s.headline()
    assert math.isclose(h["max_closed_loop_multiplier"], 0.5)
    assert h["path_passable_with_passive"] == "none" and h["feasible_rms_deg"] == "ankle 1.23,knee 2.00"
    assert s.to_json()["riccati_solve_time_s"] == 0.5
    fitted = ControlSummary.from_control_json(
        {**doc, "closed_loop_multipliers": [], "constraint": "fitted", "feasible_constraint": None}, 0.1
    )
    assert (
        "max_closed_loop_multiplier" not in fitted.headline() and "feasible_rms_deg" not in fitted.headline()
    )


def test_interaction_headline_leaves_out_unknown_figures() -> None:
    balance = {
        "zmp_margin_min_m": None,
        "falling_risk_intervals": [],
        "recorded": {"non_physical": {"samples": 0}},
        "simulated": {"status": "none", "reason": "no closed-loop simulation ran"},
    }
    s = InteractionSummary.from_documents(balance, {"passive": True, "loop": {}}, ())
    assert s.headline() == {
        "falling_risk_intervals": 0,
        "simulated": "none",
        "admittance_passive": True,
        "betas": 0,
    }
    assert s.details() == {"seat": None, "beta_sweep": []}


def test_headline_line_says_why_a_stage_has_no_result() -> None:
    ran = StageReport("model", "d", StageStatus.RAN, "", ModelSummary("human4", ("ankle", "knee"), None))
    skipped = StageReport("simulation", "d", StageStatus.SKIPPED, "needs control")
    assert report_headline(ran) == "model human4, joints 2, passive None"
    assert report_headline(skipped) == "needs control"
    for r in (ran, skipped):  # the summary.json path gives the same line
        assert stage_headline(r.name, r.to_json()) == report_headline(r)
    run = RunReport.of([ran, skipped])
    assert (
        run.summary("model", ModelSummary) is ran.summary and run.summary("simulation", ModelSummary) is None
    )


class _Quality:
    warnings = ("w",)

    def summary(self) -> dict[str, bool]:
        return {"enabled": True}


gated = st.one_of(st.none(), st.floats(0.0, 1.0), st.integers(0, 1), st.just("n/a"))


@given(st.lists(st.tuples(gated, gated), max_size=6), st.integers(0, 9))
def test_fusion_summary_from_stats_takes_the_largest_float_fraction(pairs, rows) -> None:
    stats = {f"s{i}": {"acc_gated_fraction": a, "mag_gated_fraction": m} for i, (a, m) in enumerate(pairs)}
    s = FusionSummary.from_stats(stats, "9axis", _Quality(), rows)
    accs = [a for a, _ in pairs if isinstance(a, float)]
    mags = [m for _, m in pairs if isinstance(m, float)]
    assert s.max_acc_gated_fraction == (max(accs) if accs else None)
    assert s.max_mag_gated_fraction == (max(mags) if mags else None)
    assert s.quality == {"enabled": True} and s.warnings == ("w",) and s.rows_without_orientation == rows
    assert s.headline()["sensors"] == len(pairs)
