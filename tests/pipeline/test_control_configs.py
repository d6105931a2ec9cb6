"""The three control configs of ``configs/`` give the committed ``control.json`` and ``simulation.json``.

Each ``configs/<name>.toml`` is run in-process by :func:`run_control_spec` (``imupipe control``) and compared with
``tests/pipeline/control_configs/<name>/``: the same keys, the same strings, bools and nulls, every number within
a relative 1e-12 (bit-exact floats can differ across CPUs and BLAS builds; this session's check compared bytes).
The committed files leave out ``riccati_solve_time_s``, a wall time. Regenerate them after an intended change,
and say why in the commit:

    python3 -m uv run --locked python tests/pipeline/test_control_configs.py
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import pytest

from imupipe.pipeline.control_spec import run_control_spec

ROOT = Path(__file__).resolve().parents[2]
EXPECTED = Path(__file__).resolve().parent / "control_configs"
NAMES = ("cart_pendulum", "human4_control", "human4_rest_to_rest")
WALL_TIME = "riccati_solve_time_s"
RTOL = 1e-12


def _committed(doc: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in doc.items() if k != WALL_TIME}


def _differences(got: Any, want: Any, where: str = "") -> list[str]:
    """Where two JSON trees differ: a key, a length, a type or a number beyond ``RTOL``."""
    if isinstance(want, dict) and isinstance(got, dict):
        if set(got) != set(want):
            return [f"{where}: keys {sorted(set(got) ^ set(want))} differ"]
        return [d for k in sorted(want) for d in _differences(got[k], want[k], f"{where}.{k}")]
    if isinstance(want, list) and isinstance(got, list):
        if len(got) != len(want):
            return [f"{where}: {len(got)} items, expected {len(want)}"]
        return [
            d
            for i, (g, w) in enumerate(zip(got, want, strict=True))
            for d in _differences(g, w, f"{where}[{i}]")
        ]
    numbers = (int, float)
    if isinstance(want, numbers) and isinstance(got, numbers) and not isinstance(want, bool):
        if isinstance(got, bool) or not math.isclose(got, want, rel_tol=RTOL, abs_tol=0.0):
            return [f"{where}: {got!r}, expected {want!r}"]
        return []
    return [] if type(got) is type(want) and got == want else [f"{where}: {got!r}, expected {want!r}"]


def test_differences_sees_a_change_in_the_13th_digit() -> None:
    """The comparison itself: equal trees pass, a relative 1e-11 change, a missing key or a type change do not."""
    doc = {"a": [1.0, {"b": 2.5, "c": None}], "kind": "periodic", "n": 3}
    assert _differences(doc, doc) == []
    assert _differences({**doc, "a": [1.0 + 1e-11, {"b": 2.5, "c": None}]}, doc)
    assert _differences({**doc, "a": [1.0 + 1e-13, {"b": 2.5, "c": None}]}, doc) == []
    assert _differences({k: v for k, v in doc.items() if k != "n"}, doc)
    assert _differences({**doc, "n": True}, doc) and _differences({**doc, "kind": "finite_horizon"}, doc)


@pytest.mark.parametrize("name", NAMES)
def test_control_config_gives_the_committed_documents(name: str, tmp_path: Path) -> None:
    control, simulation = run_control_spec(ROOT / "configs" / f"{name}.toml", tmp_path)
    assert isinstance(control[WALL_TIME], float) and control[WALL_TIME] >= 0.0
    for doc, file in ((control, "control.json"), (simulation, "simulation.json")):
        assert json.loads((tmp_path / file).read_text()) == doc  # what was written is what was returned
        want = json.loads((EXPECTED / name / file).read_text())
        problems = _differences(_committed(doc), want)
        assert not problems, f"{name}/{file}: " + "; ".join(problems[:10])


def _regenerate(out: Path = EXPECTED) -> None:
    import tempfile

    from imupipe.io.atomic import write_json

    for name in NAMES:
        with tempfile.TemporaryDirectory() as tmp:
            control, simulation = run_control_spec(ROOT / "configs" / f"{name}.toml", tmp)
        write_json(out / name / "control.json", _committed(control))
        write_json(out / name / "simulation.json", simulation)
        print(f"{name}: written to {out / name}")


if __name__ == "__main__":
    _regenerate(Path(sys.argv[1]) if len(sys.argv) > 1 else EXPECTED)
