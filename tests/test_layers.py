"""The import rules, read from the syntax trees (nothing of the project is imported).

Every import counts: module level, inside functions, ``"module:function"`` strings and dotted strings
that name a project module or a name in one (``"mdep_env.optics.design"`` handed to ``importlib``,
``"agents.wrappers.DelayAwareObservation"``): they are imports an import tool cannot see. The
``env_wrapper`` classes the configs name (configs/**/*.yaml, agents/policies/*/config.yaml) count as
imports of :mod:`agents.train_config`, the one module that imports them. The rules are the ones the physics
contract rests on: the simulator knows nothing of Gymnasium or of the agents, the simulator package
never reaches up into the env layer, no two modules or subpackages of ``mdep_env`` or of ``agents``
import each other (directly or around a loop), ``agents`` imports down its layers only
(:data:`AGENT_LAYERS`), and ``mdep_env.core`` imports nothing of the project (docs/architecture.md).
A package's ``__init__`` run implicitly by importing one of its modules is not counted as an edge.
"""

from __future__ import annotations

import ast
import functools
import graphlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_STRING_IMPORT = re.compile(r"((?:mdep_env|agents)(?:\.\w+)+)(?::\w+)?")
# the YAML files whose env_wrapper names agents.train_config imports (a commented line is not read)
CONFIG_GLOBS = ("configs/**/*.yaml", "agents/policies/*/config.yaml")
_CONFIG_NAME = re.compile(r"^[^#\n]*?\b((?:mdep_env|agents)(?:\.\w+)+)", re.MULTILINE)
CONFIG_LOADER = "agents.train_config"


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


def _config_names() -> set[str]:
    """The project names the YAML configs hand to :data:`CONFIG_LOADER` (wrapper classes)."""
    names: set[str] = set()
    for pattern in CONFIG_GLOBS:
        for path in ROOT.glob(pattern):
            names.update(_CONFIG_NAME.findall(path.read_text(encoding="utf-8")))
    return names


@functools.cache  # read once per session: the tests only read it
def import_graph() -> dict[str, set[str]]:
    """Project module -> the names it imports (top-level, in-function, string and config imports)."""
    graph = {}
    for package in ("mdep_env", "agents"):
        for path in sorted((ROOT / package).rglob("*.py")):
            module = _module_name(path)
            graph[module] = _imported(ast.parse(path.read_text(encoding="utf-8")), module)
    graph[CONFIG_LOADER] |= _config_names()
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


# ---------------------------------------------------------------- agents

AGENT_LAYERS: tuple[tuple[str, ...], ...] = (
    # 0: plain parts: caches, literals, statistics, the algorithm table and the one algorithm of the
    # project (PPO-Lagrangian, which the table loads by name), artifacts (checksums, model zips), the
    # delay-aware buffer, the SB3 vector envs
    ("agents.cache", "agents.literals", "agents.stats", "agents.algorithms", "agents.ppo_lagrangian",
     "agents.artifacts", "agents.delay_aware", "agents.vec_env"),
    # 1: controllers and policies: the ground view and the one runner (controllers.ground), every
    # controller, the learned-policy loader, the env-side policy interface and the wrappers
    ("agents", "agents.controllers", "agents.common", "agents.baselines", "agents.wrappers", "agents.policy"),
    # 2: learning: the training config, the trainer and its parts, distillation, warm starts
    ("agents.train_config", "agents.callbacks", "agents.run_folder", "agents.train", "agents.distill",
     "agents.warm_start"),
    # 3: evaluation: the benchmark, the evaluation command, selection, the main job
    ("agents.evaluate", "agents.benchmark", "agents.benchmark_figures", "agents.selection", "agents.main_job"),
    # 4: scale: the Ray Tune sweep
    ("agents.sweep",),
)
"""The layers of ``agents``, lowest first: a module imports from its own layer or lower ones only."""

# Two known loops, in files another helper edits this session (issue 27 lists them as still open):
# - controllers/tuning.py's main() imports the controllers it tunes, which import tuning's seeds and cache.
#   The fix: main() to agents/controllers/__main__.py (the command line beside the package).
# - agents.algorithms loads the PPOLagrangian class by name ("agents.ppo_lagrangian"); that module imports
#   warm_start.imitation_coef, and warm_start reaches the run-folder loader (agents.policy ->
#   controllers.learned -> agents.algorithms) and train_config. The fix: the warm start's plain settings
#   (WarmStart, warm_start_settings, imitation_coef) in a module that imports no loader, so the algorithm
#   depends on the settings and warm_start (which loads the student) on the algorithm, not both ways.
ALLOWED_AGENT_EDGES = {
    ("agents.controllers.tuning", "agents.controllers.constant"),
    ("agents.controllers.tuning", "agents.controllers.thermostat"),
    ("agents.ppo_lagrangian", "agents.warm_start"),
}


def _agent_layer(module: str) -> int:
    """The layer of an agents module: of its longest listed prefix (``agents`` alone is the package's __init__)."""
    best, rank = -1, -1
    for i, layer in enumerate(AGENT_LAYERS):
        for prefix in layer:
            if (module == prefix or (prefix != "agents" and module.startswith(prefix + "."))) and len(prefix) > best:
                best, rank = len(prefix), i
    assert rank >= 0, f"{module} is in no layer of AGENT_LAYERS: place it"
    return rank


def _agent_edges() -> dict[str, set[str]]:
    edges = _module_edges(import_graph(), "agents")
    return {m: {d for d in ds if (m, d) not in ALLOWED_AGENT_EDGES} for m, ds in edges.items()}


def test_no_import_cycle_between_modules_of_agents() -> None:
    assert _cycle(_agent_edges()) == []


def test_no_import_cycle_between_subpackages_of_agents() -> None:
    packages: dict[str, set[str]] = {}
    for module, imported in _agent_edges().items():
        packages.setdefault(_subpackage(module), set()).update(_subpackage(d) for d in imported)
    assert _cycle({p: deps - {p} for p, deps in packages.items()}) == []


def test_agents_import_down_their_layers() -> None:
    up = sorted(
        (m, d, _agent_layer(m), _agent_layer(d))
        for m, ds in _agent_edges().items()
        for d in ds
        if _agent_layer(d) > _agent_layer(m)
    )
    assert up == []


def test_allowed_agent_edges_still_exist() -> None:
    # an allowance whose import is gone must leave the list (it would hide a new cycle)
    edges = _module_edges(import_graph(), "agents")
    assert {(m, d) for m, d in ALLOWED_AGENT_EDGES if d in edges.get(m, set())} == ALLOWED_AGENT_EDGES


def test_graph_sees_dotted_strings_and_config_wrappers() -> None:
    tree = ast.parse("DELEGATES = {'x': ('mdep_env.optics.design', 'help')}\nW = 'agents.wrappers.Thing'\n")
    names = _imported(tree, "mdep_env.cli")
    assert {"mdep_env.optics.design", "agents.wrappers.Thing"} <= names
    assert "agents.wrappers.ResidualFeedbackWrapper" in import_graph()[CONFIG_LOADER]


OLD_PATHS = ("mdep_env.physics.constants", "mdep_env.physics.mirrors")
"""Re-exports of mdep_env.core kept one release for code outside the project (docs/architecture.md)."""


def test_the_project_imports_core_not_the_old_paths() -> None:
    graph = import_graph()
    users = {m for m, names in graph.items() if m not in OLD_PATHS for d in names if d.startswith(OLD_PATHS)}
    assert users == set()
