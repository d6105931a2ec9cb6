"""The layer map of ``docs/architecture.md``, enforced on every import of ``imupipe/`` and ``cli/imupipe_cli/``.

Every ``import`` and ``from ... import`` counts, wherever it stands: at module level, inside a function (an import
deferred for its cost still is a dependency, and one deferred to dodge a cycle is the cycle) and under
``if TYPE_CHECKING:`` (a type named in a signature is a dependency of the design; the feasible-VHC modules had a
cycle made of one). ``from P import name`` is an import of the module ``P.name`` when there is one (as grimp and
import-linter read it), else of ``P`` itself. Imports built from strings at run time (the pipeline's stage list)
are not seen; they are all in the pipeline layer, which may import everything but the CLI.

The rules (each failure names the file, the line and the rule):

1. every module belongs to a layer of :data:`LAYERS` (a new package is placed in the map, and the doc, first);
2. a module imports only its own package and the layers below its own; the packages of one layer do not import
   each other (the base modules excepted);
3. the CLI imports the pipeline layer, the config and the base modules only;
4. a pipeline stage module (``_NN_name.py``) imports no other stage module;
5. ``imupipe.control`` and ``imupipe.simulation`` hold no I/O: they import nothing of ``imupipe.io`` and call no
   file or process API (:data:`IO_CALLS`);
6. no import cycle between modules.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"imupipe": ROOT / "imupipe", "imupipe_cli": ROOT / "cli" / "imupipe_cli"}

#: The layers, lowest first (docs/architecture.md, "Layer map"). A module may import its own package and any
#: package of a lower layer. A name is a package or a module; the longest one that prefixes a module places it.
LAYERS: tuple[tuple[str, ...], ...] = (
    (  # shared base modules, usable anywhere (they import only each other)
        "imupipe",  # the root: __version__
        "imupipe.errors",
        "imupipe.conventions",
        "imupipe.rotations",
        "imupipe.jsonsafe",
        "imupipe.threads",
        "imupipe.interrupts",
        "imupipe.constants",
    ),
    ("imupipe.io",),
    ("imupipe.fusion",),
    ("imupipe.quality",),
    ("imupipe.kinematics",),
    ("imupipe.motion",),
    ("imupipe.vhc",),
    ("imupipe.dynamics",),
    ("imupipe.control",),
    ("imupipe.simulation",),
    ("imupipe.balance",),
    ("imupipe.synth", "imupipe.viz", "imupipe.report"),
    ("imupipe.config",),
    ("imupipe.pipeline",),
    ("imupipe_cli",),
)
BASE = LAYERS[0]
CLI_MAY_IMPORT = (*BASE, "imupipe.pipeline", "imupipe.config")
NO_IO = ("imupipe.control", "imupipe.simulation")
#: Calls that read or write files or start processes: ``open(...)``, ``Path.write_text`` and the like (any
#: receiver), ``json.dump``, ``subprocess.run``, ``os.replace``... (these receivers), and the modules behind them.
IO_METHODS = frozenset({"write_text", "write_bytes", "read_text", "read_bytes", "mkdir", "unlink", "tofile"})
IO_CALLS = {
    "json": {"dump", "load"},
    "pickle": {"dump", "load"},
    "np": {"save", "savez", "savetxt", "load", "loadtxt"},
    "os": {"open", "replace", "rename", "remove", "makedirs", "fsync"},
    "subprocess": {"run", "Popen", "call", "check_call", "check_output"},
}
IO_MODULES = frozenset({"subprocess", "shutil", "tempfile"})
_STAGE = re.compile(r"^imupipe\.pipeline\._\d\d_\w+$")


@dataclass(frozen=True)
class Import:
    """One import statement's target as a module of the tree, where it stands."""

    source: str
    target: str
    path: Path
    line: int

    def where(self) -> str:
        return f"{_rel(self.path, ROOT)}:{self.line}"


def modules(packages: Mapping[str, Path]) -> dict[str, tuple[Path, bool]]:
    """Dotted module name -> (file, is a package ``__init__``) for every ``.py`` below each package root."""
    out: dict[str, tuple[Path, bool]] = {}
    for name, root in packages.items():
        for path in sorted(root.rglob("*.py")):
            parts = [name, *path.relative_to(root).with_suffix("").parts]
            is_pkg = parts[-1] == "__init__"
            out[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    return out


def _known(name: str, mods: Mapping[str, object]) -> str | None:
    """``name`` or its nearest ancestor that is a module of the tree; None outside the tree."""
    while name:
        if name in mods:
            return name
        name = name.rpartition(".")[0]
    return None


def imports(mods: Mapping[str, tuple[Path, bool]]) -> Iterator[Import]:
    """Every import of every module (anywhere in its AST) that lands in the tree."""
    for source, (path, is_pkg) in mods.items():
        package = source if is_pkg else source.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                targets = [
                    f"{module}.{a.name}" if f"{module}.{a.name}" in mods else module for a in node.names
                ]
            for target in targets:
                known = _known(target, mods)
                if known is not None:
                    yield Import(source, known, path, node.lineno)


def layer_of(module: str) -> tuple[int, str] | None:
    """(rank, the layer entry that places it) of a module; None when no entry does."""
    best: tuple[int, str] | None = None
    for rank, names in enumerate(LAYERS):
        for name in names:
            inside = module == name or (
                module.startswith(name + ".") and name != "imupipe"
            )  # the root: itself
            if inside and (best is None or len(name) > len(best[1])):
                best = (rank, name)
    return best


def layer_problems(found: list[Import], mods: Mapping[str, object]) -> list[str]:
    """Rules 1-4 of the module docstring."""
    problems = [
        f"{m}: in no layer of LAYERS (place it in docs/architecture.md and here)"
        for m in mods
        if not layer_of(m)
    ]
    for imp in found:
        src, dst = layer_of(imp.source), layer_of(imp.target)
        if src is None or dst is None or src[1] == dst[1]:
            pass
        elif dst[0] > src[0] or (dst[0] == src[0] and src[0] != 0):
            problems.append(
                f"{imp.where()}: {imp.source} imports {imp.target} ({dst[1]} is not below {src[1]})"
            )
        cli = src is not None and src[1] == "imupipe_cli" and dst is not None
        if cli and dst[1] not in (*CLI_MAY_IMPORT, "imupipe_cli"):  # type: ignore[index]
            problems.append(
                f"{imp.where()}: the CLI imports {imp.target} (only pipeline, config, base modules)"
            )
        if _STAGE.match(imp.source) and _STAGE.match(imp.target) and imp.source != imp.target:
            problems.append(f"{imp.where()}: stage {imp.source} imports stage {imp.target}")
    return list(dict.fromkeys(problems))  # one line per import statement and target


def _rel(path: Path, root: Path) -> str:
    return str(path.relative_to(root)) if path.is_relative_to(root) else str(path)


def io_problems(found: list[Import], mods: Mapping[str, tuple[Path, bool]], root: Path = ROOT) -> list[str]:
    """Rule 5: the controller and its closed loop hold no I/O (no io import, no file or process call)."""
    problems = [
        f"{imp.where()}: {imp.source} imports {imp.target} (no I/O in {', '.join(NO_IO)})"
        for imp in found
        if imp.source.startswith(NO_IO) and imp.target.startswith("imupipe.io")
    ]
    for module, (path, _) in mods.items():
        if not (module in NO_IO or module.startswith(tuple(n + "." for n in NO_IO))):
            continue
        where = _rel(path, root)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import | ast.ImportFrom):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                for name in names:
                    if name.split(".")[0] in IO_MODULES:
                        problems.append(f"{where}:{node.lineno}: {module} imports {name} (no I/O)")
            if not isinstance(node, ast.Call):
                continue
            fn = node.func
            if isinstance(fn, ast.Name) and fn.id == "open":
                problems.append(f"{where}:{node.lineno}: {module} calls open() (no I/O)")
            elif isinstance(fn, ast.Attribute):
                owner = fn.value.id if isinstance(fn.value, ast.Name) else None
                if fn.attr in IO_METHODS or fn.attr in IO_CALLS.get(owner or "", ()):
                    problems.append(f"{where}:{node.lineno}: {module} calls {fn.attr}() (no I/O)")
    return list(dict.fromkeys(problems))


def cycles(found: list[Import]) -> list[list[str]]:
    """Rule 6: the strongly connected components of more than one module (and self-imports), Tarjan's."""
    graph: dict[str, set[str]] = {}
    for imp in found:
        graph.setdefault(imp.source, set()).add(imp.target)
        graph.setdefault(imp.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph[v]:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _cycle_report(found: list[Import], comp: list[str]) -> str:
    members = set(comp)
    edges = [
        f"{i.source} -> {i.target} ({i.where()})"
        for i in found
        if i.source in members and i.target in members
    ]
    return "cycle: " + "; ".join(sorted(set(edges)))


# ----- the tree -----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tree() -> tuple[dict[str, tuple[Path, bool]], list[Import]]:
    mods = modules(PACKAGES)
    return mods, list(imports(mods))


def test_every_import_goes_down_the_layer_map(tree) -> None:
    mods, found = tree
    problems = layer_problems(found, mods)
    assert not problems, "\n".join(problems)


def test_control_and_simulation_hold_no_io(tree) -> None:
    mods, found = tree
    problems = io_problems(found, mods)
    assert not problems, "\n".join(problems)


def test_no_import_cycle(tree) -> None:
    _, found = tree
    found_cycles = cycles(found)
    assert not found_cycles, "\n".join(_cycle_report(found, c) for c in found_cycles)


def test_the_doc_states_the_same_map() -> None:
    """docs/architecture.md's "Layer map" lists LAYERS in order: one numbered line per layer, its packages first in
    backticks (without the ``imupipe.`` prefix; the CLI as ``cli``), every existing base module on line 0."""
    doc = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    section = doc.split("## Layer map", 1)[1].split("\n## ", 1)[0]
    lines = [m.group(1) for m in re.finditer(r"^(\d+)\. ", section, re.M)]
    assert lines == [str(i) for i in range(len(LAYERS))], f"numbered layers {lines}"
    for rank, names in enumerate(LAYERS):
        line = re.search(rf"^{rank}\. (.*)$", section, re.M).group(1)  # type: ignore[union-attr]
        head = line.split(" — ")[0]
        written = re.findall(r"`([\w.]+)`", head)
        if rank == 0:
            present = [n for n in names[1:] if (ROOT / (n.replace(".", "/") + ".py")).exists()]
            want = [n.removeprefix("imupipe.") for n in present]
            assert set(want) <= set(written), f"layer 0 names {written}, expected at least {want}"
        else:
            want = ["cli" if n == "imupipe_cli" else n.removeprefix("imupipe.") for n in names]
            assert written == want, f"layer {rank}: the doc names {written}, LAYERS {want}"


# ----- the checker itself, on small made-up trees ---------------------------------------------------------------
def _made_up(tmp_path: Path, files: Mapping[str, str]) -> tuple[dict[str, tuple[Path, bool]], list[Import]]:
    for rel, text in files.items():
        path = tmp_path / "imupipe" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    mods = modules({"imupipe": tmp_path / "imupipe"})
    return mods, list(imports(mods))


def test_the_checker_sees_an_upward_import_anywhere_in_a_module(tmp_path: Path) -> None:
    mods, found = _made_up(
        tmp_path,
        {
            "__init__.py": "",
            "io/__init__.py": "",
            "io/a.py": "def f():\n    from imupipe.kinematics.b import g\n",  # function level, upward
            "kinematics/__init__.py": "",
            "kinematics/b.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..control import c\n",
            "control/__init__.py": "",
            "control/c.py": "from imupipe.io import a\n",  # downward: fine
        },
    )
    problems = layer_problems(found, mods)
    assert len(problems) == 2, problems
    assert "io/a.py:2: imupipe.io.a imports imupipe.kinematics.b" in problems[0]
    assert "kinematics/b.py:3: imupipe.kinematics.b imports imupipe.control.c" in problems[1]


def test_the_checker_sees_peers_a_stage_importing_a_stage_and_an_unplaced_package(tmp_path: Path) -> None:
    mods, found = _made_up(
        tmp_path,
        {
            "__init__.py": "",
            "viz/__init__.py": "from imupipe.report.t import x\n",
            "report/__init__.py": "",
            "report/t.py": "x = 1\n",
            "pipeline/__init__.py": "",
            "pipeline/_05_vhc.py": "from imupipe.pipeline._04_motion import helper\n",
            "pipeline/_04_motion.py": "def helper():\n    pass\n",
            "newthing/__init__.py": "",
        },
    )
    (tmp_path / "imupipe_cli").mkdir()
    (tmp_path / "imupipe_cli" / "commands.py").write_text(
        "def f():\n    from imupipe.pipeline import _04_motion\n    from imupipe.report.t import x\n"
    )
    mods = modules({"imupipe": tmp_path / "imupipe", "imupipe_cli": tmp_path / "imupipe_cli"})
    found = list(imports(mods))
    problems = layer_problems(found, mods)
    assert any("commands.py:3: the CLI imports imupipe.report.t" in p for p in problems)
    assert any("imupipe.viz imports imupipe.report.t" in p for p in problems)
    assert any(
        "stage imupipe.pipeline._05_vhc imports stage imupipe.pipeline._04_motion" in p for p in problems
    )
    assert any(p.startswith("imupipe.newthing: in no layer") for p in problems)
    assert len(problems) == 4, problems


def test_the_checker_finds_cycles_through_relative_type_only_and_function_imports(tmp_path: Path) -> None:
    mods, found = _made_up(
        tmp_path,
        {
            "__init__.py": "",
            "vhc/__init__.py": "",
            "vhc/a.py": "from .b import f\n",
            "vhc/b.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from imupipe.vhc.a import A\n",
            "fusion/__init__.py": "",
            "fusion/x.py": "from imupipe.fusion import y\n",  # a submodule: x -> y
            "fusion/y.py": "def g():\n    from imupipe.fusion.x import h\n",
            "io/__init__.py": "from imupipe.io.z import z\n",
            "io/z.py": "z = 1\n",  # the package imports z, z imports nothing: no cycle
        },
    )
    assert cycles(found) == [["imupipe.fusion.x", "imupipe.fusion.y"], ["imupipe.vhc.a", "imupipe.vhc.b"]]


def test_the_checker_sees_io_in_control(tmp_path: Path) -> None:
    mods, found = _made_up(
        tmp_path,
        {
            "__init__.py": "",
            "io/__init__.py": "",
            "io/atomic.py": "def write_json(p, o):\n    pass\n",
            "control/__init__.py": "",
            "control/spec.py": "from imupipe.io.atomic import write_json\n",
            "control/codegen.py": "import subprocess\ndef f(p):\n    p.write_text('x')\n    subprocess.run(['cc'])\n",
            "simulation/__init__.py": "import json\ndef f(p, d):\n    with open(p, 'w') as fh:\n        json.dump(d, fh)\n",
            "simulation/law.py": "from dataclasses import replace\ndef f(x, r):\n    return replace(x), r.run()\n",
            "dynamics/__init__.py": "",
            "dynamics/urdf.py": "def f(p):\n    p.write_text('x')\n",  # not a rule for dynamics
        },
    )
    problems = io_problems(found, mods, tmp_path)
    assert len(problems) == 6, problems
    assert any("control/spec.py:1: imupipe.control.spec imports imupipe.io.atomic" in p for p in problems)
    assert sum("control/codegen.py" in p for p in problems) == 3  # import subprocess, write_text(), run()
    assert sum("simulation/__init__.py" in p for p in problems) == 2  # open(), json.dump()
    assert not any("law.py" in p or "urdf.py" in p for p in problems)  # dataclasses.replace, a method run()
