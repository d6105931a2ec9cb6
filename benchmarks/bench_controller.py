"""The exported transverse controller (seed 004 eq. 4.55, 4.59, 4.76) in C: time per call vs a 1 kHz budget.

Cases: the seed's cart-pendulum (``configs/cart_pendulum.toml``, 3 transverse states) and the human4 postural
sway (``configs/human4_control.toml``, 7 states). Each controller is synthesised, exported through casadi's
code generation (:mod:`imupipe.control.export`, written by :mod:`imupipe.pipeline.controller_export`), compiled with the system C compiler (``-O2``) and timed by a
C loop (no Python in the loop); the Python controller (Pinocchio) is timed alongside, and the largest
difference between the two on 20 states near the orbit is printed. Run: ``python benchmarks/bench_controller.py``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from imupipe.control.law import TransverseController
from imupipe.io.c_export import time_per_call_c
from imupipe.pipeline.control_spec import synthesise_from_spec
from imupipe.pipeline.controller_export import compile_controller, export_controller

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
CASES = ("cart_pendulum.toml", "human4_control.toml")
BUDGET_S = 1e-3  # one period of a 1 kHz exoskeleton loop


def _states(controller: TransverseController, count: int) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    orbit = controller.system.orbit
    out = []
    for t in rng.uniform(0.0, orbit.period_s, count):
        q, qd = orbit.reduced.full_state(*orbit.state(float(t))[:2])
        out.append(np.concatenate([q + rng.normal(0, 1e-3, q.size), qd + rng.normal(0, 1e-3, q.size)]))
    return out


def run_case(spec_name: str, work: Path) -> dict[str, object]:
    """Synthesise, export, compile and time one spec's controller."""
    controller, _ = synthesise_from_spec(CONFIGS / spec_name)
    n = controller.system.model.n
    export = export_controller(controller, work / spec_name.removesuffix(".toml"))
    compiled = compile_controller(export)
    states = _states(controller, 20)
    worst = 0.0
    for x in states:
        out = controller.evaluate(x[:n], x[n:])
        want = np.concatenate([out.u, [out.tau_s], out.x_perp, out.v])
        worst = max(worst, float(np.abs(compiled(x) - want).max()))
    start = time.perf_counter()
    for x in states * 10:
        controller.evaluate(x[:n], x[n:])
    python_s = (time.perf_counter() - start) / (10 * len(states))
    c_s = time_per_call_c(export.c, states[0], calls=20000)
    return {
        "case": spec_name,
        "n_states": controller.system.n_states,
        "table": controller.gain_table.t_s.size,
        "c_s": c_s,
        "python_s": python_s,
        "max_diff": worst,
    }


def main() -> int:
    """Print one row per case: C and Python time per call, their ratio, the budget share, the difference."""
    print(f"transverse controller per call (C: -O2, timed in a C loop); budget {BUDGET_S * 1e3:g} ms (1 kHz)")
    print(
        f"{'case':22s} {'k':>2s} {'table':>5s} {'C [us]':>8s} {'Python [us]':>11s} {'ratio':>6s} "
        f"{'budget':>7s} {'max |C - Python|':>16s}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for name in CASES:
            r = run_case(name, Path(tmp))
            c_s, py_s = float(r["c_s"]), float(r["python_s"])  # type: ignore[arg-type]
            print(
                f"{name:22s} {r['n_states']:2d} {r['table']:5d} {c_s * 1e6:8.2f} {py_s * 1e6:11.1f} "
                f"{py_s / c_s:6.1f} {c_s / BUDGET_S:7.2%} {float(r['max_diff']):16.2e}"
            )  # type: ignore[arg-type]
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
