"""The package's layout rules, checked on its own imports (parsed with ``ast``, not run).

A *unit* is a top-level module (``kinelab/speed.py``) or a subpackage (``kinelab/io/``);
``kinelab/__init__.py`` is the unit ``kinelab``. Two rules (issue 9):

1. no import cycle between units (every import counts: module level, inside functions,
   under ``TYPE_CHECKING``), so each unit can be read, tested and replaced from the units
   it imports alone;
2. no ``_underscore`` name imported from another unit: what crosses a unit boundary is
   public and documented. Package-internal helper modules, the top-level ``kinelab._*``
   modules (``_atomic``, ``_params``, ``_checks``, ``_version``), may be imported anywhere
   (their public names; dunders such as ``__version__`` are public).
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "kinelab"


def _modules(root: Path) -> dict[str, Path]:
    """Dotted module name → file, for every ``.py`` file of the package at ``root``."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _unit(module: str, root: str) -> str:
    """``kinelab.io.c3d.reader`` → ``kinelab.io``; ``kinelab`` → ``kinelab``."""
    parts = module.split(".")
    return root if len(parts) == 1 else ".".join(parts[:2])


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _shared_private_module(module: str, root: str) -> bool:
    """A top-level ``kinelab._x`` helper module (usable by every unit)."""
    parts = module.split(".")
    return len(parts) == 2 and parts[0] == root and _is_private(parts[1])


def imports(root: Path) -> list[tuple[str, str, str | None, int]]:
    """Every import of a package module by another: (importer, module, name or None, line).

    ``from P import N`` where ``P.N`` is a module is recorded as an import of ``P.N``
    (name None); otherwise as name ``N`` of ``P``. Relative imports are resolved.
    """
    mods = _modules(root)
    pkg = root.name
    found = []
    for importer, path in mods.items():
        is_package = path.name == "__init__.py"
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name == pkg or alias.name.startswith(pkg + "."):
                        found.append((importer, alias.name, None, node.lineno))
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    here = importer.split(".") if is_package else importer.split(".")[:-1]
                    here = here[: len(here) - (node.level - 1)]
                    base = ".".join([*here, base] if base else here)
                if not (base == pkg or base.startswith(pkg + ".")):
                    continue
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    if sub in mods:
                        found.append((importer, sub, None, node.lineno))
                    else:
                        found.append((importer, base, alias.name, node.lineno))
    return found


def private_imports(root: Path) -> list[str]:
    """Imports of an ``_underscore`` name (or module) of another unit, one line each."""
    pkg = root.name
    problems = []
    for importer, module, name, line in imports(root):
        if _unit(importer, pkg) == _unit(module, pkg):
            continue
        where = f"{importer} (line {line})"
        parts = module.split(".")
        shared = _shared_private_module(".".join(parts[:2]), pkg)
        hidden = [p for p in parts[1:] if _is_private(p)]
        if hidden and not (shared and len(parts) == 2):
            problems.append(f"{where} imports the private module {module}")
        if name is not None and _is_private(name):
            problems.append(f"{where} imports the private name {name} from {module}")
    return problems


def unit_graph(root: Path) -> dict[str, set[str]]:
    """Unit → the other units it imports."""
    pkg = root.name
    graph: dict[str, set[str]] = {_unit(m, pkg): set() for m in _modules(root)}
    for importer, module, _name, _line in imports(root):
        a, b = _unit(importer, pkg), _unit(module, pkg)
        if a != b:
            graph[a].add(b)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one unit (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def _path_in(graph: dict[str, set[str]], component: list[str]) -> str:
    """One import path around a cycle, for the failure message."""
    start = component[0]
    members = set(component)
    seen = {start: [start]}
    todo = [start]
    while todo:
        v = todo.pop(0)
        for w in sorted(graph[v] & members):
            if w == start:
                return " -> ".join([*seen[v], start])
            if w not in seen:
                seen[w] = [*seen[v], w]
                todo.append(w)
    return " <-> ".join(component)  # pragma: no cover


# --------------------------------------------------------------------------------------
# The package itself
# --------------------------------------------------------------------------------------


def test_no_import_cycle_between_units():
    graph = unit_graph(PACKAGE)
    found = [f"{', '.join(c)}: e.g. {_path_in(graph, c)}" for c in cycles(graph)]
    assert not found, "import cycles between units:\n" + "\n".join(found)


def test_no_private_name_crosses_a_unit_boundary():
    problems = private_imports(PACKAGE)
    assert not problems, "\n".join(problems)


def test_the_units_are_the_target_layout():
    units = set(unit_graph(PACKAGE))
    for expected in ("kinelab.model", "kinelab.io", "kinelab.joint_centres", "kinelab.speed",
                     "kinelab.extrema", "kinelab.bells", "kinelab.pruning", "kinelab.pipeline",
                     "kinelab.chunked", "kinelab.outputs", "kinelab.batch", "kinelab.viz",
                     "kinelab.synthetic", "kinelab.evaluation", "kinelab.cli",
                     "kinelab.settings"):  # fmt: skip
        assert expected in units
    # the library never imports its command line
    graph = unit_graph(PACKAGE)
    assert not [u for u, deps in graph.items() if "kinelab.cli" in deps]
    # the settings and the data model are the bottom layers
    assert graph["kinelab.settings"] == set()
    assert graph["kinelab.model"] <= {"kinelab.errors"}


# --------------------------------------------------------------------------------------
# The checker, on a tiny synthetic package (so that the tests above can fail)
# --------------------------------------------------------------------------------------


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "pkg"
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")
    return root


@pytest.fixture
def toy(tmp_path):
    return _package(
        tmp_path,
        {
            "__init__.py": "from pkg.a import f\n",
            "_shared.py": "def helper(): ...\ndef _hidden(): ...\n",
            "a.py": "from pkg._shared import helper\ndef f(): ...\n",
            "b.py": "import os\nfrom pkg.sub import thing\n",
            "sub/__init__.py": "from .inner import thing\n",
            "sub/inner.py": "from pkg.sub import _private_ok\n\ndef thing():\n"
            "    from pkg import b  # a lazy import still makes the cycle\n",
            "sub/_private_ok.py": "",
        },
    )


def test_checker_finds_a_cycle_through_a_lazy_import_and_relative_imports(toy):
    graph = unit_graph(toy)
    assert graph["pkg.sub"] == {"pkg.b"} and graph["pkg.b"] == {"pkg.sub"}
    assert cycles(graph) == [["pkg.b", "pkg.sub"]]
    assert _path_in(graph, ["pkg.b", "pkg.sub"]) == "pkg.b -> pkg.sub -> pkg.b"
    assert graph["pkg.a"] == {"pkg._shared"}  # a helper module is a unit like any other


def test_checker_accepts_private_names_inside_a_unit_and_shared_helper_modules(toy):
    assert private_imports(toy) == []


def test_checker_finds_private_names_and_modules_of_another_unit(tmp_path):
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "_shared.py": "def _hidden(): ...\n",
            "a.py": "def _f(): ...\n",
            "b.py": "from pkg.a import _f\nfrom pkg._shared import _hidden\n"
            "from pkg.sub import _inner\nimport pkg.sub._inner\nfrom pkg import __version__\n",
            "sub/__init__.py": "",
            "sub/_inner.py": "",
        },
    )
    assert private_imports(root) == [
        "pkg.b (line 1) imports the private name _f from pkg.a",
        "pkg.b (line 2) imports the private name _hidden from pkg._shared",
        "pkg.b (line 3) imports the private module pkg.sub._inner",
        "pkg.b (line 4) imports the private module pkg.sub._inner",
    ]
    assert cycles(unit_graph(root)) == []
