"""The ``if __name__ == "__main__":`` check of a program that starts worker processes.

With the ``forkserver`` and ``spawn`` start methods every worker re-runs the main
script to find what it needs; a script that creates the vector env at its top
level, outside the guard, then creates it again in each worker, whose own
workers cannot start: the worker dies at start-up. :func:`check_main_guard`
finds that case before any worker starts, by locating the main script's
top-level statement on the call stack and reading the script's syntax tree.
"""

from __future__ import annotations

import ast
import multiprocessing as mp
import sys
from pathlib import Path

__all__ = ["MAIN_GUARD_HINT", "check_main_guard"]

MAIN_GUARD_HINT = (
    'put the code that creates the vector env under `if __name__ == "__main__":` in the main script '
    "(its workers re-run the script with the forkserver and spawn start methods), "
    'or pass start_method="fork"'
)

_MAX_SCRIPT_BYTES = 5_000_000


def _is_main_test(test: ast.expr) -> bool:
    """Whether ``test`` is ``__name__ == "__main__"`` (either side)."""
    if not (isinstance(test, ast.Compare) and len(test.ops) == 1 and isinstance(test.ops[0], ast.Eq)):
        return False
    sides = (test.left, test.comparators[0])
    names = [s for s in sides if isinstance(s, ast.Name) and s.id == "__name__"]
    consts = [s for s in sides if isinstance(s, ast.Constant) and s.value == "__main__"]
    return len(names) == 1 and len(consts) == 1


def _guarded(stmts: list[ast.stmt], lineno: int) -> bool | None:
    """Whether ``lineno`` lies under a main guard among ``stmts`` (None: in none of them)."""
    for stmt in stmts:
        end = getattr(stmt, "end_lineno", None) or stmt.lineno
        if not stmt.lineno <= lineno <= end:
            continue
        if isinstance(stmt, ast.If) and _is_main_test(stmt.test) and any(
            b.lineno <= lineno <= (b.end_lineno or b.lineno) for b in stmt.body
        ):
            return True
        # a guard may sit inside a try, with, if or loop at the top level
        inner: list[ast.stmt] = []
        for name in ("body", "orelse", "finalbody"):
            block = getattr(stmt, name, None)
            if isinstance(block, list) and not isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                inner += block
        for handler in getattr(stmt, "handlers", []):
            inner += handler.body
        return bool(_guarded(inner, lineno))
    return None


def _unguarded_line(path: str, lineno: int) -> bool | None:
    """Whether line ``lineno`` of ``path`` runs outside a main guard (None: unknown)."""
    try:
        p = Path(path)
        if p.stat().st_size > _MAX_SCRIPT_BYTES:
            return None
        tree = ast.parse(p.read_bytes(), filename=path)
    except (OSError, SyntaxError, ValueError):
        return None
    guarded = _guarded(tree.body, lineno)
    return None if guarded is None else not guarded


def check_main_guard(start_method: str, what: str = "MDEPVectorEnv") -> None:
    """Raise RuntimeError if the main script creates ``what`` at its top level outside the main guard.

    Nothing is checked with the ``fork`` start method (workers do not re-run the
    script), in an interactive session or under ``python -c`` (no script file).
    """
    if start_method == "fork":
        return
    in_worker = mp.parent_process() is not None
    frame = sys._getframe(1)
    while frame is not None:
        g = frame.f_globals
        if frame.f_code.co_name == "<module>" and g.get("__name__") in ("__main__", "__mp_main__"):
            break
        frame = frame.f_back
    if frame is None:
        return
    path = frame.f_code.co_filename
    if frame.f_globals.get("__name__") == "__mp_main__" and in_worker:
        raise RuntimeError(f"{what} created while a worker process re-runs the main script {path}; "
                           + MAIN_GUARD_HINT)
    if _unguarded_line(path, frame.f_lineno):
        raise RuntimeError(
            f"{what} is created at the top level of {path} (line {frame.f_lineno}), outside "
            f'`if __name__ == "__main__":`, with start method {start_method!r}: every worker would re-run '
            f"the script and create it again; {MAIN_GUARD_HINT}"
        )
