"""The import rules that already hold, read from the syntax trees (nothing of the project is imported).

Every import counts: module level, inside functions, and ``"module:function"`` strings that name a
project module (they are imports an import tool cannot see). The rules are the ones the physics
contract rests on: the simulator knows nothing of Gymnasium or of the agents, and the simulator
package never reaches up into the env layer.
"""

from __future__ import annotations

import ast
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
