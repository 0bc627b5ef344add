"""The simulator's progress hook: reports while the kernel runs, and the launch is the same without it."""

from __future__ import annotations

import pytest

from mdep_env.physics.cavity import Simulator
from mdep_env.physics.progress import Progress, ProgressWatcher
from mdep_env.scenario import load_scenario

NO_DEATH = {"laser.power_W": 1e9, "sail.mass_kg": 10.0, "launch.q0_m": 1e5, "ground_mirror.fill_factor": 0.999,
            "ground_mirror.cutoff_ratio": 0.05, "launch.t_final_s": 0.1}


def test_progress_reports_do_not_change_the_launch():
    # t_F = 0.5 s: ~750 steps, ~0.3 s of solving on an idle core (t_F = 0.1 s took 38 ms, too close
    # to the 10 ms between reports once the kernel got faster: a clean-clone CI run saw none)
    s = load_scenario("seed", {**NO_DEATH, "launch.t_final_s": 0.5})
    plain = Simulator(s, record="nodes").run()
    reports: list[Progress] = []
    watched = Simulator(s, record="nodes").run(progress=reports.append, progress_every_s=0.01)
    assert reports, "a run of ~750 steps takes longer than 10 ms"
    # bit-identical: the watcher only reads, and the kernel's steps are the same
    assert watched.delta_v_over_c == plain.delta_v_over_c
    assert watched.n_steps == plain.n_steps and watched.n_evaluations == plain.n_evaluations
    times = [r.t_s for r in reports]
    assert times == sorted(times) and 0.0 <= times[0] and times[-1] <= s.launch.t_final_s
    assert all(r.t_final_s == s.launch.t_final_s and 0.0 <= r.fraction <= 1.0 for r in reports)
    assert [r.steps for r in reports] == sorted(r.steps for r in reports)
    assert max(r.components_alive for r in reports) <= watched.final.components_created


def test_a_short_run_reports_nothing_and_a_failing_callback_does_not_stop_the_run():
    s = load_scenario("seed", {**NO_DEATH, "launch.t_final_s": 1e-3})
    reports: list[Progress] = []
    Simulator(s, record=None).run(progress=reports.append, progress_every_s=60.0)
    assert reports == []

    def broken(_: Progress) -> None:
        raise RuntimeError("a broken progress callback")

    res = Simulator(load_scenario("seed", NO_DEATH), record=None).run(progress=broken, progress_every_s=0.005)
    assert res.final.t_s == pytest.approx(NO_DEATH["launch.t_final_s"])


def test_watcher_refuses_a_non_positive_period():
    with pytest.raises(ValueError, match="progress_every_s"):
        ProgressWatcher(lambda: None, print, 0.0)
