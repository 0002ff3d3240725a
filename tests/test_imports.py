"""The import contract: four layers, arrows only downwards, no circle but formula/printer.

The graph is read from the source with ``ast`` (every ``import`` of every
module of the four packages, those inside functions and under
``TYPE_CHECKING`` too), so an import hidden in a function cannot hide a circle.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Lowest first: a package may import only the ones before it.
LAYERS = ("planners", "autotamp_envs", "agents", "autotamp")
#: The one circle allowed: a formula prints itself with the printer, which walks formulas.
ALLOWED_CIRCLES = [{"planners.stl.formula", "planners.stl.printer"}]

Graph = dict[str, dict[str, int]]


def modules() -> dict[str, Path]:
    """Dotted name -> file of every module of the four packages."""
    out = {}
    for package in LAYERS:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _known(name: str, known: dict[str, Path]) -> str | None:
    """The module of ours that an imported name lives in (``a.b.C`` -> ``a.b``)."""
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module: str, path: Path, known: dict[str, Path]) -> dict[str, int]:
    """Our modules that ``module`` imports, each with the line of its first import."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: dict[str, int] = {}
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            # ``from a import b``: the module a.b where b is one, else a itself.
            names = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
            ]
        else:
            continue
        for name in names:
            target = _known(name, known)
            if target is not None and target != module:
                found.setdefault(target, node.lineno)
    return found


def import_graph() -> Graph:
    known = modules()
    return {m: imports_of(m, p, known) for m, p in known.items()}


def circles(graph: Graph) -> list[set[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(component)

    for v in graph:
        if v not in index:
            visit(v)
    return found


def _describe(component: set[str], graph: Graph) -> str:
    arrows = [
        f"{a} -> {b} (line {graph[a][b]})"
        for a in sorted(component)
        for b in graph[a]
        if b in component
    ]
    return "; ".join(arrows)


def test_the_graph_sees_imports_inside_functions() -> None:
    # pair.py imports the registry's plugin loader at the top, cli.py the eval command
    # inside a function: both must be arrows of the graph.
    graph = import_graph()
    assert "autotamp_envs.registry" in graph["autotamp.eval.pair"]
    assert "autotamp.eval.command" in graph["autotamp.cli"]


def test_no_import_circle_but_formula_and_printer() -> None:
    graph = import_graph()
    found = circles(graph)
    unexpected = [c for c in found if c not in ALLOWED_CIRCLES]
    assert not unexpected, "import circles: " + " | ".join(_describe(c, graph) for c in unexpected)


def test_the_circle_checker_finds_a_circle() -> None:
    graph = {"a": {"b": 1}, "b": {"c": 2}, "c": {"a": 3}, "d": {"a": 4}}
    assert circles(graph) == [{"a", "b", "c"}]
    assert circles({"a": {"b": 1}, "b": {}}) == []


@pytest.mark.parametrize("lower", LAYERS[:-1])
def test_no_arrow_back_up(lower: str) -> None:
    rank = {name: k for k, name in enumerate(LAYERS)}
    graph = import_graph()
    upward = [
        f"{m} -> {t} (line {line})"
        for m, targets in graph.items()
        if m.split(".")[0] == lower
        for t, line in targets.items()
        if rank[t.split(".")[0]] > rank[lower]
    ]
    assert not upward, f"{lower} imports a package above it: " + "; ".join(upward)


def test_importing_the_environments_loads_no_casadi() -> None:
    # The planner is imported on first use; a script that only steps an env never pays for it.
    code = "import sys, autotamp_envs, autotamp; print('casadi' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert out.stdout.strip() == "False"


def test_the_architecture_page_names_real_modules() -> None:
    # Its table of where each concept lives is what a newcomer navigates by.
    page = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    table = page.split("## Where each concept lives", 1)[1].split("\n## ", 1)[0]
    paths = [p for p in re.findall(r"`([\w/.<>]+(?:\.py|/))`", table) if "<" not in p]
    assert len(paths) > 30
    missing = [p for p in paths if not (ROOT / p).exists()]
    assert not missing, f"docs/architecture.md names what does not exist: {missing}"
    for package in LAYERS:
        assert f"\n {package}/" in page, f"the layer picture lacks {package}/"
