"""``report.md``: what was found, the diagnostics in words and numbers, and the figures (PNG, beside it)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from imupipe.io.atomic import write_text
from imupipe.report import figures
from imupipe.report.phases import section_phases
from imupipe.report.status import RunReport, StageReport
from imupipe.report.summaries import (
    AnglesSummary,
    FusionSummary,
    IngestSummary,
    InteractionSummary,
    MotionSummary,
    VhcSummary,
)
from imupipe.report.table import report_headline

REPORT = "report.md"
FIG_DIR = "figures"


def _load(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _num(v: Any, digits: int = 4) -> str:
    return f"{v:.{digits}g}" if isinstance(v, int | float) and not isinstance(v, bool) else str(v)


def _section_ingest(ingest: IngestSummary) -> list[str]:
    """The recording: rate and its source, world frame, samples, duration, each sensor, the warnings."""
    out = ["## Recording", ""]
    out.append(
        f"- rate: {_num(ingest.rate_hz)} Hz (from {ingest.rate_source}); global frame {ingest.global_frame}"
    )
    out.append(f"- n_samples: {_num(ingest.samples)}")
    out.append(f"- duration_s: {_num(ingest.duration_s)}")
    for s in ingest.sensor_lines:
        out.append(
            f"- sensor {s.device_id} ({s.segment or 'unmapped'}): {s.rows} rows, {s.dropped_packets} dropped packets"
        )
    for w in ingest.warnings:
        out.append(f"- warning: {w}")
    return out + [""]


def _section_quality(fusion: FusionSummary) -> list[str]:
    """Data-quality checks of the fusion stage (``imupipe.quality``): a row per sensor, then every warning."""
    quality = fusion.quality
    if not quality.get("enabled", False):
        return ["## Data quality", "", "- checks disabled (quality.enabled = false)", ""] if quality else []
    out = [
        "## Data quality",
        "",
        "| sensor | segment | still windows | gyro vs gravity [deg] (movements) | norm at rest off g [%] | flat tops |",
        "|---|---|---|---|---|---|",
    ]
    for dev, s in (quality.get("sensors") or {}).items():
        g = s.get("gyro_gravity") or {}
        med = g.get("median_disagreement_deg")
        gyro = f"{med:.2f} ({g.get('movements')})" if isinstance(med, float) else str(g.get("status", "-"))
        off = s.get("rest_norm_off_g_fraction")
        norm = f"{100 * off:+.2f}" if isinstance(off, float) else "-"
        tops = len(s.get("gyro_saturation") or []) + len(s.get("acc_saturation") or [])
        out.append(
            f"| {dev} | {s.get('segment') or '-'} | {s.get('still_windows', '-')} | {gyro} | {norm} | {tops} |"
        )
    out.append("")
    out += [f"- warning: {w}" for w in fusion.warnings] or [
        "- no warning: each gyro agrees with the gravity direction between still windows, each accelerometer reads "
        "g at rest, no axis is flat at a range, the filter's innovations are within their expected range"
    ]
    return out + [""]


def _section_generic(stage: StageReport) -> list[str]:
    """A stage's headline, then every other key of its ``summary.json`` entry (JSON, cut at 400 characters)."""
    out = [f"## {stage.name}", "", f"_{stage.description}_ — {stage.status}", ""]
    line = report_headline(stage)
    if line:
        out.append(f"- {line}")
    for key, val in stage.to_json().items():
        # warnings and the quality checks have their own sections (Recording, Data quality)
        if key in ("status", "description", "reason", "headline", "quality", "warnings") or key.endswith(
            "_time_s"
        ):
            continue  # wall times live in summary.json: the report of a rerun is byte-identical
        text = json.dumps(val, sort_keys=True, default=str)
        if len(text) > 400:
            text = text[:400] + " …"
        out.append(f"- {key}: `{text}`")
    return out + [""]


def _section_control(control: Mapping[str, Any] | None, sim: Mapping[str, Any] | None) -> list[str]:
    out: list[str] = []
    if control:
        out += [
            "## Controller",
            "",
            f"- kind: {control.get('kind')}, period/horizon {_num(control.get('period_s'))} s",
        ]
        for joint, info in (control.get("held_joints") or {}).items():
            out.append(
                f"- {joint} not measured: held at {math.degrees(info['value_rad']):.1f} deg ({info['reason']})"
            )
        for key in ("riccati_residual", "riccati_periodicity_error", "max_abs_P"):
            if key in control:
                out.append(f"- {key}: {_num(control[key])}")
        for key in ("open_loop_multipliers", "closed_loop_multipliers"):
            ms = control.get(key) or []
            mags = [abs(complex(m[0], m[1])) for m in ms]
            if mags:
                out.append(
                    f"- {key}: max |.| = {max(mags):.4g} ({'inside' if max(mags) < 1 else 'not inside'} the unit circle)"
                )
        out.append("")
    if sim:
        out += ["## Closed-loop simulation", ""]
        for key in ("periods", "orbit_distance_initial", "orbit_distance_final", "max_abs_torque_nm"):
            if key in sim:
                out.append(f"- {key}: {_num(sim[key])}")
        if sim.get("verdict"):
            out.append(f"- verdict: {sim['verdict']}")
        out.append("")
    return out


def diagnostics(
    run: RunReport, control: Mapping[str, Any] | None, sim: Mapping[str, Any] | None
) -> list[str]:
    """What the numbers say, in words.

    Args:
        run: The stages of the run with their summaries.
        control: ``control.json`` (None: none written).
        sim: ``simulation.json`` (None: none written).
    """
    out: list[str] = []
    ingest = run.summary("ingest", IngestSummary)
    if ingest is not None:
        out.append(
            f"- {ingest.dropped_packets} dropped packets were kept as gaps (NaN with a mask), "
            f"over {ingest.sensors} sensors."
        )
    fus = run.summary("fusion", FusionSummary)
    if fus is not None and fus.max_mag_gated_fraction is not None:
        out.append(
            f"- The magnetometer was gated on up to {100 * fus.max_mag_gated_fraction:.1f} % of the samples "
            f"of a sensor (field norm or dip off the calibrated one), the accelerometer on up to "
            f"{100 * (fus.max_acc_gated_fraction or 0.0):.1f} %."
        )
    angles = run.summary("angles", AnglesSummary)
    if angles is not None and angles.unavailable:
        out.append(
            "- Unavailable coordinates: "
            + "; ".join(f"{k} ({v})" for k, v in angles.unavailable.items())
            + "."
        )
    motion = run.summary("motion", MotionSummary)
    dep = motion.max_theta_departure_rad if motion is not None else None
    if isinstance(dep, float):
        out.append(
            f"- The monotone motion generator departs from the measured one by at most {math.degrees(dep):.2f} deg."
        )
    vhc = run.summary("vhc", VhcSummary)
    worst = vhc.worst_rms_deg if vhc is not None else None
    if isinstance(worst, float):
        # The residual can only be against the sensors' angles; say what it cannot contain (benchmarks/ARTEFACT.md).
        out.append(
            f"- The worst per-phase constraint fit error is {worst:.2f} deg RMS, against the sensor-derived angles. "
            "Skin and strap rotation about the mediolateral axis looks like segment rotation to one IMU per "
            "segment and is not in this figure: on synthetic trials with 0.03 rad of it per sensor the constraints "
            "are up to about 2 deg RMS from the true bone angles."
        )
    if control:
        closed = [abs(complex(*m)) for m in control.get("closed_loop_multipliers") or []]
        if closed:
            verdict = "stable" if max(closed) < 1 else "NOT stable"
            out.append(
                f"- The closed loop of the transverse dynamics is {verdict}: largest multiplier "
                f"{max(closed):.3g} (generator {control.get('generator')}, period {_num(control.get('period_s'))} s)."
            )
    inter = run.summary("interaction", InteractionSummary)
    if inter is not None and inter.zmp_margin_min_m is not None:
        out.append(
            f"- Balance along the recorded motion (balance.json): minimum ZMP margin "
            f"{_num(inter.zmp_margin_min_m)} m, {inter.falling_risk_intervals} falling-risk "
            "interval(s) (the seat counts as support until seat-off and from seat-on, from the hip height); "
            f"admittance loop passive: {inter.admittance_passive} (admittance.json)."
        )
    recorded = (control or {}).get("recorded") or []
    if recorded:
        peak = max(r["passive_torque"]["peak_abs_nm"] for r in recorded)
        errs = [
            r["reduced_dynamics"]["rms_error_rad"] for r in recorded if r["reduced_dynamics"]["rms_error_rad"]
        ]
        out.append(
            f"- Recorded {(control or {}).get('phase')} phases ({_checked(control or {}, len(recorded))}): the passive "
            f"{recorded[0]['passive_torque']['joint']} would need up to {peak:.4g} N m for the recorded motion; "
            f"the reduced dynamics from the recorded start depart from the recorded generator by "
            f"{(max(errs) if errs else float('nan')):.3g} rad RMS at worst."
        )
    validity = (control or {}).get("validity") or {}
    if validity.get("orbit_within_fitted_range") is False and validity.get("diagnosis"):
        out.append(f"- The orbit is not the recorded motion: {validity['diagnosis']}.")
    elif validity.get("singular_points") and validity.get("diagnosis"):
        out.append(f"- The fitted path: {validity['diagnosis']}.")
    feasible = (control or {}).get("feasible_constraint")
    if feasible:
        dev = ", ".join(f"{j} {v:.2f}" for j, v in feasible["rms_deviation_deg"].items())
        peak = ", ".join(f"{j} {v:.1f}" for j, v in feasible["max_deviation_deg"].items())
        out.append(
            f"- The controller drives the nearest constraint a passive {feasible['passive_joint']} allows: it departs"
            f" from the fitted one by {dev} deg RMS (max {peak} deg); the motion takes"
            f" {_num(feasible['orbit_duration_s'])} s (recorded {_num(feasible['recorded']['duration_s'])} s)."
        )
    if validity.get("passive_joint_diagnosis"):
        out.append(f"- Choice of passive joint: {validity['passive_joint_diagnosis']}.")
    if sim and sim.get("status") == "diverged":
        out.append(
            f"- The closed loop diverged: started {_num(sim.get('orbit_distance_initial'))} off the orbit, "
            f"{sim.get('reason')} at t = {_num(sim.get('diverged_at_s'))} s "
            f"({_num(sim.get('diverged_at_periods'))} periods); peak torque {_num(sim.get('max_abs_torque_nm'))} N m."
        )
    elif sim and sim.get("arrived") is not None:
        out.append(
            f"- Simulated from {_num(sim.get('orbit_distance_initial'))} off the motion: "
            + (
                f"it arrives at its end at {_num(sim.get('arrival_time_s'))} s ({_num(sim.get('arrival_delay_s'))} s"
                " against the nominal duration)"
                if sim.get("arrived")
                else "it does not reach its end"
            )
            + f", {_num(sim.get('orbit_distance_at_arrival'))} off the motion there; transverse state"
            f" |(I, y, yd)| {_num(sim.get('transverse_norm_initial'))} at the start,"
            f" {_num(sim.get('transverse_norm_at_arrival'))} at the end; peak torque"
            f" {_num(sim.get('max_abs_torque_nm'))} N m, "
            f"{'within' if sim.get('within_capacity') else 'beyond'} the documented capacity."
        )
    elif sim:
        out.append(
            f"- Simulated from {_num(sim.get('orbit_distance_initial'))} off the orbit, the distance is "
            f"{_num(sim.get('orbit_distance_final'))} after {sim.get('periods')} periods; peak torque "
            f"{_num(sim.get('max_abs_torque_nm'))} N m, "
            f"{'within' if sim.get('within_capacity') else 'beyond'} the documented capacity."
        )
    return out


def _section_interaction(
    balance: Mapping[str, Any] | None,
    admittance: Mapping[str, Any] | None,
    transparency: Mapping[str, Any] | None,
) -> list[str]:
    """Balance of the recorded and simulated motion, the admittance loop and the beta table."""
    out: list[str] = []
    if balance:
        out += ["## Balance", ""]
        seat = balance.get("seat") or {}
        if seat:
            out.append(
                f"- seat-off at {', '.join(_num(x) for x in seat.get('seat_off_s', []))} s, seat-on at "
                f"{', '.join(_num(x) for x in seat.get('seat_on_s', []))} s (hip joint centre "
                f"{_num(seat.get('clearance_m'))} m above its seated height)"
            )
        for name in ("recorded", "simulated"):
            b = balance.get(name) or {}
            if b.get("reason") and b.get("zmp_margin_min_m") is None:
                out.append(f"- {name}: {b.get('status', '')} - {b['reason']}")
            elif b:
                risk = (
                    balance.get("falling_risk_intervals", [])
                    if name == "recorded"
                    else b.get("falling_risk_intervals", [])
                )
                status = f" ({b['status']})" if b.get("status") else ""
                zmp = ", ".join(_num(v) for v in b.get("zmp_x_range_m", []))
                out.append(
                    f"- {name}{status}: minimum ZMP margin {_num(b.get('zmp_margin_min_m'))} m, {len(risk)} "
                    f"falling-risk interval(s), ZMP x in [{zmp}] m"
                    + (f"; {b['reason']}" if b.get("reason") else "")
                )
                nonphysical = (b.get("non_physical") or {}).get("diagnosis")
                if nonphysical:
                    out.append(f"  - non-physical ZMP: {nonphysical}")
        out.append("")
    loop = (admittance or {}).get("loop") or {}
    if loop.get("status") == "simulated":
        ph = loop.get("phase", {})
        out += [
            "## Admittance loop (assist as needed)",
            "",
            f"- along the first {ph.get('kind')} ({_num(ph.get('start_s'))}-{_num(ph.get('end_s'))} s); wearer "
            f"share {_num(loop['wearer']['share'])}, delay {_num(loop['wearer']['delay_s'])} s, noise "
            f"{_num(loop['wearer']['noise_nm'])} N m; the exoskeleton expects {_num(loop['inner_loop']['nominal_share'])}",
            f"- tracking of the plan {_num(loop.get('tracking_rms_deg'))} deg RMS, of q_d + dq "
            f"{_num(loop.get('inner_loop_rms_deg'))} deg RMS; peak dq "
            + ", ".join(f"{j} {_num(v, 3)}" for j, v in (loop.get("peak_dq_deg") or {}).items())
            + " deg",
            f"- exoskeleton torque {_num(loop.get('interaction_rms_nm'))} N m RMS (peak "
            f"{_num(loop.get('interaction_peak_nm'))}), corrective part {_num(loop.get('corrective_rms_nm'))} N m "
            f"RMS; minimum ZMP margin {_num(loop.get('zmp_margin_min_m'))} m",
            "",
        ]
    elif loop:
        out += [
            "## Admittance loop (assist as needed)",
            "",
            f"- {loop.get('status')}: {loop.get('reason')}",
            "",
        ]
    rows = (transparency or {}).get("rows") or []
    if rows:
        out += [
            "## Transparency: choosing beta (transparency.json)",
            "",
            "| beta | tracking [deg RMS] | exo torque [N m RMS] | corrective [N m RMS] | corrective peak [N m] "
            "| ZMP margin min [m] |",
            "|---|---|---|---|---|---|",
        ]
        for r in rows:
            out.append(
                f"| {_num(r['beta'], 3)} | {_num(r['tracking_rms_deg'], 3)} | {_num(r['interaction_rms_nm'], 3)} "
                f"| {_num(r.get('corrective_rms_nm'), 3)} | {_num(r.get('corrective_peak_nm'), 3)} "
                f"| {_num(r['zmp_margin_min_m'], 3)} |"
            )
        out.append("")
    return out


def write_report(out_dir: Path, stages: Sequence[StageReport], *, dpi: int = 100) -> list[str]:
    """Write ``report.md`` and its figures from the result files and the stage summaries; return the files.

    Args:
        out_dir: The result folder (the result files are read from it, the report written into it).
        stages: Every stage before the report, in run order, with its typed summary.
        dpi: Resolution of the figures [dots per inch].
    """
    run = RunReport.of(stages)
    written = [REPORT]
    fig_dir = out_dir / FIG_DIR
    phases = _load(out_dir / "phases.json")
    vhc = _load(out_dir / "vhc.json")
    control = _load(out_dir / "control.json")
    sim = _load(out_dir / "simulation.json")
    lines = ["# imupipe report", ""]
    lines += ["| stage | status | result |", "|---|---|---|"]
    for stage in run.stages:
        lines.append(f"| {stage.name} | {stage.status} | {report_headline(stage)} |")
    lines += ["", _ran_line(run), ""]
    found = diagnostics(run, control, sim)
    if found:
        lines += ["## What was found", "", *found, ""]
    ingest = run.summary("ingest", IngestSummary)
    if ingest is not None:
        lines += _section_ingest(ingest)
    fusion = run.summary("fusion", FusionSummary)
    if fusion is not None:
        lines += _section_quality(fusion)
    angles_csv = out_dir / "angles.csv"
    if angles_csv.is_file():
        angles = figures.read_angles_csv(angles_csv)
        figures.plot_angles(angles, (phases or {}).get("phases", []), fig_dir / "angles.png", dpi)
        written.append(f"{FIG_DIR}/angles.png")
        lines += ["## Angles", "", f"![angles]({FIG_DIR}/angles.png)", ""]
        if vhc:
            figures.plot_vhc(angles, vhc, (phases or {}).get("phases", []), fig_dir / "vhc.png", dpi)
            written.append(f"{FIG_DIR}/vhc.png")
    lines += section_phases(phases)
    if vhc:
        lines += [
            "## Virtual holonomic constraints",
            "",
            f"- generator θ = {vhc.get('generator')}, degree {vhc.get('degree')}",
        ]
        lines += ["", f"![vhc]({FIG_DIR}/vhc.png)", ""] if angles_csv.is_file() else [""]
    if control:
        figures.plot_multipliers(control, fig_dir / "multipliers.png", dpi)
        written.append(f"{FIG_DIR}/multipliers.png")
    lines += _section_control(control, sim)
    if control:
        lines += [f"![multipliers]({FIG_DIR}/multipliers.png)", ""]
    lines += _section_interaction(
        _load(out_dir / "balance.json"),
        _load(out_dir / "admittance.json"),
        _load(out_dir / "transparency.json"),
    )
    lines += ["# Stage details", ""]
    for stage in run.stages:
        if stage.name != "report" and stage.status.produced:
            lines += _section_generic(stage)
    write_text(out_dir / REPORT, "\n".join(lines) + "\n")
    return written


def _ran_line(run: RunReport) -> str:
    """The line under the stage table: every stage ran, or the stages without a result and how they went."""
    idle = [f"{s.name} ({s.status})" for s in run.stages if not s.status.produced]
    return f"Stages without a result: {', '.join(idle)}." if idle else "Every stage ran."


def _checked(control: Mapping[str, Any], n: int) -> str:
    """``n``, or ``n of M checked`` when control.recorded_max_phases left some out."""
    of = (control.get("recorded_phases") or {}).get("of")
    return f"{n} of {of} checked" if isinstance(of, int) and of > n else str(n)
