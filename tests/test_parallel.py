"""The Ray bootstrap both sweeps share (:mod:`mdep_env.parallel`): loopback by default, one-line refusal without Ray."""

from __future__ import annotations

import ast
import os
import platform
import sys
from pathlib import Path

import pytest

from mdep_env import parallel

ROOT = Path(__file__).resolve().parents[1]


def test_prepare_embedded_binds_loopback_unless_the_user_chose(monkeypatch):
    monkeypatch.delenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", raising=False)
    parallel.prepare_embedded("auto")  # a cluster keeps its own settings
    assert "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER" not in os.environ
    parallel.prepare_embedded(None)
    assert os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] == "0"
    monkeypatch.setenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "1")
    parallel.prepare_embedded(None)
    assert os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] == "1"


def test_start_ray_without_ray_is_a_one_line_refusal(monkeypatch):
    monkeypatch.delenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", raising=False)  # restored after the test
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(parallel.RayUnavailableError, match="Ray is not installed"):
        parallel.start_ray()


def test_node_id_outside_ray_is_the_host(monkeypatch):
    monkeypatch.delitem(sys.modules, "ray", raising=False)
    assert parallel.node_id() == platform.node()


def test_the_bootstrap_imports_nothing_of_the_project():
    tree = ast.parse((ROOT / "mdep_env" / "parallel.py").read_text(encoding="utf-8"))
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert not any(m.startswith(("mdep_env", "agents")) for m in names), names
