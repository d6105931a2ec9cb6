"""Run every benchmark: ``python3 -m uv run --locked python benchmarks/run.py [NAME ...]``.

Imports each ``benchmarks/bench_*.py`` (or only those named), calls its ``main()``, lets it print its table and
ratio line, and ends with one line per benchmark (its wall time and whether it completed). Exit 1 if any failed.
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _load(path: Path) -> object:
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = module
    spec.loader.exec_module(module)
    return module


def main(argv: list[str] | None = None) -> int:
    names = list(sys.argv[1:] if argv is None else argv)
    files = sorted(HERE.glob("bench_*.py"))
    if names:
        files = [f for f in files if f.stem in names or f.stem.removeprefix("bench_") in names]
    results: list[tuple[str, float, str]] = []
    for path in files:
        print(f"\n=== {path.stem} ===", flush=True)
        t0 = time.perf_counter()
        try:
            fn = _load(path).main  # type: ignore[attr-defined]
            takes_argv = bool(inspect.signature(fn).parameters)
            out = fn([]) if takes_argv else fn()
            status = "ok" if out in (None, 0) or isinstance(out, dict) else f"returned {out}"
        except Exception as err:  # one failing benchmark must not hide the others
            traceback.print_exc()
            status = f"failed: {type(err).__name__}: {err}"
        results.append((path.stem, time.perf_counter() - t0, status))
    print("\n=== summary ===")
    for name, seconds, status in results:
        print(f"{name:<16} {seconds:8.1f} s  {status}")
    return 0 if all(s == "ok" for _, _, s in results) else 1


if __name__ == "__main__":
    raise SystemExit(main())
