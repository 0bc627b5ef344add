"""Schedules are looked up by control step, never by a float clock compared with edges on the control grid.

The ground clock reaches a grid time a few ulps early or late, depending on where the solver's step ends
land (issue 25: 15-20 s read t = 14.999999999999998 and applied the 10-15 s power).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np

import mdep_env  # noqa: F401
from agents.baselines import OpenLoopSchedule
from agents.controllers.ground import GroundView, setup_of
from agents.controllers.open_loop import NominalOpenLoop
from agents.controllers.thermostat import PredictiveThermostat

EDGES = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 75.0, 500.0)
POWER = [0.1 * (i + 1) for i in range(10)]
DT = 5.0
# the segment the schedule means for each control step (step k covers [5 k, 5 k + 5) s)
SEGMENT_OF_STEP = {0: 0, 1: 1, 2: 2, 3: 3, 4: 4, 5: 5, 6: 6, 7: 6, 8: 7, 9: 7, 10: 8, 15: 9, 99: 9}


def _clocks(step: int) -> list[float]:
    """The grid time of ``step`` and its neighbours a few ulps either side."""
    t = step * DT
    below = [t]
    above = [t]
    for _ in range(4):
        below.append(math.nextafter(below[-1], -math.inf))
        above.append(math.nextafter(above[-1], math.inf))
    return [*below, *above[1:], t - 1.2e-13 * max(t, 1.0)]  # 24.9999999999999 (the clock)


def test_an_open_loop_schedule_applies_the_intended_power_at_a_clock_a_few_ulps_off():
    sched = OpenLoopSchedule(POWER, EDGES, 1.01, [0.0, 500.0], [0.0, 0.1])
    sched.setup = SimpleNamespace(control_interval_s=DT)
    for step, seg in SEGMENT_OF_STEP.items():
        want = POWER[seg]
        for t in _clocks(step):
            got = sched.controls(np.zeros(8), {"t_s": t})["power_fraction"]
            assert got == want, (step, t, got, want)


def test_the_nominal_open_loop_uses_the_decision_count():
    pol = NominalOpenLoop()
    assert tuple(pol.schedule.edges) == EDGES
    pol.setup = SimpleNamespace(control_interval_s=DT)
    for step, seg in SEGMENT_OF_STEP.items():
        for t in _clocks(step):
            view = GroundView(obs=np.zeros(8), t_s=t, step=step)
            assert pol.controls(view)["power_fraction"] == pol.schedule.power[seg], (step, t)


class _FullPower:
    """A stand-in thermostat that always asks for full power, so the oracle's cap alone sets the power."""

    def controls(self, obs, info):
        return {"power_fraction": 1.0, "cutoff_ratio": 1.0}

    def commit(self, p):
        pass


ORACLE_SEGMENT_OF_STEP = {0: 0, 1: 0, 2: 1, 3: 1, 4: 2, 5: 2, 6: 3, 8: 3, 9: 4, 11: 4, 12: 5, 17: 5, 18: 6, 99: 9}


def test_the_oracle_caps_the_power_of_the_segment_the_schedule_means_at_a_clock_a_few_ulps_off():
    from agents.controllers.oracle import EDGES_S, ScheduleOracle

    caps = [0.05 * (i + 1) for i in range(len(EDGES_S) - 1)]
    pol = ScheduleOracle(caps)
    pol.h = _FullPower()
    pol.setup = SimpleNamespace(control_interval_s=DT, to_action=lambda c: [c["power_fraction"]])
    for step, seg in ORACLE_SEGMENT_OF_STEP.items():
        for t in _clocks(step):
            view = GroundView(obs=np.zeros(8), t_s=t, step=step)
            got = float(pol.act_privileged(view, {"t_s": t})[0])
            assert got == np.float32(caps[seg]), (step, t, got, caps[seg])


def test_the_predictive_thermostat_calibrates_on_the_seen_step_at_a_clock_a_few_ulps_off():
    # its gain is the seen step's peak over the model's light in that step: the step is the one the
    # telemetry's time means, not the one before when MDEP-v0's undelayed clock lands a few ulps low
    setup = setup_of(gym.make("MDEP-v0"), "MDEP-v0")
    commands = [(k * DT, {"power_fraction": 0.5, "cutoff_ratio": 0.51}) for k in range(4)]
    for step in (3, 20):
        starts = set()
        for t in _clocks(step):
            pol = PredictiveThermostat()
            pol.reset(setup)
            seen = []
            real = pol._power
            pol._power = lambda view, times, *a, seen=seen, real=real: seen.append(float(times[0])) or real(view, times, *a)
            view = GroundView(obs=np.zeros(20), t_s=t, step=step, commands=commands, T_peak_seen_K=900.0,
                              T_seen_K=900.0, t_seen_s=t, light_time_seen_s=1e-3, beta_seen=0.01)
            pol.controls(view)
            starts.add(seen[0])
        assert starts == {step * DT}
