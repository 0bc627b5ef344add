"""``mdep simulate`` reports progress on stderr for a long run, never on stdout (issue 13)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
NO_DEATH = ["--set", "laser.power_W=1e9", "--set", "sail.mass_kg=10", "--set", "launch.q0_m=1e5",
            "--set", "ground_mirror.fill_factor=0.999", "--set", "ground_mirror.cutoff_ratio=0.05"]


def simulate(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mdep_env.cli", "simulate", *args], capture_output=True, text=True,
                          timeout=300, env=dict(os.environ, PYTHONPATH=str(REPO)), cwd=REPO)


def progress_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.startswith("mdep simulate: t = ")]


def test_a_long_run_prints_progress_on_stderr_and_json_stays_clean():
    # ~1 s of solving for t_F = 1 s on an idle core (hundreds of live components); a line every 0.05 s
    p = simulate("--json", "--progress", "--progress-every", "0.05", *NO_DEATH, "--set", "launch.t_final_s=1")
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)  # stdout is exactly one JSON object
    assert abs(summary["final_t_s"] - 1.0) < 1e-12
    lines = progress_lines(p.stderr)
    assert lines, p.stderr
    assert all("s of 1 s (" in ln and "live components" in ln and "steps" in ln and "s elapsed" in ln
               for ln in lines)
    assert len(lines) == len(p.stderr.strip().splitlines())  # nothing else on stderr


def test_a_short_run_and_quiet_print_nothing():
    p = simulate("--json", "--set", "launch.t_final_s=10")  # the seed family, estimated well under 3 s
    assert p.returncode == 0, p.stderr
    json.loads(p.stdout)
    assert p.stderr == ""
    q = simulate("--json", "--progress", "--quiet", "--progress-every", "0.05", *NO_DEATH,
                 "--set", "launch.t_final_s=0.1")
    assert q.returncode == 0 and q.stderr == "", q.stderr


def test_progress_every_is_bounded():
    p = simulate("--progress-every", "0")
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "--progress-every" in p.stderr and "allowed [0.05, 3600]" in p.stderr
