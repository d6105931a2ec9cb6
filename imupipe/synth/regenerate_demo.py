"""Regenerate the bundled demo dataset: ``python -m imupipe.synth.regenerate_demo [OUT_DIR]``.

Writes ``datasets/demo`` (by default, relative to the repository root) from the default realistic
:class:`~imupipe.synth.config.SynthConfig` with seed 0; equivalent to ``imupipe synth -o datasets/demo --seed 0``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from imupipe.synth.write import synthesize

DEMO_SEED = 0
DEFAULT_DEMO_DIR = Path(__file__).resolve().parents[2] / "datasets" / "demo"


def main(argv: list[str] | None = None) -> int:
    """Regenerate the bundled dataset ``datasets/demo``; returns the exit code."""
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else DEFAULT_DEMO_DIR
    path = synthesize(out, seed=DEMO_SEED)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
