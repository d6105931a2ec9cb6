"""Angle error budget of the issue 12 scenarios without a standing rest: which coordinate misses, and why.

Per scenario (``imupipe.synth.presets``) and seeds 101-108, the library chain of ``bench_accuracy.py`` up to the
angles (synth -> MT exports -> ``read_trial`` -> ``fuse_trial`` -> ``compute_angles``), with:

* ``default``: every error source on;
* ``no_drops``: no dropped packets (what is left of the drops' share is the difference to ``default``: the bridge
  of the fusion, :mod:`imupipe.fusion.bridge`, and the measurements a dropped row does not have);
* ``no_artefact_rotation`` / ``only_artefact_rotation``: the skin artefact (the one source that matters, see
  ``ACCURACY.md``'s budget) off, or alone;
* ``clean``: no error source at all: what is left is the method's own error;
* ``calibration_recording``: the default trial calibrated from its session's calibration recording
  (``calibration.trial``: a standing rest, arms hanging; :func:`imupipe.synth.write_calibration_recording`).

Each cell: the worst RMS over seeds [deg] and, in brackets, the mean over seeds of the error's mean over the
trial [deg]: a constant offset is a calibration error, the rest varies in time.

Run: ``python benchmarks/bench_angle_budget.py [--scenarios 5xSTS,30s_chair_stand] [--markdown FILE]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from bench_accuracy import ERROR_SOURCES

from imupipe.fusion import FusionParams, fuse_trial
from imupipe.io.trial import read_trial
from imupipe.kinematics import calibrate_from_recording, compute_angles
from imupipe.synth import SynthConfig, generate_trial, preset, write_trial
from imupipe.synth.calibration import write_calibration_recording

KEYS = ("shank", "thigh", "trunk", "arm", "ankle", "knee", "hip", "shoulder")
VARIANTS = (
    "default",
    "no_drops",
    "no_artefact_rotation",
    "only_artefact_rotation",
    "clean",
    "calibration_recording",
)
SCENARIOS = ("5xSTS", "5xSTS_arms_forward", "30s_chair_stand")
SEEDS = tuple(range(101, 109))


def variant_config(cfg: SynthConfig, variant: str) -> SynthConfig:
    """``cfg`` with the error sources of ``variant`` (module docstring) switched off."""
    if variant.startswith("no_"):
        return cfg.with_(**ERROR_SOURCES[variant[3:]])
    if variant == "clean":
        return cfg.with_(**{f: v for vv in ERROR_SOURCES.values() for f, v in vv.items()})
    if variant.startswith("only_"):
        keep = variant[5:]
        off = {f: v for k, vv in ERROR_SOURCES.items() if k != keep for f, v in vv.items()}
        return cfg.with_(**off)
    return cfg


def angle_errors(cfg: SynthConfig, recording: bool) -> dict[str, tuple[float, float]]:
    """Name -> (RMS, mean) of the angle error [deg] of ``cfg``'s trial, optionally calibrated on its recording."""
    with tempfile.TemporaryDirectory() as d:
        folder = write_trial(generate_trial(cfg), Path(d) / "test")
        truth = json.loads((folder / "truth" / "truth.json").read_text())
        true_angles = pd.read_csv(folder / "truth" / "angles.csv")
        trial = read_trial(folder, sensors={dev: s["segment"] for dev, s in truth["sensors"].items()})
        fusion = fuse_trial(trial, FusionParams(mode="9axis" if cfg.magnetometer else "6axis"))
        session = None
        if recording:
            cal = write_calibration_recording(cfg, Path(d) / "calibration")
            session = calibrate_from_recording(read_trial(cal), trial.segment_of_sensor, source=str(cal))
        angles = compute_angles(trial, fusion, session=session)
        out = {}
        for k in KEYS:
            if k in angles.available:
                e = np.degrees(angles.q[k] - true_angles[k].to_numpy())
                out[k] = (float(np.sqrt(np.nanmean(e**2))), float(np.nanmean(e)))
        return out


def budget_table(name: str, seeds: tuple[int, ...]) -> list[str]:
    """Markdown rows of one scenario: a row per variant, worst RMS (mean offset) per coordinate."""
    lines = [f"| {name} | " + " | ".join(KEYS) + " |", "|---" * (len(KEYS) + 1) + "|"]
    for variant in VARIANTS:
        rows: list[dict[str, Any]] = [
            angle_errors(variant_config(preset(name, seed=s), variant), variant == "calibration_recording")
            for s in seeds
        ]
        cells = []
        for k in KEYS:
            vals = [r[k] for r in rows if k in r]
            if not vals:
                cells.append("-")
                continue
            worst = max(v[0] for v in vals)
            cells.append(f"{worst:.2f} ({np.mean([v[1] for v in vals]):+.2f})")
        lines.append(f"| {variant} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    return lines


def main(argv: list[str] | None = None) -> int:
    """Print the tables; with ``--markdown``, write them."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma-separated preset names")
    ap.add_argument("--markdown", type=Path, default=None, help="write the tables to this Markdown file")
    args = ap.parse_args(argv)
    lines = [
        "# Angle error budget of the issue 12 scenarios without a standing rest (`benchmarks/bench_angle_budget.py`)",
        "",
        f"Seeds {SEEDS[0]}-{SEEDS[-1]}. Cells: worst RMS over seeds deg (mean offset over seeds deg).",
    ]
    for name in args.scenarios.split(","):
        lines += ["", *budget_table(name, SEEDS)]
    if args.markdown is not None:
        args.markdown.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
