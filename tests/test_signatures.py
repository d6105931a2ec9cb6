"""A call that passes many numbers names them: no public function of ``imupipe/`` takes more than
``MAX_POSITIONAL_NUMBERS`` numeric parameters by position (issue 16); the rest are keyword-only (after ``*``).

numba kernels (``@njit``) are exempt: numba compiles positional signatures, and their callers are one wrapper each.
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "imupipe"
MAX_POSITIONAL_NUMBERS = 6
_NUMERIC = {"float", "int", "np.ndarray", "float | None", "int | None", "np.ndarray | None"}


def _numeric_positional(func: ast.FunctionDef) -> list[str]:
    params = [a for a in func.args.posonlyargs + func.args.args if a.arg not in ("self", "cls")]
    return [a.arg for a in params if a.annotation is not None and ast.unparse(a.annotation) in _NUMERIC]


def _offenders(tree: ast.AST) -> list[tuple[str, int, int]]:
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.FunctionDef) or node.name.startswith("_"):
            continue
        if any("njit" in ast.unparse(d) for d in node.decorator_list):
            continue
        numbers = _numeric_positional(node)
        if len(numbers) > MAX_POSITIONAL_NUMBERS:
            out.append((node.name, node.lineno, len(numbers)))
    return out


def test_no_public_function_takes_many_numbers_by_position() -> None:
    problems = [
        f"imupipe/{path.relative_to(ROOT).as_posix()}:{line}: {name} takes {n} numbers by position"
        for path in sorted(ROOT.rglob("*.py"))
        for name, line, n in _offenders(ast.parse(path.read_text(encoding="utf-8")))
    ]
    assert not problems, "\n".join(problems)


def test_the_scan_sees_a_long_positional_signature() -> None:
    src = (
        "def f(a: float, b: float, c: int, d: float, e: np.ndarray, f: float, g: float) -> None: ...\n"
        "def g(a: float, b: float, c: int, *, d: float, e: float, f: float, g: float) -> None: ...\n"
        "@njit\ndef h(a: float, b: float, c: int, d: float, e: float, f: float, g: float) -> None: ...\n"
    )
    assert [name for name, _, _ in _offenders(ast.parse(src))] == ["f"]


def test_the_many_number_calls_of_issue_16_are_keyword_only() -> None:
    from imupipe.balance.assist import admittance_step
    from imupipe.balance.transparency import beta_sweep, simulate_assisted
    from imupipe.motion.edges import onset_before
    from imupipe.pipeline.control_chain import diverged_document

    keyword_only = {
        admittance_step: ("dt_s", "inertia_kg_m2"),
        onset_before: ("floor", "anchor", "threshold", "noise", "reach"),
        diverged_document: ("period_s", "periods", "perturbation_rad", "mass_mismatch", "seed", "mode"),
        simulate_assisted: ("wearer", "params", "support", "seated"),
        beta_sweep: ("wearer", "params", "betas", "support", "seated"),
    }
    for func, names in keyword_only.items():
        params = inspect.signature(func).parameters
        assert all(params[n].kind is inspect.Parameter.KEYWORD_ONLY for n in names), func.__name__
