"""The import rules, read from the syntax trees (nothing of the project is imported).

Every import counts: module level, inside functions, and ``"module:function"`` strings that name a
project module (they are imports an import tool cannot see). The rules are the ones the physics
contract rests on: the simulator knows nothing of Gymnasium or of the agents, the simulator package
never reaches up into the env layer, no two modules or subpackages of ``mdep_env`` import each other
(directly or around a loop), and ``mdep_env.core`` imports nothing of the project (docs/architecture.md).
A package's ``__init__`` run implicitly by importing one of its modules is not counted as an edge.
"""

from __future__ import annotations

import ast
import graphlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_STRING_IMPORT = re.compile(r"((?:mdep_env|agents)(?:\.\w+)+):\w+")


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported(tree: ast.AST, module: str) -> set[str]:
    """Every module name the tree imports, relative imports resolved against ``module``."""
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".")[: -node.level]
                base = ".".join([*anchor, base] if base else anchor)
            out.add(base)
            out.update(f"{base}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            match = _STRING_IMPORT.fullmatch(node.value)
            if match:
                out.add(match.group(1))
    return out


def import_graph() -> dict[str, set[str]]:
    """Project module -> the names it imports (top-level, in-function and string imports)."""
    graph = {}
    for package in ("mdep_env", "agents"):
        for path in sorted((ROOT / package).rglob("*.py")):
            module = _module_name(path)
            graph[module] = _imported(ast.parse(path.read_text(encoding="utf-8")), module)
    return graph


def _violations(graph: dict[str, set[str]], source: str, target: str) -> list[tuple[str, str]]:
    def within(name: str, prefix: str) -> bool:
        return name == prefix or name.startswith(prefix + ".")

    return sorted((m, d) for m, names in graph.items() if within(m, source) for d in names if within(d, target))


RULES = [
    ("mdep_env", "agents"),
    ("mdep_env.physics", "gymnasium"),
    ("mdep_env.physics", "mdep_env.envs"),
    ("mdep_env.physics", "mdep_env.studies"),
    ("mdep_env.optics", "gymnasium"),
    ("mdep_env.optics", "mdep_env.envs"),
]


@pytest.mark.parametrize(("source", "target"), RULES, ids=[f"{s}-not-{t}" for s, t in RULES])
def test_lower_layer_does_not_import_upper(source: str, target: str) -> None:
    assert _violations(import_graph(), source, target) == []


def test_graph_sees_function_level_and_string_imports() -> None:
    tree = ast.parse(
        "def f():\n    from mdep_env.envs import mdep\n"
        "LOADER = 'mdep_env.envs.config:validate_env_section'\n"
    )
    names = _imported(tree, "mdep_env.physics.x")
    assert {"mdep_env.envs", "mdep_env.envs.mdep", "mdep_env.envs.config"} <= names
    assert _violations({"mdep_env.physics.x": names}, "mdep_env.physics", "mdep_env.envs")


def _module_edges(graph: dict[str, set[str]], prefix: str) -> dict[str, set[str]]:
    """Module of ``prefix`` -> the modules of ``prefix`` it imports (a name resolved to its longest module prefix)."""
    modules = {m for m in graph if m == prefix or m.startswith(prefix + ".")}

    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    return {m: {r for d in graph[m] if (r := resolve(d)) is not None and r != m} for m in modules}


def _subpackage(module: str) -> str:
    """``mdep_env.physics.kernel`` -> ``mdep_env.physics``; a top-level module (``mdep_env.cli``) is its own node."""
    return ".".join(module.split(".")[:2])


def _cycle(edges: dict[str, set[str]]) -> list[str]:
    """One import cycle of ``edges`` (``[a, b, ..., a]``), or ``[]``."""
    try:
        graphlib.TopologicalSorter(edges).prepare()
    except graphlib.CycleError as exc:
        return list(exc.args[1])
    return []


def test_no_import_cycle_between_modules_of_mdep_env() -> None:
    assert _cycle(_module_edges(import_graph(), "mdep_env")) == []


def test_no_import_cycle_between_subpackages_of_mdep_env() -> None:
    packages: dict[str, set[str]] = {}
    for module, imported in _module_edges(import_graph(), "mdep_env").items():
        packages.setdefault(_subpackage(module), set()).update(_subpackage(d) for d in imported)
    assert _cycle({p: deps - {p} for p, deps in packages.items()}) == []


def test_core_imports_nothing_of_the_project() -> None:
    graph = import_graph()
    assert "mdep_env.core.constants" in graph and "mdep_env.core.mirrors" in graph
    assert _violations(graph, "mdep_env.core", "mdep_env") == _violations(graph, "mdep_env.core", "mdep_env.core")
    assert _violations(graph, "mdep_env.core", "agents") == []


def test_cycle_finder_sees_a_loop_through_a_string_and_a_function_level_import() -> None:
    graph = {
        "mdep_env.a": _imported(ast.parse("LOADER = 'mdep_env.b.c:f'\n"), "mdep_env.a"),
        "mdep_env.b.c": _imported(ast.parse("def f():\n    from mdep_env.a import g\n"), "mdep_env.b.c"),
    }
    assert set(_cycle(_module_edges(graph, "mdep_env"))) == {"mdep_env.a", "mdep_env.b.c"}
    assert _cycle(_module_edges({"mdep_env.a": set(), "mdep_env.b.c": {"mdep_env.a.g"}}, "mdep_env")) == []
