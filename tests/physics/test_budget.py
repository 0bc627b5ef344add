"""Inputs whose cost is out of reach are refused up front, in milliseconds, with the reason (issue 13)."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from mdep_env.physics.budget import check_budget, estimate_work
from mdep_env.physics.cavity import Simulator
from mdep_env.scenario import ScenarioError, load_scenario

# without the lumped tail (solver.merge_after = 0): every component is integrated on its own
NO_DEATH = {"laser.power_W": 1e9, "sail.mass_kg": 10.0, "launch.q0_m": 1e5, "ground_mirror.fill_factor": 0.999,
            "ground_mirror.cutoff_ratio": 0.05, "solver.merge_after": 0}


@pytest.mark.parametrize("ov, knob", [
    ({"launch.q0_m": 1e-300}, "solver.max_work"),
    ({"launch.q0_m": 1.0}, "solver.max_work"),
    ({"launch.q0_m": 0.1}, "solver.max_work"),
    ({"launch.q0_m": 1e-3}, "solver.max_work"),
    ({"solver.max_step_s": 1e-6}, "solver.max_work"),
    ({**NO_DEATH, "launch.t_final_s": 10.0}, "solver.max_work"),
])
def test_out_of_reach_is_refused_fast_with_the_reason(ov, knob):
    s = load_scenario("seed", ov)
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as exc:
        Simulator(s, record="nodes")
    assert time.perf_counter() - t0 < 1.0
    msg = str(exc.value)
    assert "\n" not in msg
    assert f"raise {knob}" in msg and "round trips" in msg


def test_memory_budget_names_its_knob():
    s = load_scenario("seed", {"solver.max_step_s": 1e-4, "solver.max_work": 1e15})
    with pytest.raises(ScenarioError, match=r"solver\.max_memory_MB.*raise solver\.max_memory_MB"):
        check_budget(s)


def test_estimate_grows_like_round_trips_times_components():
    """No component dies: doubling t_F doubles the round trips and the live components, work x ~4."""
    e1 = estimate_work(load_scenario("seed", {**NO_DEATH, "launch.t_final_s": 1.0}))
    e2 = estimate_work(load_scenario("seed", {**NO_DEATH, "launch.t_final_s": 2.0}))
    assert e2.round_trips / e1.round_trips == pytest.approx(2.0, rel=0.02)
    assert 3.5 < e2.work / e1.work < 4.5


def test_estimate_is_an_upper_estimate_of_the_real_work():
    """Round trips, live components and work of runs that fit, against what the solver then did."""
    for ov in ({}, {"launch.q0_m": 3.5e6, "launch.t_final_s": 100.0},
               {**NO_DEATH, "launch.t_final_s": 0.05}):
        s = load_scenario("seed", ov)
        sim = Simulator(s, record="nodes")
        r = sim.run()
        work = int(sum(r.components_alive)) + r.n_steps
        e = sim.work_estimate
        assert e.live_components_max >= max(r.components_alive) - 1
        assert work <= e.work < 50 * work, (ov, work, e)


def test_raising_the_budget_lets_it_run():
    s = load_scenario("seed", {**NO_DEATH, "launch.t_final_s": 10.0, "solver.max_work": 1e9})
    assert check_budget(s).work <= 1e9


def test_command_line_refusal_is_one_line_exit_2():
    p = subprocess.run([sys.executable, "-m", "mdep_env.cli", "simulate", "--set", "launch.q0_m=1e-300"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    lines = [x for x in p.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "solver.max_work" in lines[0] and "Traceback" not in p.stderr
