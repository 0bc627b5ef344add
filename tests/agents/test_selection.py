"""The training reward's forfeit of an overheated launch, and the choice of the shipped policy."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401
from agents.controllers.learned import SafetyMarginReward
from agents.selection import _seed_range, select


def _run(env, action):
    env.reset(seed=0)
    rewards, infos = [], []
    while True:
        _, r, term, trunc, info = env.step(action)
        rewards.append(r)
        infos.append(info)
        if term or trunc:
            return np.array(rewards), infos, term


def test_forfeit_takes_back_an_overheated_launchs_return():
    # full power with a 1e-5 absorptance on the long-light-time launch overheats the sail
    kw = {"randomization": {"absorptance": [1.0e-5, 1.0e-5]}}
    env = SafetyMarginReward(gym.make("MDEP-Delayed-v0", **kw), penalty=0.0, forfeit=True, violation_penalty=0.5)
    full = env.unwrapped.controls_to_action({"power_fraction": 1.0, "cutoff_ratio": 0.5})
    r, infos, term = _run(env, full)
    over = [i["T_peak_step_K"] > i["T_limit_K"] for i in infos]
    assert term and over[-1] and not any(over[:-1]), "the episode ends at the first step past the limit"
    earned = sum(i["env_reward"] for i in infos)
    assert r.sum() == pytest.approx(earned - earned - 0.5, abs=1e-9)


def test_forfeit_leaves_a_safe_launch_alone():
    kw = {"randomization": {"absorptance": [1.0e-6, 1.0e-6]}}
    env = SafetyMarginReward(gym.make("MDEP-Delayed-v0", **kw), penalty=0.0, forfeit=True, violation_penalty=0.5)
    low = env.unwrapped.controls_to_action({"power_fraction": 0.1, "cutoff_ratio": 1.0})
    r, infos, term = _run(env, low)
    assert not term and max(i["T_peak_step_K"] for i in infos) < infos[0]["T_limit_K"]
    np.testing.assert_allclose(r, [i["env_reward"] for i in infos], rtol=0, atol=0)


def test_bad_reward_settings_are_refused():
    with pytest.raises(ValueError, match="margin"):
        SafetyMarginReward(gym.make("MDEP-Delayed-v0"), margin=1.5)


def test_select_prefers_fewer_violations_then_more_delta_v():
    rows = [
        {"run": "a", "violations": 1, "safe_delta_v_mean": 0.09},
        {"run": "b", "violations": 0, "safe_delta_v_mean": 0.04},
        {"run": "c", "violations": 0, "safe_delta_v_mean": 0.05},
    ]
    assert select(rows)["run"] == "c"


@pytest.mark.parametrize("text", ["0-99", "9990-10010", "10000-10099", "5-3"])
def test_selection_seeds_stay_off_tuning_and_held_out_seeds(text):
    with pytest.raises(ValueError, match="below the held-out"):
        _seed_range(text)
