"""No reset draws a scenario past the solver budget: the whole randomisation box is checked up front (issue 13)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import pytest

import mdep_env  # noqa: F401  (registers the ids)
from mdep_env.envs import mdep as mdep_module
from mdep_env.envs.config import check_randomization_budget
from mdep_env.envs.mdep import MDEPEnv
from mdep_env.physics.budget import estimate_work
from mdep_env.scenario import ScenarioError, load_scenario

REPO = Path(__file__).resolve().parents[2]
Q0 = 3.5e7  # mdep_randomized's launch.q0_m


@pytest.mark.parametrize("env_id", ["MDEP-v0", "MDEP-Randomized-v0", "MDEP-Delayed-v0", "MDEP-Identify-v0"])
def test_shipped_tasks_are_within_the_budget(env_id):
    env = gym.make(env_id)
    env.reset(seed=1)
    env.close()


def test_a_box_past_the_budget_is_refused_at_construction_fast():
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as exc:
        MDEPEnv("mdep_randomized", randomization={"q0": [1.0, Q0]})
    took = time.perf_counter() - t0
    msg = str(exc.value)
    assert took < 1.0
    assert "\n" not in msg
    assert msg.startswith("randomization.q0 reaches past the solver budget")
    assert "launch.q0_m = 1)" in msg and "raise solver.max_work" in msg and "narrow the range" in msg


def test_the_worst_corner_is_found_whichever_end_raises_the_cost():
    # a heavier sail moves slower: more round trips; a smaller q0: more round trips; both ends are corners
    s = load_scenario("mdep_randomized", {"solver.max_work": 2e5})
    nominal = estimate_work(s, None, 1.0).work
    assert nominal < 2e5
    with pytest.raises(ScenarioError, match=r"^randomization\.q0 and randomization\.payload_ratio reach past"):
        check_randomization_budget(s, {"q0": ("rel", 0.5, 1.5), "payload_ratio": ("abs", 0.0, 20.0)})
    # the cheap ends alone are accepted
    check_randomization_budget(s, {"q0": ("rel", 1.0, 1.5), "payload_ratio": ("abs", 0.0, 0.0)})


def test_a_box_just_inside_the_budget_never_draws_past_it():
    s = load_scenario("mdep_randomized")
    # the q0 at which the estimate reaches solver.max_work (bisection in log q0), then a box ending 5 % above it
    lo, hi = 1.0, Q0
    for _ in range(40):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if estimate_work(s.replace({"launch.q0_m": mid}), None, 1.0).work > s.solver.max_work \
            else (lo, mid)
    edge = hi * 1.05
    env = MDEPEnv("mdep_randomized", randomization={"q0": {"log_uniform": [edge, edge * 1.5]}, "payload_ratio": 0.0,
                                                   "reflectance": [0.999, 1.0]})
    for seed in range(8):  # every draw passes the simulator's own check
        _, info = env.reset(seed=seed)
        assert edge <= info["parameters"]["q0_m"] <= edge * 1.5
    with pytest.raises(ScenarioError, match="randomization.q0 reaches past"):
        MDEPEnv("mdep_randomized", randomization={"q0": [edge / 1.2, edge * 1.5], "payload_ratio": 0.0})


def test_reset_options_are_checked_before_drawing():
    env = MDEPEnv("mdep_randomized")
    with pytest.raises(ScenarioError, match=r"^options\.randomization\.q0 reaches past the solver budget"):
        env.reset(seed=0, options={"randomization": {"q0": [1e3, 1e4]}})
    # overrides move the box: q0 +- 10 % around a q0 of 10 km is past the budget
    with pytest.raises(ScenarioError, match=r"randomization\.q0 .*past the solver budget"):
        env.reset(seed=0, options={"overrides": {"launch.q0_m": 1e4}})
    env.reset(seed=0, options={"randomization": {"q0": 0.05}})  # a narrower box is fine


def test_reset_backstop_names_the_draw(monkeypatch):
    monkeypatch.setattr(mdep_module, "check_randomization_budget", lambda *a, **k: None)
    env = MDEPEnv("mdep_randomized", randomization={"q0": [1.0, 10.0]})
    with pytest.raises(ScenarioError) as exc:
        env.reset(seed=0)
    msg = str(exc.value)
    assert msg.startswith("the episode drawn at this reset (q0_m = ") and "solver.max_work" in msg
    assert "\n" not in msg


def test_set_randomization_past_the_budget_is_one_line_exit_2():
    p = subprocess.run(
        [sys.executable, "-m", "mdep_env.cli", "simulate", "seed", "--set", "randomization.q0=[1, 3.5e7]"],
        capture_output=True, text=True, timeout=120, env=dict(os.environ, PYTHONPATH=str(REPO)), cwd=REPO,
    )
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    assert lines[0].startswith("mdep simulate: error: ")
    assert "randomization.q0 reaches past the solver budget" in lines[0] and "solver.max_work" in lines[0]
