"""No function over ~120 lines (docstring included) in mdep_env/ or agents/ (issue 27): one a reader can hold.

Read from the syntax trees; nothing is imported. A function that must stay long is listed in
:data:`ALLOWED` with the reason, and leaves the list when it is split.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 120

ALLOWED = {
    # the right-hand side is the kernel's hottest function: split into calls it ran 7-15 % slower
    # (bundles crossing a call; docs/architecture.md, "The compiled kernel")
    "mdep_env/physics/kernel/rhs.py": {"evaluate"},
}


def long_functions(max_lines: int = MAX_LINES) -> list[tuple[str, str, int]]:
    """(file, function, lines) of every function longer than ``max_lines``, allowed ones aside."""
    out = []
    for package in ("mdep_env", "agents"):
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    n = node.end_lineno - node.lineno + 1
                    if n > max_lines and node.name not in ALLOWED.get(rel, ()):
                        out.append((rel, node.name, n))
    return out


def test_no_function_over_the_limit() -> None:
    assert long_functions() == []


def test_the_allowed_ones_are_still_long() -> None:
    # an allowance whose function was split (or renamed) must leave the list
    found = set()
    for rel, names in ALLOWED.items():
        tree = ast.parse((ROOT / rel).read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and node.name in names and node.end_lineno - node.lineno + 1 > MAX_LINES:
                found.add((rel, node.name))
    assert found == {(rel, name) for rel, names in ALLOWED.items() for name in names}


def test_the_count_sees_a_long_function() -> None:
    assert any(rel == "agents/train.py" and name == "train" for rel, name, _ in long_functions(max_lines=20))
