"""`mdep sweep` with no --address: Ray starts embedded, on loopback, with nothing set by the user."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ray")

ROOT = Path(__file__).resolve().parents[1]


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_embedded_default_works_out_of_the_box_and_equals_serial(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    grid = str(ROOT / "configs" / "grids" / "tiny.yaml")
    cmd = [sys.executable, "-m", "mdep_env.cli", "sweep", grid, "--no-progress"]
    on_ray = subprocess.run([*cmd, "--num-cpus", "2", "--out", str(tmp_path / "ray")], env=env,
                            capture_output=True, text=True, timeout=600)
    assert on_ray.returncode == 0, on_ray.stderr[-2000:]
    assert "8 launches on Ray nodes at 127.0.0.1 in" in on_ray.stdout  # embedded, bound to loopback
    assert "warning" not in on_ray.stderr
    serial = subprocess.run([*cmd, "--serial", "--out", str(tmp_path / "serial")], env=env,
                            capture_output=True, text=True, timeout=600)
    assert serial.returncode == 0, serial.stderr[-2000:]
    a, b = _rows(tmp_path / "ray" / "results.csv"), _rows(tmp_path / "serial" / "results.csv")
    assert len(a) == len(b) == 8
    physics = ["index", "model.convention", "ground_mirror.cutoff_ratio", "delta_v_over_c", "peak_temperature_K",
               "ledger_relative_residual"]
    assert [[r[k] for k in physics] for r in a] == [[r[k] for k in physics] for r in b]
    assert len({r["node_id"] for r in a}) == 1 and a[0]["node_id"] != b[0]["node_id"]  # a Ray node id, not the host
    assert not any(r["error"] for r in a)
