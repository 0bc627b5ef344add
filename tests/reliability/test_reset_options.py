"""Reset options the env cannot honour are refused with the field named, not accepted and ignored."""

import gymnasium as gym
import pytest

import mdep_env  # noqa: F401
from mdep_env.scenario import ScenarioError


def test_a_reset_cannot_change_the_horizon():
    env = gym.make("MDEP-v0", overrides={"launch.t_final_s": 50.0}, control_interval_s=5.0)
    env.reset(seed=0)  # (gymnasium's passive checker cannot take a first reset that raises)
    for t_final in (20.0, 100.0, "50"):
        with pytest.raises(ScenarioError, match="launch.t_final_s.*cannot change at reset"):
            env.reset(seed=0, options={"overrides": {"launch.t_final_s": t_final}})
    env.reset(seed=0, options={"overrides": {"launch.t_final_s": 50.0}})  # the made horizon itself is accepted
    steps = 1
    while not any(env.step(env.action_space.sample())[2:4]):
        steps += 1
    assert steps == 10
