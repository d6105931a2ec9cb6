"""``imupipe.constants``: the physical constants are declared once and equal, bit for bit, the literals they
replaced (so no result moved); no module outside it writes gravity or a degree conversion as a bare number."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np

from imupipe import constants, conventions
from imupipe.constants import DEG_PER_RAD, GRAVITY_MPS2, RAD_PER_DEG, STANDARD_GRAVITY_MPS2

PACKAGE = Path(constants.__file__).parent
#: Modules other engineers own now (issue 12: the fusion parameters and their config section): they keep their
#: own declarations until that work merges; listed here so that a new one anywhere else fails.
NOT_YET = ("fusion/", "config/sensing.py")


def test_values_are_the_replaced_literals_bit_for_bit() -> None:
    assert STANDARD_GRAVITY_MPS2 == 9.80665
    assert GRAVITY_MPS2 == 9.81
    # the forms the modules wrote before (math.pi / 180.0, np.pi / 180.0, 3.141592653589793 / 180.0, 180 / np.pi)
    assert RAD_PER_DEG == math.pi / 180.0 == np.pi / 180.0 == 3.141592653589793 / 180.0
    assert DEG_PER_RAD == 180.0 / np.pi
    assert float(np.deg2rad(1.0)) == RAD_PER_DEG and float(np.rad2deg(1.0)) == DEG_PER_RAD


def test_the_pair_converts_back_and_forth() -> None:
    deg = np.linspace(-720.0, 720.0, 1441)
    np.testing.assert_allclose(deg * RAD_PER_DEG * DEG_PER_RAD, deg, rtol=1e-15, atol=1e-12)
    np.testing.assert_allclose(deg * RAD_PER_DEG, np.radians(deg), rtol=1e-15)
    assert math.isclose(90.0 * RAD_PER_DEG, math.pi / 2, rel_tol=1e-15)


def test_conventions_gravity_is_the_constant() -> None:
    assert conventions.GRAVITY_MPS2 is GRAVITY_MPS2
    np.testing.assert_array_equal(conventions.GRAVITY_IN_WORLD_MPS2, [0.0, 0.0, -GRAVITY_MPS2])


def _bare_constants(tree: ast.AST) -> list[tuple[int, str]]:
    """Numeric literals 9.81 / 9.80665 and ``pi / 180`` or ``180 / pi`` written out, with their line."""
    found = []
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Constant)
            and node.value in (9.81, 9.80665)
            and not isinstance(node.value, bool)
        ):
            found.append((node.lineno, repr(node.value)))
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
            text = ast.unparse(node).replace(" ", "")
            if (
                text.endswith("/180.0")
                or text.endswith("/180")
                or text.startswith("180.0/")
                or text.startswith("180/")
            ):
                if "pi" in text or "3.14159" in text:
                    found.append((node.lineno, ast.unparse(node)))
    return found


def test_no_module_writes_them_out() -> None:
    problems = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        if rel == "constants.py" or rel.startswith(NOT_YET):
            continue
        for line, text in _bare_constants(ast.parse(path.read_text(encoding="utf-8"))):
            problems.append(f"imupipe/{rel}:{line}: {text} (use imupipe.constants)")
    assert not problems, "\n".join(problems)


def test_the_scan_finds_each_form() -> None:
    src = "a = 9.81\nb = 200e-6 * 9.80665\nc = math.pi / 180.0\nd = 180.0 / np.pi\ne = x / 180.0\n"
    assert sorted(line for line, _ in _bare_constants(ast.parse(src))) == [1, 2, 3, 4]
