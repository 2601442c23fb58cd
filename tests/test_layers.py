"""The layers of ARCHITECTURE.md: every import in taptraj (and viz) points down, never up or sideways.

Each module's imports are read from its source (module level and inside functions alike), so a
new import that runs up a layer, or between two independent packages of one layer, fails here
with the file, line and the two layers named. The table below is the one ARCHITECTURE.md draws.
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
    ("taptraj.geometry", "taptraj.plotting", "taptraj.units", "taptraj.deadline", "taptraj.cache", "taptraj.roots",
     "taptraj.integrate"),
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


def imports(source: str, module: str, is_package: bool, known: set[str]) -> list[tuple[int, str]]:
    """(line, imported taptraj module) for every import in ``source`` (of ``module``)."""
    package = module if is_package else module.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(source)):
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
                out.append((node.lineno, sub if sub in known else target))
    return out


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


def test_every_module_has_a_layer():
    missing = sorted(m for m in known_modules() if m != "taptraj" and layer_of(m) is None)
    assert not missing, f"modules outside every layer (add them to LAYERS and ARCHITECTURE.md): {missing}"


def test_imports_only_point_down():
    bad = all_violations()
    assert not bad, "imports against the layers of ARCHITECTURE.md:\n" + "\n".join(bad)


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
