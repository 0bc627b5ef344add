"""``mdep simulate`` reports progress on stderr for a long run, never on stdout (issue 13)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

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



_COLD = """
import sys
import mdep_env.physics.first_compile as fc
import mdep_env.physics.sail_thermal as st
fc.is_cached = lambda func: False  # the kernel's cache reads as missing or stale (a cold cache, cheaply)
_build = st.thermal_for_scenario


def _marked(scenario):
    print("thermal model built", file=sys.stderr, flush=True)  # where its own numba kernels compile
    return _build(scenario)


st.thermal_for_scenario = _marked
from mdep_env.cli import main
sys.exit(main(["simulate", "--json", *sys.argv[1:], "--set", "launch.t_final_s=10"]))
"""


@pytest.mark.parametrize("thermal", [False, True])
def test_a_cold_compile_is_announced_before_anything_compiles(thermal):
    """A cold cache makes ``mdep simulate`` compile 1-2 min: one line on stderr first (stdout stays JSON),
    before the thermal model (whose kernels compile for a few seconds) is built."""
    p = subprocess.run([sys.executable, "-c", _COLD, *(["--thermal"] if thermal else [])], capture_output=True,
                       text=True, timeout=300, env=dict(os.environ, PYTHONPATH=str(REPO)), cwd=REPO)
    assert p.returncode == 0, p.stderr
    json.loads(p.stdout)
    lines = p.stderr.strip().splitlines()
    assert lines[0].startswith("mdep_env: compiling the cavity simulator's kernel (first run only"), p.stderr
    if thermal:  # then the seed's warning that the sail is destroyed
        assert lines[1] == "thermal model built" and lines.count(lines[0]) == 1, p.stderr
    else:
        assert len(lines) == 1, p.stderr
