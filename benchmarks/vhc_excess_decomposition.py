"""Decompose the issue-12 "VHC minus its input" figure per scenario and coordinate (bench_accuracy's chain).

The old figure, per matched phase, is ``max_k vhc_k - max_k input_k`` with ``vhc_k`` the per-phase fit along the
true motion against the truth and ``input_k`` the RMS of ``q_meas - q_true``. Its parts, per coordinate k (worst
over phases and seeds unless marked, [deg]):

* ``old`` = the old figure (max over coordinates taken separately);
* ``per-coord`` = ``max over phases of vhc_k - input_k`` (the same inputs, one coordinate at a time);
* ``relation`` = ``vhc_k - relation_input_k``: the input measured on the fit's footing, the distance of the
  measured pairs (theta_meas, q_meas) from the true relation (:mod:`imupipe.vhc.relation`);
* ``prop`` (mean over phases) = RMS of ``R(theta_meas) - R(theta_true)``: the generator's error carried by the
  slope, which ``input_k`` holds and the fit's input does not;
* ``d3`` / ``d5`` (worst over phases) = RMS residual of the best cubic / quintic through the TRUE pairs: the
  basis's approximation floor.

Run: ``python benchmarks/vhc_excess_decomposition.py --scenarios armrests,quasi_static --seeds 101-102``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_accuracy import _seeds, issue12_cases, run_case  # noqa: E402


def decompose(rows: list[dict]) -> tuple[float, dict[str, dict[str, float]]]:
    """The old figure and, per coordinate, the worst per-coordinate excesses and the parts (module doc)."""
    old = max(
        (
            v - a
            for r in rows
            for v, a in zip(r["vhc_rms_deg_per_phase"], r["angle_rms_deg_per_phase"], strict=True)
        ),
        default=math.nan,
    )
    acc: dict[str, dict[str, list[float]]] = {}
    for r in rows:
        for phase in r.get("vhc_coordinates_deg_per_phase", []):
            for k, c in phase.items():
                a = acc.setdefault(
                    k, {"per-coord": [], "relation": [], "prop": [], "d3": [], "d5": [], "vhc": []}
                )
                a["per-coord"].append(c["vhc"] - c["input"])
                a["relation"].append(c["vhc"] - c["relation_input"])
                a["prop"].append(c["propagated"])
                a["d3"].append(c["approx_d3"])
                a["d5"].append(c["approx_d5"])
                a["vhc"].append(c["vhc"])
    out = {}
    for k, a in acc.items():
        out[k] = {
            "per-coord": max(a["per-coord"]), "relation": max(a["relation"]),
            "prop": sum(a["prop"]) / len(a["prop"]), "d3": max(a["d3"]), "d5": max(a["d5"]), "vhc": max(a["vhc"]),
        }  # fmt: skip
    return old, out


def main(argv: list[str] | None = None) -> int:
    """Print the decomposition table of the chosen scenarios."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--scenarios", default="standard,armrests,quasi_static,30s_chair_stand")
    ap.add_argument("--seeds", type=_seeds, default=(101, 102))
    args = ap.parse_args(argv)
    wanted = args.scenarios.split(",")
    cases = {c.name: c for c in issue12_cases()}
    unknown = [w for w in wanted if w not in cases]
    if unknown:
        print(f"unknown scenario(s) {unknown}; expected some of {sorted(cases)}", file=sys.stderr)
        return 2
    print(
        "| scenario | old | coordinate | vhc worst | per-coord | relation | prop (mean) | d3 floor | d5 floor |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name in wanted:
        old, parts = decompose(run_case(cases[name], args.seeds))
        for k, p in sorted(parts.items(), key=lambda kv: -kv[1]["per-coord"]):
            print(f"| {name} | {old:.2f} | {k} | {p['vhc']:.2f} | {p['per-coord']:.2f} | {p['relation']:.2f} "
                  f"| {p['prop']:.2f} | {p['d3']:.2f} | {p['d5']:.2f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
