"""The command line on recordings unlike the demo: rates, repetitions, body sizes, speeds, postures, sensor sets.

Each variant of the realistic synthetic trial (one change from the default, seed 31, never used in tests) is
written to disk and run with ``imupipe run`` in a fresh process, with the demo's settings from ``[vhc]`` on
(feasible constraint, finite-horizon Riccati, perturbed closed-loop simulation); the issue 12 variants with only
``[input]`` (path, rate, sensors) and every other key its default, as that issue's "Done when" asks
(``--demo-settings``: with the demo's settings too). Per variant: the exit code,
whether anything but a one-line message reached stderr (a traceback is a bug), the stages that did not run, the
transitions found against the truth, the generator, and the closed loop's outcome. The baseline is the default
trial in the same run: every variant should end like it, or with a one-line reason that names what the data
cannot support.

The issue 12 variants (``issue12: <preset>``, ``imupipe.synth.presets``) are the clinical chair-rise tests and
movement strategies: 5xSTS and 30-s chair stands without standing pauses, overshooting sit-downs, arms crossed /
forward / on a support, sensor faces and sides, 6-axis units at 128 Hz (run with ``fusion.mode = "6axis"``). For
every variant the detected transitions (``phases.json``) are scored against the truth's body events
(:func:`imupipe.synth.events.score_phases`): rises and sits found, seat-off inside the rise, rise start at most
0.5 s before the seat-off, rise end within 0.15 s of the full extension.

Run: ``python benchmarks/bench_robustness.py [--only NAME ...] [--group original|issue12]
[--markdown benchmarks/ROBUSTNESS.md]``.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path
from typing import Any

from imupipe.synth import SynthConfig, default_sensors, generate_trial, preset, truth_dict, write_trial
from imupipe.synth.events import score_phases

HERE = Path(__file__).resolve().parent
DEMO = HERE.parent / "configs" / "demo.toml"
BASE = SynthConfig(seed=31)
VARIANTS: dict[str, tuple[SynthConfig, str]] = {
    "default": (BASE, ""),
    "rate 40 Hz": (BASE.with_(rate_hz=40.0), ""),
    "rate 60 Hz": (BASE.with_(rate_hz=60.0), ""),
    "rate 120 Hz": (BASE.with_(rate_hz=120.0), ""),
    "one repetition": (BASE.with_(n_repetitions=1), ""),
    "short and fast (1.55 m, 1.4 s rise)": (
        BASE.with_(height_m=1.55, sit_to_stand_s=1.4, stand_to_sit_s=1.6),
        "",
    ),
    "tall and slow (1.9 m, 3.5 s rise)": (
        BASE.with_(height_m=1.9, stand_to_sit_s=4.0, sit_to_stand_s=3.5),
        "",
    ),
    "starts seated": (BASE.with_(initial_posture="seated"), ""),
    "no arm sensor": (BASE.with_(sensors=default_sensors(("shank", "thigh", "trunk"))), ""),
    "shank and thigh only": (BASE.with_(sensors=default_sensors(("shank", "thigh"))), ""),
    "heavy packet loss (2 bursts/s of 6)": (BASE.with_(drop_bursts_per_s=2.0, drop_burst_mean_samples=6), ""),
    "knee generator": (BASE.with_(generator="knee"), ""),
    "short rests (0.8 s)": (BASE.with_(seated_rest_s=0.8, standing_rest_s=0.8), ""),
    "strong chair magnet, 6-axis": (BASE.with_(mag_disturbance_au=1.5), '[fusion]\nmode = "6axis"\n'),
    "on-board orientation (fusion onboard)": (
        BASE.with_(onboard_orientation=True),
        '[fusion]\nmode = "onboard"\n',
    ),
    "seated start, no arm, 40 Hz": (
        BASE.with_(
            initial_posture="seated", rate_hz=40.0, sensors=default_sensors(("shank", "thigh", "trunk"))
        ),
        "",
    ),
}

SIX_AXIS = '[fusion]\nmode = "6axis"\n'
#: Presets of imupipe.synth for issue 12 (the clinical tests and strategies), seed 31 like the others.
ISSUE12_PRESETS: tuple[str, ...] = (
    "5xSTS",
    "5xSTS_arms_crossed_6axis_128hz",
    "5xSTS_arms_crossed_6axis_128hz_overshoot",
    "5xSTS_arms_forward",
    "5xSTS_hands_on_thighs",
    "5xSTS_armrests",
    "5xSTS_left_upside_down_6axis",
    "30s_chair_stand",
    "30s_chair_stand_arms_crossed_6axis_128hz",
    "continuous",
    "overshoot",
    "arms_crossed",
    "arms_forward",
    "hands_on_thighs",
    "armrests",
    "quasi_static",
    "left_side",
    "upside_down",
    "faces_mixed",
    "6axis_128hz",
)
ORIGINAL = tuple(VARIANTS)
for _name in ISSUE12_PRESETS:
    _cfg = preset(_name, seed=31)
    VARIANTS[f"issue12: {_name}"] = (_cfg, "" if _cfg.magnetometer else SIX_AXIS)


def run_variant(
    cfg: SynthConfig, extra_toml: str, work: Path, *, demo_settings: bool = True
) -> dict[str, Any]:
    """Write the trial and its run config into ``work``, run the CLI in a fresh process, read what it wrote.

    ``demo_settings``: the config holds the demo's ``[vhc]``, ``[control]`` and ``[simulation]`` sections;
    otherwise only ``[input]`` (path, rate, sensors) and ``extra_toml``: every other key its default.
    """
    synth = generate_trial(cfg)
    trial = write_trial(synth, work / "trial")
    inp = tomllib.loads((trial / "trial.toml").read_text())["input"]
    sensors = "\n".join(f'{k} = "{v}"' for k, v in inp["sensors"].items())
    settings = "[vhc]" + DEMO.read_text().split("[vhc]", 1)[1] if demo_settings else ""
    config = work / "run.toml"
    config.write_text(
        f'[input]\npath = "trial"\nrate_hz = {inp["rate_hz"]}\n\n[input.sensors]\n{sensors}\n\n{extra_toml}\n{settings}'
    )
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "imupipe_cli", "run", str(config), "-o", str(work / "out")],
        capture_output=True,
        text=True,
        check=False,
    )
    row: dict[str, Any] = {"exit": proc.returncode, "seconds": time.perf_counter() - t0}
    err = [line for line in proc.stderr.splitlines() if line.strip()]
    row["stderr_lines"] = len(err)
    row["traceback"] = "Traceback" in proc.stderr
    # the temporary result folder named at the end of a stopped run's message says nothing here
    row["message"] = re.sub(r" \(results so far in [^)]*\)$", "", err[-1]) if err else ""
    row["true_transitions"] = len(synth.motion.transitions)
    phases_file = work / "out" / "phases.json"
    detected = json.loads(phases_file.read_text())["phases"] if phases_file.is_file() else []
    row["events"] = score_phases(detected, truth_dict(synth)["repetitions"])
    summary_file = work / "out" / "summary.json"
    if not summary_file.is_file():
        return row
    stages = json.loads(summary_file.read_text())["stages"]
    row["not_ran"] = {
        k: v.get("status") for k, v in stages.items() if v.get("status") not in ("ran", "cached")
    }
    motion = stages.get("motion", {}).get("headline", {})
    row["transitions"] = motion.get("transitions")
    row["generator"] = motion.get("generator")
    sim = work / "out" / "simulation.json"
    if sim.is_file():
        s = json.loads(sim.read_text())
        row["simulation"] = s.get("status")
        row["converging"] = s.get("converging")
        row["distance"] = (s.get("orbit_distance_initial"), s.get("orbit_distance_final"))
        row["peak_torque_nm"] = s.get("max_abs_torque_nm")
    return row


def table(rows: dict[str, dict[str, Any]]) -> list[str]:
    lines = [
        "| variant | exit | one-line stderr | stages not run | transitions found/true | rises, sits found; seat-off "
        "in rise; start <= 0.5 s before it; end within 0.15 s of full extension (of n) | generator | closed loop "
        "(orbit distance start -> end, peak torque) | s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in rows.items():
        clean = (
            "traceback"
            if r["traceback"]
            else ("yes" if r["stderr_lines"] <= 1 else f"{r['stderr_lines']} lines")
        )
        not_ran = ", ".join(f"{k} {v}" for k, v in (r.get("not_ran") or {}).items()) or "-"
        loop = "-"
        if r.get("simulation"):
            d0, d1 = r["distance"]
            end = f"{d1:.3g}" if isinstance(d1, float) else "n/a"
            conv = {True: "converging", False: "not converging"}.get(r.get("converging"), "no verdict")
            loop = f"{r['simulation']}, {conv}: {d0:.3g} -> {end}, {r['peak_torque_nm']:.0f} N m"
        e = r["events"]
        events = f"{e['rises_found']}, {e['sits_found']}; {e['seat_off_inside']}; {e['lead_ok']}; {e['end_ok']} ({e['n']})"
        lines.append(
            f"| {name} | {r['exit']} | {clean} | {not_ran} | {r.get('transitions')}/{r['true_transitions']} "
            f"| {events} | {r.get('generator')} | {loop} | {r['seconds']:.0f} |"
        )
    return lines


def _events_ok(row: dict[str, Any]) -> bool:
    e = row["events"]
    return (
        e["n"] > 0
        and e["rises_found"]
        == e["sits_found"]
        == e["seat_off_inside"]
        == e["lead_ok"]
        == e["end_ok"]
        == e["n"]
    )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None, help="variant names (default: all)")
    ap.add_argument(
        "--group", choices=("original", "issue12"), help="only the original or the issue 12 variants"
    )
    ap.add_argument("--markdown", type=Path, default=None, help="write the table to this Markdown file")
    ap.add_argument(
        "--demo-settings",
        action="store_true",
        help="run the issue 12 variants with the demo's [vhc]/[control]/[simulation] too (default: input and "
        "sensors only, every other key its default, as the issue asks)",
    )
    args = ap.parse_args(argv)
    names = args.only or list(VARIANTS)
    if args.group is not None:
        names = [n for n in names if (n in ORIGINAL) == (args.group == "original")]
    rows: dict[str, dict[str, Any]] = {}
    t0 = time.perf_counter()
    for name in names:
        cfg, extra = VARIANTS[name]
        with tempfile.TemporaryDirectory() as d:
            demo = name in ORIGINAL or args.demo_settings
            rows[name] = run_variant(cfg, extra, Path(d), demo_settings=demo)
        r = rows[name]
        print(f"{name:40s} exit {r['exit']}  {r['seconds']:5.1f} s  {r['message'][:160]}", flush=True)
    failures = [
        n for n, r in rows.items() if r["traceback"] or r["stderr_lines"] > 1 or r["exit"] not in (0, 2)
    ]
    lines = [
        "# The command line on recordings unlike the demo (`benchmarks/bench_robustness.py`)",
        "",
        "Regenerate with `.venv/bin/python benchmarks/bench_robustness.py --markdown benchmarks/ROBUSTNESS.md`. "
        "Each row changes one thing from the default synthetic trial (seed 31) and runs `imupipe run` with the "
        "demo's settings; exit 2 must come with one line naming what the data cannot support. The `issue12:` "
        "rows are `imupipe.synth` presets (clinical chair-rise tests, strategies, mountings, 6-axis units with "
        '`fusion.mode = "6axis"`) run with '
        + (
            "the demo's settings too"
            if args.demo_settings
            else "only `[input]` in the config (every other key its default)"
        )
        + "; the events column scores `phases.json` against the truth's body events; the closed loop says "
        "whether the simulated transverse state converges back onto the motion (`simulation.json` `converging`).",
        "",
        f"Variants meeting every event target: {sum(_events_ok(r) for r in rows.values())} of {len(rows)}.",
        "",
        *table(rows),
        "",
        f"Variants ending in a traceback, a multi-line error or an unexpected exit code: {len(failures)} "
        f"({', '.join(failures) or 'none'}). Run time {time.perf_counter() - t0:.0f} s.",
    ]
    messages = [f"- {n}: `{r['message']}`" for n, r in rows.items() if r["exit"] != 0]
    if messages:
        lines += ["", "Messages of the runs that stopped:", *messages]
    print("\n".join(lines))
    if args.markdown is not None:
        args.markdown.write_text("\n".join(lines) + "\n")
    return {"rows": rows, "failures": failures}


if __name__ == "__main__":
    sys.exit(0 if not main()["failures"] else 1)
