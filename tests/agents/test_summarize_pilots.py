"""benchmarks/summarize_pilots.py --heldout: a learned group paired per launch against a row of another results file."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TASK = "MDEP-Delayed-v0"


def _results(path: Path, rows: dict, oracle: list[float]) -> Path:
    path.write_text(json.dumps({TASK: {"_meta": {"seeds": [10000, 10003], "oracle_delta_v": oracle}, **rows}}))
    return path


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "benchmarks/summarize_pilots.py"), *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)


def test_a_group_against_a_group_of_another_file(tmp_path):
    oracle = [0.1, 0.1, 0.1, 0.1]
    new = _results(tmp_path / "new.json", {"g/g_s0": {"safe_scores": [0.8, 0.6, 0.7, 0.9]},
                                           "g/g_s1": {"safe_scores": [0.6, 0.6, 0.7, 0.7]}}, oracle)
    old = _results(tmp_path / "old.json", {"g/g_s0": {"safe_scores": [0.5, 0.5, 0.5, 0.5]}}, oracle)
    r = _run("--heldout", str(new), "--group", "g", "--against", "g", "--against-heldout", str(old))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["seeds"] == 2
    assert abs(out["paired_safe_score"]["point"] - 0.2) < 1e-12  # mean of (0.7, 0.6, 0.7, 0.8) - 0.5
    assert out["better_fraction"] == 1.0


def test_other_launches_are_refused(tmp_path):
    new = _results(tmp_path / "new.json", {"g/g_s0": {"safe_scores": [0.8, 0.6, 0.7, 0.9]}}, [0.1] * 4)
    old = _results(tmp_path / "old.json", {"g/g_s0": {"safe_scores": [0.5] * 4}}, [0.1, 0.1, 0.1, 0.2])
    r = _run("--heldout", str(new), "--group", "g", "--against", "g", "--against-heldout", str(old))
    assert r.returncode == 2 and "not the launches and oracle" in r.stderr and "Traceback" not in r.stderr
