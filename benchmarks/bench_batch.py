"""Batch scaling: 8 synthetic trials with ``-j 2`` against ``-j 1`` in one run (target speed-up >= 1.6 on 2 cores).

Each task is a whole recording (ingest -> report, rerun recording included). The control chain is disabled
(``control.enabled = false``): its cost is measured by ``bench_riccati``, and with it one run takes ~25 s.
Both batches run as a user runs them, ``imupipe batch ... -j N`` in a fresh process (imports included), after
one warm-up run that fills the numba cache. The numbers of both batches are checked equal.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

N_TRIALS = 8


def _configs(root: Path) -> list[Path]:
    from imupipe.synth import synthesize

    out = []
    for seed in range(N_TRIALS):
        trial = synthesize(root / f"trial{seed}", seed=seed)
        cfg = root / f"run{seed}.toml"
        cfg.write_text(f'[input]\npath = "{trial}"\nrate_hz = 100.0\n\n[control]\nenabled = false\n')
        text = (trial / "trial.toml").read_text()
        cfg.write_text(cfg.read_text() + "\n[input.sensors]\n" + text.split("[input.sensors]", 1)[1])
    return out + sorted(root.glob("run*.toml"))


def _batch(configs: list[Path], out: Path, jobs: int) -> tuple[float, dict]:
    cmd = [sys.executable, "-m", "imupipe_cli", "batch", *map(str, configs), "-o", str(out), "-j", str(jobs)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0, json.loads((out / "batch_summary.json").read_text())


def main() -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        configs = _configs(root)
        _batch(configs[:1], root / "warmup", 1)  # numba cache, OS file cache
        t1, one = _batch(configs, root / "j1", 1)
        t2, two = _batch(configs, root / "j2", 2)
        same = all(
            (root / "j1" / r["name"] / "angles.csv").read_bytes()
            == (root / "j2" / r["name"] / "angles.csv").read_bytes()
            and json.dumps(r["stages"], sort_keys=True) == json.dumps(s["stages"], sort_keys=True)
            for r, s in zip(one["runs"], two["runs"], strict=True)
        )
    speedup = t1 / t2
    print(f"batch of {N_TRIALS} trials: -j 1 {t1:.1f} s, -j 2 {t2:.1f} s")
    print(f"ratio (speed-up -j 2 / -j 1) = {speedup:.2f} (target >= 1.6); same numbers: {same}")
    return {"j1_s": t1, "j2_s": t2, "ratio": speedup, "same_numbers": float(same)}


if __name__ == "__main__":
    main()
