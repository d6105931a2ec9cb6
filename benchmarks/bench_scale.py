"""Scale: 1, 10 and 60-minute synthetic trials through the whole chain, the fusion stage against imufusion, and
``imupipe batch -j 2`` of eight 10-minute trials against ``-j 1`` (issue 15). Results: ``benchmarks/SCALE.md``.

Trials: 4 sensors (shank, thigh, trunk, arm), 9-axis, 100 Hz, the default synthetic subject repeating
stand-to-sit / sit-to-stand cycles of 11.7 s (``SynthConfig(n_repetitions=...)``), run with the demo's settings
(``configs/demo.toml`` with the trial's ``[input]``).

* **Whole chain**, per trial: ``imupipe run CONFIG --force`` in a fresh process (``python -u``), timed from its
  start to its exit; its peak memory is the kernel's count for that process (``os.wait4``: ``ru_maxrss``).
  Per stage: the stage's wall time from its ``summary.json`` (``timings_s``, the stage body: the runner times
  a stage before it logs it to rerun) and its peak RSS: the largest ``VmRSS`` of the process (``/proc``,
  polled every 20 ms) between the line the runner prints after the previous stage and the one after this stage
  (so the stage's rerun logging is in it). Growth exponent between the 10- and 60-minute trials:
  ``log(t60 / t10) / log(n60 / n10)`` with n the samples per sensor (1 = linear; target <= 1.1).
* **Fusion stage against imufusion**, in this process on the 10-minute trial's samples, file parsing excluded
  for both, one thread, interleaved, median of ``--repeats``: imufusion's bare ``Ahrs.update`` +
  ``get_quaternion`` loop (the settings of ``bench_fusion``), against the fusion stage as the pipeline runs
  it: ``fuse_trial``, ``orientations.sto``, the statistics, the rerun logging of the fusion entities and the
  saving of that recording. Ratio = imufusion's time / the stage's time (target >= 1).
* **Batch**: ``imupipe batch`` of eight 10-minute trials (seeds 0..7) with ``-j 2`` and ``-j 1`` in fresh
  processes (``bench_batch``'s harness: the CPU other processes used meanwhile is printed beside the ratio);
  target ratio >= 1.6; every result file of the two batches compared byte for byte (``run.rrd``,
  ``provenance.json`` and the wall times in ``summary.json`` (``timings_s``, ``*_time_s``) left out: they hold
  times and ids).

The machine may be shared: the load average is printed before each measurement and the ratios are the numbers
that matter (both sides measured in the same run). Run: ``python benchmarks/bench_scale.py [--minutes 1 10 60]
[--repeats 3] [--skip-batch] [--keep DIR] [--no-write] [--fusion-only]`` (``--fusion-only``: the fusion comparison
alone, on the 10-minute trial of ``--keep``, rewriting only SCALE.md's fusion section).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import tomllib
from pathlib import Path
from typing import Any

from imupipe.pipeline import STAGE_NAMES

HERE = Path(__file__).resolve().parent
DEMO = HERE.parent / "configs" / "demo.toml"
SCALE_MD = HERE / "SCALE.md"
STAGES = STAGE_NAMES
CYCLE_S = (
    2.5 + 3.5 + 2.2 + 3.5
)  # SynthConfig's nominal stand-to-sit, seated rest, sit-to-stand, standing rest
TARGETS = {"ratio_fusion": 1.0, "wall_60_s": 60.0, "rss_60_gb": 1.5, "wall_10_s": 15.0, "exponent": 1.1}


def _load(name: str) -> Any:
    spec = importlib.util.spec_from_file_location(name, HERE / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def make_trial(root: Path, minutes: float, seed: int = 0) -> tuple[Path, Path]:
    """A synthetic trial of about ``minutes`` (written once into ``root``) and its demo-settings config."""
    import tomli_w

    from imupipe.synth import SynthConfig, generate_trial, write_trial

    reps = max(1, round((60.0 * minutes - 5.0) / CYCLE_S))
    trial = root / f"trial_{minutes:g}min_seed{seed}"
    if not (trial / "trial.toml").is_file():
        write_trial(generate_trial(SynthConfig(seed=seed, n_repetitions=reps)), trial)
    inp = tomllib.loads((trial / "trial.toml").read_text())["input"]
    demo = tomllib.loads(DEMO.read_text())
    cfg = root / f"run_{minutes:g}min_seed{seed}.toml"
    doc = {**demo, "input": {"path": str(trial), "rate_hz": 100.0, "sensors": inp["sensors"]}}
    cfg.write_text(tomli_w.dumps(doc))
    return trial, cfg


class _RssWatch(threading.Thread):
    """VmRSS of one process every 20 ms [bytes], with the time of each sample."""

    def __init__(self, pid: int) -> None:
        super().__init__(daemon=True)
        self.pid, self.samples, self.stop = pid, [], threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            try:
                with open(f"/proc/{self.pid}/status") as fh:
                    kb = next(int(line.split()[1]) for line in fh if line.startswith("VmRSS:"))
                self.samples.append((time.perf_counter(), kb * 1024))
            except (OSError, StopIteration, ValueError):
                pass
            self.stop.wait(0.02)


def _cpu_s(pid: int) -> float:
    """CPU time (user + system, all threads) a process has used so far [s] (/proc/<pid>/stat)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def run_chain(config: Path, out: Path) -> dict[str, Any]:
    """``imupipe run CONFIG -o OUT --force`` in a fresh process: wall, peak RSS, per-stage time and RSS."""
    cmd = [sys.executable, "-u", "-m", "imupipe_cli", "run", str(config), "-o", str(out), "--force"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    watch = _RssWatch(proc.pid)
    watch.start()
    marks: list[tuple[float, str, float]] = []
    assert proc.stdout is not None
    start_cpu = _cpu_s(proc.pid)
    for line in proc.stdout:
        words = line.split()  # the runner's progress lines are indented; the final table's are not
        if (
            line.startswith("  ")
            and len(words) >= 2
            and words[0] in STAGES
            and words[1] in ("ran", "failed:")
        ):
            marks.append((time.perf_counter(), words[0], _cpu_s(proc.pid)))
    err = proc.stderr.read() if proc.stderr else ""
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    watch.stop.set()
    watch.join()
    if proc.returncode:
        raise RuntimeError(f"imupipe run {config} exited {proc.returncode}: {err.strip()[-400:]}")
    summary = json.loads((out / "summary.json").read_text())
    rss: dict[str, float] = {}
    cpu: dict[str, float] = {}
    start, cpu0 = t0, start_cpu
    for when, name, cpu1 in marks:
        inside = [b for t, b in watch.samples if start <= t <= when]
        rss[name] = max(inside, default=0) / 1e6
        cpu[name] = cpu1 - cpu0
        start, cpu0 = when, cpu1
    return {
        "wall_s": wall,
        "peak_rss_mb": usage.ru_maxrss * 1024 / 1e6,  # Linux: KiB; MB (1e6 bytes) as the stage windows
        "stage_s": {k: v for k, v in summary["timings_s"].items() if k in STAGES or k == "viz"},
        "stage_rss_mb": rss,
        "stage_cpu_s": cpu,
        "cpu_s": usage.ru_utime + usage.ru_stime,
        "total_s": summary["timings_s"]["total"],
        "failed": summary.get("failed", {}),
        "files_mb": {p.name: p.stat().st_size / 1e6 for p in sorted(out.iterdir()) if p.is_file()},
    }


def fusion_vs_imufusion(config: Path, repeats: int) -> dict[str, Any]:
    """The fusion stage (filter, smoother, orientations.sto, statistics, rerun logging and save) against
    imufusion's update loop on the same samples, one thread, interleaved, medians [s]."""
    from imupipe.config import load_config
    from imupipe.io.trial import read_trial
    from imupipe.pipeline import _02_fusion
    from imupipe.viz.recording import new_recording, save_recording

    bench_fusion = _load("bench_fusion")
    cfg = load_config(config)
    trial = read_trial(
        cfg.input.path, rate_hz=cfg.input.rate_hz, sensors=dict(cfg.input.sensors)
    )  # parsing: not timed
    streams = bench_fusion._streams(trial)
    samples = trial.n_samples * len(trial.sensors)

    def stage(out: Path) -> None:
        result = _02_fusion.run(_02_fusion.FusionInputs(ingest=trial), cfg, out)
        rec = new_recording("bench-scale")
        _02_fusion.log(rec, result.artifact, cfg)
        save_recording(rec, out / "fusion.rrd")

    with tempfile.TemporaryDirectory() as tmp:
        stage(Path(tmp))  # numba kernels loaded (or compiled) once, as in a pipeline's first stage call
        runs: dict[str, list[float]] = {"imufusion": [], "stage": [], "imufusion_cpu": [], "stage_cpu": []}
        for _ in range(repeats):
            for name, fn in (
                ("imufusion", lambda: bench_fusion._imufusion_run(streams, trial.rate_hz)),
                ("stage", lambda: stage(Path(tmp))),
            ):
                t0, c0 = time.perf_counter(), time.process_time()
                fn()
                runs[name].append(time.perf_counter() - t0)
                runs[f"{name}_cpu"].append(time.process_time() - c0)  # all threads of this process
        sto_mb = (Path(tmp) / _02_fusion.OUTPUT).stat().st_size / 1e6
    med = {k: statistics.median(v) for k, v in runs.items()}
    return {
        "samples": samples,
        "imufusion_s": med["imufusion"],
        "stage_s": med["stage"],
        "ratio": med["imufusion"] / med["stage"],
        "imufusion_cpu_s": med["imufusion_cpu"],
        "stage_cpu_s": med["stage_cpu"],
        "ratio_cpu": med["imufusion_cpu"] / med["stage_cpu"],
        "sto_mb": sto_mb,
        "runs": runs,
    }


def _without_timings(doc: Any) -> Any:
    """A summary without its wall times: ``timings_s`` and every ``*_time_s`` (e.g. the Riccati solve time)."""
    if isinstance(doc, dict):
        return {
            k: _without_timings(v) for k, v in doc.items() if k != "timings_s" and not k.endswith("_time_s")
        }
    if isinstance(doc, list):
        return [_without_timings(v) for v in doc]
    return doc


def _same_results(a: Path, b: Path) -> tuple[bool, list[str]]:
    """Every result file of two batch folders byte for byte (run.rrd, provenance.json and the wall times in
    summary.json left out)."""
    diffs = []
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file() and ".cache" not in p.parts)
    for rel in files:
        if rel.name in ("run.rrd", "provenance.json", "batch_summary.json", "batch_report.md"):
            continue
        x, y = a / rel, b / rel
        if not y.is_file():
            diffs.append(f"{rel} missing")
            continue
        if rel.name == "summary.json":
            ja, jb = (_without_timings(json.loads(p.read_text())) for p in (x, y))
            if json.dumps(ja, sort_keys=True) != json.dumps(jb, sort_keys=True):
                diffs.append(str(rel))
        elif x.read_bytes() != y.read_bytes():
            diffs.append(str(rel))
    return not diffs, diffs


def batch(root: Path) -> dict[str, Any]:
    bench_batch = _load("bench_batch")
    configs = [make_trial(root, 10, seed)[1] for seed in range(8)]
    for name in ("batch_warmup", "batch_j1", "batch_j2"):  # a kept folder's stage caches would time nothing
        shutil.rmtree(root / name, ignore_errors=True)
    bench_batch._batch(configs[:1], root / "batch_warmup", 1)
    capacity = bench_batch.parallel_capacity()
    t1, one = bench_batch._batch(configs, root / "batch_j1", 1)
    t2, two = bench_batch._batch(configs, root / "batch_j2", 2)
    same, diffs = _same_results(root / "batch_j1", root / "batch_j2")
    return {
        "j1_s": t1,
        "j2_s": t2,
        "ratio": t1 / t2,
        "same": same,
        "diffs": diffs[:10],
        "capacity": capacity,
        "others_s": [one["others_s"], two["others_s"]],
        "stolen_s": [one["stolen_s"], two["stolen_s"]],
    }


def _exponent(a: float, b: float, na: float, nb: float) -> float:
    return math.log(b / a) / math.log(nb / na) if a > 0 and b > 0 else float("nan")


def report(
    chains: dict[float, dict], samples: dict[float, int], fusion: dict | None, batch_: dict | None
) -> str:
    """SCALE.md: the tables of this run."""
    mins = sorted(chains)
    out = [
        "# Scale (issue 15): generated by `python benchmarks/bench_scale.py`",
        "",
        f"Machine: {os.cpu_count()} cores; load average before each trial "
        + ", ".join(f"{chains[m]['load']:.1f}" for m in mins)
        + " (a shared machine: ratios measured side by side and CPU times are the numbers to read; wall times are"
        " upper bounds).",
        "",
        "## Whole chain, demo settings, fresh process per trial",
        "",
        "Each cell: wall time [s] (the stage body, from summary.json) / CPU time [s] of the process between the",
        "stage's progress line and the previous one (the stage and its rerun logging; less sensitive to a busy",
        "machine) / peak RSS [MB] in that window. Exponents between 10 and 60 minutes (1 = linear).",
        "",
    ]
    both = 10 in chains and 60 in chains
    head = (
        "| stage | "
        + " | ".join(f"{m:g} min" for m in mins)
        + (" | exp. wall | exp. CPU |" if both else " |")
    )
    out += [head, "|---|" + "---|" * len(mins) + ("---|---|" if both else "")]
    nan = float("nan")
    for st in (*STAGES, "viz"):
        row = [st]
        for m in mins:
            c = chains[m]
            row.append(
                f"{c['stage_s'].get(st, nan):.2f} / {c['stage_cpu_s'].get(st, nan):.2f} / "
                f"{c['stage_rss_mb'].get(st, nan):.0f}"
            )
        if both:
            a, b = chains[10], chains[60]
            row.append(
                f"{_exponent(a['stage_s'].get(st, 0), b['stage_s'].get(st, 0), samples[10], samples[60]):.2f}"
            )
            row.append(
                f"{_exponent(a['stage_cpu_s'].get(st, 0), b['stage_cpu_s'].get(st, 0), samples[10], samples[60]):.2f}"
            )
        out.append("| " + " | ".join(row) + " |")
    row = ["**whole process** (start to exit)"]
    row += [
        f"{chains[m]['wall_s']:.1f} / {chains[m]['cpu_s']:.1f} / {chains[m]['peak_rss_mb']:.0f}" for m in mins
    ]
    if both:
        row.append(f"{_exponent(chains[10]['wall_s'], chains[60]['wall_s'], samples[10], samples[60]):.2f}")
        row.append(f"{_exponent(chains[10]['cpu_s'], chains[60]['cpu_s'], samples[10], samples[60]):.2f}")
    out.append("| " + " | ".join(row) + " |")
    out += ["", "Samples per sensor: " + ", ".join(f"{m:g} min {samples[m]}" for m in mins) + "."]
    out += [
        "",
        "Result files of the longest trial [MB]: "
        + ", ".join(f"{k} {v:.1f}" for k, v in chains[mins[-1]]["files_mb"].items() if v >= 0.05)
        + ".",
    ]
    if fusion:
        out += ["", *_fusion_section(fusion)]
    if batch_:
        out += [
            "",
            "## Batch of eight 10-minute trials",
            "",
            f"`-j 1` {batch_['j1_s']:.1f} s, `-j 2` {batch_['j2_s']:.1f} s: **ratio {batch_['ratio']:.2f}** (target >= 1.6); "
            f"result files byte-identical: {batch_['same']}; parallel capacity measured before: {batch_['capacity']:.2f} "
            f"cores; CPU used by other processes during the batches: {batch_['others_s'][0]:.0f} s, {batch_['others_s'][1]:.0f} s.",
        ]
    return "\n".join(out) + "\n"


FUSION_HEADING = "## Fusion stage against imufusion (same samples, parsing excluded, one thread)"


def _fusion_section(fusion: dict[str, Any]) -> list[str]:
    """SCALE.md's fusion section: heading, blank line, the paragraph."""
    load = f" Load average {fusion['load']:.1f} when it started." if "load" in fusion else ""
    return [
        FUSION_HEADING,
        "",
        f"{fusion['samples']} sensor samples (10-minute trial): imufusion's update loop {fusion['imufusion_s']:.3f} s; "
        f"the fusion stage (filter + smoother + orientations.sto ({fusion['sto_mb']:.1f} MB) + statistics + rerun "
        f"logging and save) {fusion['stage_s']:.3f} s: **ratio {fusion['ratio']:.2f}** (target >= 1); in CPU "
        f"time (this process, every thread: rerun encodes on its own) {fusion['imufusion_cpu_s']:.3f} s against "
        f"{fusion['stage_cpu_s']:.3f} s: **ratio {fusion['ratio_cpu']:.2f}** (less sensitive to a busy machine). "
        f"Median of {len(fusion['runs']['stage'])} interleaved runs each.{load}",
    ]


def replace_fusion_section(text: str, fusion: dict[str, Any]) -> str:
    """``text`` (SCALE.md) with its fusion section replaced by this run's (appended when it has none)."""
    lines = text.rstrip("\n").split("\n")
    new = _fusion_section(fusion)
    if FUSION_HEADING not in lines:
        return "\n".join([*lines, "", *new]) + "\n"
    start = lines.index(FUSION_HEADING)
    stop = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    tail = ["", *lines[stop:]] if stop < len(lines) else []
    return "\n".join([*lines[:start], *new, *tail]) + "\n"


def _print_fusion(fusion: dict[str, Any]) -> None:
    print(
        f"fusion stage {fusion['stage_s']:.3f} s vs imufusion loop {fusion['imufusion_s']:.3f} s on "
        f"{fusion['samples']} samples: ratio {fusion['ratio']:.2f} (CPU time {fusion['ratio_cpu']:.2f}; "
        f"target >= 1; load {os.getloadavg()[0]:.2f})",
        flush=True,
    )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, nargs="+", default=[1.0, 10.0, 60.0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-batch", action="store_true")
    ap.add_argument("--keep", type=Path, default=None, help="folder for the trials (reused when present)")
    ap.add_argument("--no-write", action="store_true", help="do not rewrite benchmarks/SCALE.md")
    ap.add_argument(
        "--fusion-only",
        action="store_true",
        help="only the fusion stage against imufusion on the 10-minute trial (no chains, no batch); rewrites only "
        "SCALE.md's fusion section",
    )
    args = ap.parse_args(argv)
    tmp = tempfile.TemporaryDirectory() if args.keep is None else None
    root = args.keep or Path(tmp.name)  # type: ignore[union-attr]
    root.mkdir(parents=True, exist_ok=True)
    try:
        if args.fusion_only:
            load = os.getloadavg()[0]
            print(f"fusion vs imufusion (load {load:.2f}) ...", flush=True)
            fusion = {**fusion_vs_imufusion(make_trial(root, 10)[1], args.repeats), "load": load}
            _print_fusion(fusion)
            if not args.no_write:
                SCALE_MD.write_text(replace_fusion_section(SCALE_MD.read_text(), fusion))
            return {"fusion": fusion}
        chains, samples = {}, {}
        for m in args.minutes:
            _, cfg = make_trial(root, m)
            load = os.getloadavg()[0]
            res = run_chain(cfg, root / f"out_{m:g}min")
            res["load"] = load
            summary = json.loads((root / f"out_{m:g}min" / "summary.json").read_text())
            samples[m] = int(summary["stages"]["ingest"]["headline"]["samples"])
            chains[m] = res
            print(
                f"{m:g} min ({samples[m]} samples/sensor, load {load:.2f}): wall {res['wall_s']:.1f} s, CPU "
                f"{res['cpu_s']:.1f} s, peak "
                f"{res['peak_rss_mb']:.0f} MB; "
                + ", ".join(f"{k} {v:.2f}" for k, v in res["stage_s"].items()),
                flush=True,
            )
        fusion = None
        if 10 in args.minutes:
            load = os.getloadavg()[0]
            print(f"fusion vs imufusion (load {load:.2f}) ...", flush=True)
            fusion = {**fusion_vs_imufusion(make_trial(root, 10)[1], args.repeats), "load": load}
            _print_fusion(fusion)
        batch_ = None
        if not args.skip_batch:
            print(f"batch of eight 10-minute trials (load {os.getloadavg()[0]:.2f}) ...", flush=True)
            batch_ = batch(root)
            print(
                f"batch -j 1 {batch_['j1_s']:.1f} s, -j 2 {batch_['j2_s']:.1f} s: ratio {batch_['ratio']:.2f} "
                f"(target >= 1.6); byte-identical {batch_['same']} {batch_['diffs']}",
                flush=True,
            )
        (root / "bench_scale.json").write_text(
            json.dumps({"chains": chains, "samples": samples, "fusion": fusion, "batch": batch_}, default=str)
        )
        text = report(chains, samples, fusion, batch_)
        print(text)
        if not args.no_write:
            SCALE_MD.write_text(text)
        return {"chains": chains, "samples": samples, "fusion": fusion, "batch": batch_}
    finally:
        if tmp is not None:
            tmp.cleanup()


if __name__ == "__main__":
    main()
