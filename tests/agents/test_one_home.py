"""The pieces the controllers share (issue 27, one home per idea): the constant search, the thermostat law,
the tracking cut-off and the observation layout, each checked on its own."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from agents.controllers.constant import Constant, highest_safe_power
from agents.controllers.ground import GroundView, cutoff_threshold
from agents.controllers.thermostat import CutoffTracker, FeedbackHeuristic, limit_rise, seen_power
from mdep_env.envs.layout import HEAD, N_HEAD, OBS_BETA, OBS_ELAPSED, OBS_LIGHT_TIME, OBS_T_PEAK_STEP


@pytest.mark.parametrize("limit", [0.0137, 0.5, 0.999, 1.0, 1.5])
def test_highest_safe_power_bisects_to_the_tolerance(limit):
    tried = []

    def safe(p):
        tried.append(p)
        return p <= limit, f"run at {p}"

    best = highest_safe_power(safe, tol=2e-3)
    assert tried[0] == 1.0  # full power first
    if limit >= 1.0:
        assert best == (1.0, "run at 1.0") and tried == [1.0]
    else:
        p, found = best
        assert p <= limit < p + 2e-3 and found == f"run at {p}"


def test_highest_safe_power_is_none_when_nothing_is_safe():
    assert highest_safe_power(lambda p: (False, None), tol=1e-2) is None


def _cap_then_clip(x, last, rise, p_min):
    """FeedbackHeuristic's order before the thermostat law was shared: the rise cap, then the clip."""
    return float(np.clip(min(x, rise * last), p_min, 1.0))


def test_clip_then_cap_is_cap_then_clip_bit_for_bit():
    # the thermostat clips then caps, the feedback heuristic capped then clipped: one law serves both
    # only because the two orders give the same float for every input (min, max and clip round nothing)
    rng = np.random.default_rng(5)
    xs = [0.0, 1e-4, 0.02, 0.05, 0.3, 0.999, 1.0, 1.2, 40.0, *rng.uniform(0.0, 2.0, 60)]
    lasts = [1e-3, 0.01, 0.02, 0.05, 0.2, 0.6, 0.7, 1.0, *rng.uniform(0.0, 1.0, 20)]
    for x, last, rise, p_min in itertools.product(xs, lasts, (1.0, 1.5, 3.0), (0.02, 0.05)):
        clipped = float(np.clip(x, p_min, 1.0))
        assert limit_rise(clipped, last, rise, p_min) == _cap_then_clip(x, last, rise, p_min)


def test_seen_power_scales_with_the_fourth_power_of_the_temperature_ratio():
    assert seen_power(0.4, 900.0, 900.0, 0.05) == pytest.approx(0.4)
    assert seen_power(0.4, 900.0, 1800.0, 0.01) == pytest.approx(0.4 / 16)
    assert seen_power(0.4, 900.0, 1800.0, 0.05) == 0.05  # clipped to p_min
    assert seen_power(0.9, 1000.0, 500.0, 0.05) == 1.0  # clipped to full power


def test_cutoff_tracker_extrapolates_the_rise_and_not_a_fall():
    tr = CutoffTracker(1.0)
    assert tr.beta_ahead(0.0, 0.01, 5.0) == 0.01  # no rate before a second sample
    assert tr.beta_ahead(10.0, 0.02, 5.0) == pytest.approx(0.02 + 0.001 * 5.0)
    assert tr.beta_ahead(10.0, 0.03, 5.0) == 0.03  # the same time again: no new rate, the sample kept
    assert tr.beta_ahead(20.0, 0.01, 5.0) == 0.01  # a fall is not extrapolated
    tr.reset()
    assert tr.beta_ahead(30.0, 0.05, 5.0) == 0.05


def test_ground_cutoff_looks_ahead_by_the_delay_the_light_time_and_a_step():
    tr = CutoffTracker(1.01)
    view = GroundView(obs=np.zeros(N_HEAD), t_s=100.0, step=10, beta_seen=0.02, light_time_seen_s=10.0, t_seen_s=90.0)
    c0 = tr.cutoff(view, 5.0)
    view2 = GroundView(obs=np.zeros(N_HEAD), t_s=110.0, step=11, beta_seen=0.03, light_time_seen_s=10.0, t_seen_s=100.0)
    ref = CutoffTracker(1.01)
    ref.beta_ahead(90.0, 0.02, 0.0)
    assert c0 == 1.01 * cutoff_threshold(0.02)  # no rate yet
    # the rate (0.03 - 0.02) / 10 s over (110 - 100) + 10 + 5 = 25 s ahead
    b = ref.beta_ahead(100.0, 0.03, 25.0)
    assert b == pytest.approx(0.055)
    assert tr.cutoff(view2, 5.0) == 1.01 * cutoff_threshold(b)


def test_feedback_heuristic_reads_its_margin_at_each_decision(short_kwargs):
    import gymnasium as gym

    from agents.controllers.ground import run_episode

    env = gym.make("MDEP-v0", **short_kwargs)
    h = FeedbackHeuristic(margin=1.005)
    a = run_episode(env, h, 0)
    h.margin = 1.05  # set after construction, as a wrapper may: the next episode uses it
    b = run_episode(env, h, 0)
    assert all(cb > ca for ca, cb in zip(a.cutoff_ratio[1:], b.cutoff_ratio[1:], strict=True))


def test_constant_keeps_a_given_name():
    assert Constant(0.5, 0.6).name == "best_constant"
    assert Constant(0.5, 0.6, name="mine").name == "mine"


def test_observation_layout_is_the_envs():
    import gymnasium as gym

    from mdep_env.envs.mdep import observation_names

    assert observation_names(spectrum_bins=2, action_names=("power_fraction",))[:N_HEAD] == HEAD
    env = gym.make("MDEP-v0")
    obs, info = env.reset(seed=0)
    assert obs[OBS_BETA] == pytest.approx(info["beta"] / env.unwrapped.beta_ref, abs=1e-7)
    assert obs[OBS_ELAPSED] == 0.0 and obs[OBS_LIGHT_TIME] > 0.0
    assert HEAD[OBS_T_PEAK_STEP] == "peak_temperature_step"
    env.close()
