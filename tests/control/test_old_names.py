"""CHANGELOG 0.2.0 promised that the controller's names of ``imupipe.control.controller`` still resolve after the
split into tables, law and synthesis: the same objects, not copies, and without an import cycle."""

from __future__ import annotations

import importlib

import pytest

OLD = {
    "TransverseController": "imupipe.control.law",
    "ControlOutput": "imupipe.control.law",
    "ControllerProblem": "imupipe.control.synthesis",
    "build_controller_problem": "imupipe.control.synthesis",
    "synthesise_controller": "imupipe.control.synthesis",
    "wide_integral": "imupipe.control.synthesis",
    "OrbitTable": "imupipe.control.tables",
    "GainTable": "imupipe.control.tables",
    "ChebyshevSeries": "imupipe.control.tables",
}


@pytest.mark.parametrize("name", sorted(OLD))
def test_old_controller_names_are_the_new_objects(name: str) -> None:
    old = importlib.import_module("imupipe.control.controller")
    new = importlib.import_module(OLD[name])
    assert getattr(old, name) is getattr(new, name)
    assert name in old.__all__


def test_nothing_inside_imupipe_uses_the_old_path() -> None:
    """The compatibility module is for users' scripts; the package itself imports the new modules."""
    from pathlib import Path

    import imupipe

    root = Path(imupipe.__file__).parent
    users = [
        str(p.relative_to(root))
        for p in root.rglob("*.py")
        if "imupipe.control.controller" in p.read_text(encoding="utf-8") and p.name != "controller.py"
    ]
    assert users == []
