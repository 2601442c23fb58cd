"""The layers of ARCHITECTURE.md: every import in taptraj (and viz) points down, never up or sideways.

Each module's imports are read from its source (module level and inside functions alike), so a
new import that runs up a layer, or between two independent packages of one layer, fails here
with the file, line and the two layers named. The table below is the one ARCHITECTURE.md draws.
``from taptraj import solve`` counts as an import of the module the root exports it from, and no
two modules may import each other (directly or round a loop) when they are imported.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: top to bottom; the packages and modules of one row are independent of each other
LAYERS: list[tuple[str, ...]] = [
    ("taptraj.__main__",),
    ("taptraj.cli",),
    ("taptraj.viz",),
    ("taptraj.adaptation",),
    ("taptraj.experiments", "taptraj.diagnosis"),
    ("taptraj.solving",),
    ("taptraj.planners",),
    ("taptraj.nlp", "taptraj.verify"),
    ("taptraj.recording",),
    ("taptraj.plan",),
    ("taptraj.problem",),
    ("taptraj.config",),
    ("taptraj.inverse",),
    ("taptraj.model",),
    ("taptraj.integrate",),
    ("taptraj.geometry", "taptraj.plotting", "taptraj.units", "taptraj.deadline", "taptraj.cache", "taptraj.roots"),
    ("taptraj.errors",),
]


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[0] == "viz":  # installed as taptraj.viz
        parts = ["taptraj", *parts]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def source_files() -> list[Path]:
    return sorted([*(ROOT / "taptraj").rglob("*.py"), *(ROOT / "viz").rglob("*.py")])


def known_modules() -> set[str]:
    return {module_name(p) for p in source_files()}


def root_exports() -> dict[str, str]:
    """The names ``taptraj/__init__.py`` exports lazily (``from taptraj import solve``) and the module
    each comes from (its ``_EXPORTS`` table): such an import is an import of that module."""
    tree = ast.parse((ROOT / "taptraj" / "__init__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "_EXPORTS" for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError("taptraj/__init__.py has no _EXPORTS table")


def imports(source: str, module: str, is_package: bool, known: set[str], top_level: bool = False
            ) -> list[tuple[int, str]]:
    """(line, imported taptraj module) for every import in ``source`` (of ``module``); with
    ``top_level`` only those run when the module is imported (not those inside functions)."""
    package = module if is_package else module.rpartition(".")[0]
    exports = root_exports()
    tree = ast.parse(source)
    out = []
    for node in (_run_on_import(tree) if top_level else ast.walk(tree)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "taptraj"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "taptraj":
                continue
            for a in node.names:  # ``from taptraj import deadline`` imports the module taptraj.deadline
                sub = f"{target}.{a.name}"
                if sub not in known and target == "taptraj" and a.name in exports:
                    sub = exports[a.name]  # ``from taptraj import solve`` imports taptraj.solving
                out.append((node.lineno, sub if sub in known else target))
    return out


def _run_on_import(node: ast.AST):
    """The nodes below ``node`` that run when the module is imported: all but function bodies."""
    for child in ast.iter_child_nodes(node):
        if not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            yield child
            yield from _run_on_import(child)


def layer_of(module: str) -> tuple[int, str] | None:
    """(row, the layer's package) of ``module``; None for the package root ``taptraj`` (its
    ``__init__`` only names the public API, imported lazily)."""
    for i, row in enumerate(LAYERS):
        for name in row:
            if module == name or module.startswith(name + "."):
                return i, name
    return None


def violations(module: str, found: list[tuple[int, str]]) -> list[str]:
    """What is wrong with ``module`` importing ``found``: upward and sideways imports."""
    here = layer_of(module)
    bad = []
    for line, target in found:
        there = layer_of(target)
        if here is None or there is None or there[1] == here[1]:
            continue
        if there[0] < here[0]:
            bad.append(f"{module}:{line} imports {target}: {there[1]} is above {here[1]}")
        elif there[0] == here[0]:
            bad.append(f"{module}:{line} imports {target}: {there[1]} and {here[1]} are independent")
    return bad


def all_violations() -> list[str]:
    known = known_modules()
    bad = []
    for path in source_files():
        module = module_name(path)
        bad += violations(module, imports(path.read_text(), module, path.name == "__init__.py", known))
    return bad


def import_graph() -> dict[str, list[str]]:
    """Each module -> the taptraj modules it imports when it is imported (module level)."""
    known = known_modules()
    graph = {}
    for path in source_files():
        module = module_name(path)
        found = imports(path.read_text(), module, path.name == "__init__.py", known, top_level=True)
        graph[module] = sorted({t for _, t in found if t in known and t != module})
    return graph


def import_cycles(graph: dict[str, list[str]]) -> list[list[str]]:
    """The cycles of ``graph`` (module -> modules it imports) as sorted lists of module names:
    Tarjan's strongly connected components of more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_every_module_has_a_layer():
    missing = sorted(m for m in known_modules() if m != "taptraj" and layer_of(m) is None)
    assert not missing, f"modules outside every layer (add them to LAYERS and ARCHITECTURE.md): {missing}"


def test_imports_only_point_down():
    bad = all_violations()
    assert not bad, "imports against the layers of ARCHITECTURE.md:\n" + "\n".join(bad)


def third_party(source: str, name: str) -> list[int]:
    """Lines of ``source`` that import the package ``name`` (module level or inside functions)."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            lines += [node.lineno for a in node.names if a.name.split(".")[0] == name]
        elif isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").split(".")[0] == name:
            lines.append(node.lineno)
    return lines


def test_only_viz_imports_rerun():
    """Core code takes an optional logger and never imports rerun itself (ARCHITECTURE.md)."""
    bad = [f"{module_name(p)}:{line}" for p in source_files() if not module_name(p).startswith("taptraj.viz")
           for line in third_party(p.read_text(), "rerun")]
    assert not bad, "rerun imported outside viz/: " + ", ".join(bad)


@pytest.mark.parametrize("package", ["taptraj.viz", "taptraj.cli.interrupts"])
def test_imports_nothing_of_taptraj(package):
    """viz/ (the Rerun layer) and the Ctrl-C handler, installed before anything heavy, import
    nothing of taptraj but themselves."""
    known = known_modules()
    bad = []
    for path in source_files():
        module = module_name(path)
        if module == package or module.startswith(package + "."):
            bad += [f"{module}:{line} imports {target}" for line, target in
                    imports(path.read_text(), module, path.name == "__init__.py", known)
                    if not (target == package or target.startswith(package + "."))]
    assert not bad, "\n".join(bad)


def test_third_party_imports_are_found():
    source = "import rerun as rr\ndef f():\n    from rerun.blueprint import Blueprint\nimport numpy\nfrom . import rerun\n"
    assert third_party(source, "rerun") == [1, 3]


def test_no_import_cycles():
    cycles = import_cycles(import_graph())
    assert not cycles, "modules that import each other when imported: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_a_cycle_is_found():
    graph = {"a": ["b"], "b": ["c"], "c": ["a", "d"], "d": [], "e": ["e"]}
    assert import_cycles(graph) == [["a", "b", "c"]]
    assert import_cycles({"a": ["b"], "b": ["c"], "c": []}) == []


def test_a_lazy_root_export_is_its_module():
    """``from taptraj import solve`` in the model is an upward import of taptraj.solving."""
    found = imports("from taptraj import solve, deadline\n", "taptraj.model.sliding", False, known_modules())
    assert [t for _, t in found] == ["taptraj.solving", "taptraj.deadline"]
    assert "taptraj.solving is above taptraj.model" in violations("taptraj.model.sliding", found)[0]


def test_top_level_imports_leave_out_functions():
    source = ("import numpy\nfrom taptraj.model import sliding\ndef f():\n    from taptraj.inverse import cone\n"
              "try:\n    from taptraj.model import shapes\nexcept ImportError:\n    pass\n")
    known = known_modules()
    assert [t for _, t in imports(source, "taptraj.planners.exact", False, known, top_level=True)] == \
        ["taptraj.model.sliding", "taptraj.model.shapes"]
    assert len(imports(source, "taptraj.planners.exact", False, known)) == 3


@pytest.mark.parametrize("module, source, expected", [
    ("taptraj.model.sliding", "from taptraj.planners.base import Planner\n", "taptraj.planners is above taptraj.model"),
    ("taptraj.model.effects", "def f():\n    from taptraj.inverse import sliding\n", "taptraj.inverse is above"),
    ("taptraj.nlp.warmstart", "from taptraj.planners.cones import subgoal_region\n", "is above"),
    ("taptraj.verify", "from taptraj.nlp import shoot\n", "are independent"),
    ("taptraj.model.impact", "from taptraj import config\n", "taptraj.config is above"),
    ("taptraj.inverse.cone", "from ..planners import cspace\n", "taptraj.planners is above"),
])
def test_an_upward_import_is_caught(module, source, expected):
    is_package = False
    found = imports(source, module, is_package, known_modules())
    bad = violations(module, found)
    assert bad and expected in bad[0]


def test_downward_and_internal_imports_pass():
    known = known_modules()
    ok = ("from taptraj.model.sliding import slide\nfrom taptraj.inverse.cone import reachable_cone\n"
          "from taptraj import deadline\nfrom . import cspace\n")
    assert violations("taptraj.planners.exact", imports(ok, "taptraj.planners.exact", False, known)) == []


def test_architecture_lists_every_layer():
    text = (ROOT / "ARCHITECTURE.md").read_text()
    for row in LAYERS:
        for name in row:
            path = name.replace("taptraj.viz", "viz").replace(".", "/")
            assert f"`{path}" in text or f"`{name}`" in text, f"ARCHITECTURE.md does not name {name}"
