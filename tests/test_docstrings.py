"""Docstring coverage of the public API: public functions, classes and methods of ``imupipe/`` (no leading
underscore; dunders, overloads and property setters excluded) have a docstring, at least ``FLOOR`` of them.

Run it as a script for the figures per package and the undocumented names::

    python3 -m uv run --locked python tests/test_docstrings.py
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "imupipe"
#: Issue 16 asks for >= 95 %; 96.2 % when this test was written (86.3 % before).
FLOOR = 0.95


def _public(body: list[ast.stmt], prefix: str = "") -> list[tuple[str, bool]]:
    out = []
    for node in body:
        if not isinstance(
            node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef
        ) or node.name.startswith("_"):
            continue
        decorators = {
            d.id if isinstance(d, ast.Name) else getattr(d, "attr", "") for d in node.decorator_list
        }
        if decorators & {"overload", "setter", "deleter"}:
            continue
        out.append((prefix + node.name, ast.get_docstring(node) is not None))
        if isinstance(node, ast.ClassDef):
            out += _public(node.body, prefix + node.name + ".")
    return out


def coverage(root: Path = ROOT) -> tuple[Counter[str], Counter[str], list[str]]:
    """Per package (``(base)`` for the base modules): public names, documented names; the undocumented ones."""
    total: Counter[str] = Counter()
    documented: Counter[str] = Counter()
    missing = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        package = rel.parts[0] if len(rel.parts) > 1 else "(base)"
        for name, has_doc in _public(ast.parse(path.read_text(encoding="utf-8")).body):
            total[package] += 1
            documented[package] += has_doc
            if not has_doc:
                missing.append(f"imupipe/{rel.as_posix()}: {name}")
    return total, documented, missing


def test_public_api_docstring_coverage() -> None:
    total, documented, missing = coverage()
    share = sum(documented.values()) / sum(total.values())
    assert share >= FLOOR, (
        f"{share:.1%} of the public API documented (< {FLOOR:.0%}); missing:\n" + "\n".join(missing)
    )


def test_the_count_sees_a_missing_docstring(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "mod.py").write_text(
        'def f():\n    """Doc."""\n\ndef g():\n    pass\n\ndef _h():\n    pass\n\n'
        'class C:\n    """Doc."""\n\n    def m(self):\n        pass\n\n    def __len__(self):\n        return 0\n'
    )
    total, documented, missing = coverage(tmp_path)
    assert (total["pkg"], documented["pkg"]) == (4, 2)
    assert missing == ["imupipe/pkg/mod.py: g", "imupipe/pkg/mod.py: C.m"]


if __name__ == "__main__":
    total, documented, missing = coverage()
    for package in sorted(total):
        print(
            f"{package:12s} {documented[package]:4d}/{total[package]:4d} {documented[package] / total[package]:6.1%}"
        )
    print(f"{'total':12s} {sum(documented.values()):4d}/{sum(total.values()):4d}", file=sys.stdout)
    print("\n".join(missing))
