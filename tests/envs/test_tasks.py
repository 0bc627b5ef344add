"""The benchmark tasks: registered with MDEP-v0's conventions; the log-uniform draw."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from scipy import stats

import mdep_env  # noqa: F401
from mdep_env.envs.registration import ENV_IDS
from mdep_env.envs.tasks import GROUND_QUANTITIES, TASKS, task
from mdep_env.scenario import ScenarioError

NEW = [t for t in TASKS if t != "MDEP-v0"]


@pytest.mark.parametrize("env_id", NEW)
def test_registered_and_check_env_clean(env_id):
    assert env_id in ENV_IDS and env_id in gym.registry
    env = gym.make(env_id)
    with __import__("warnings").catch_warnings(record=True) as w:
        __import__("warnings").simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert not [x for x in w if "mdep" in str(x.filename) or "env_checker" in str(x.filename)], [
        str(x.message) for x in w
    ]
    assert env.unwrapped.options["telemetry_delay"] is True
    assert set(task(env_id).ground_view) <= set(GROUND_QUANTITIES)
    # kwargs are JSON, as EnvSpec.to_json needs
    assert gym.spec(env_id).to_json()


@pytest.mark.parametrize("env_id", NEW)
def test_make_vec(env_id):
    venv = gym.make_vec(env_id, num_envs=2, num_workers=1)
    try:
        obs, info = venv.reset(seed=[3, 4])
        assert obs.shape[0] == 2
        obs, r, te, tr, info = venv.step(venv.action_space.sample())
        assert np.all(np.isfinite(r))
    finally:
        venv.close()


def test_task_overrides_reach_the_env():
    env = gym.make("MDEP-Identify-v0").unwrapped
    assert env.scenario.launch.power_fraction == 0.0  # laser dark before t = 0
    obs, info = env.reset(seed=1)
    p = info["parameters"]
    assert 0.8 * 2.69e9 <= p["q0_m"] <= 1.2 * 2.69e9 and 0.0 <= p["payload_ratio"] <= 1.0
    assert 1e-6 <= p["absorptance_in_band"] <= 1e-5
    _, info2 = env.reset(seed=1)
    assert info2["parameters"] == p  # the same seed draws the same launch


def test_log_uniform_absorptance_is_log_uniform():
    env = gym.make("MDEP-v0", randomization={"absorptance": {"log_uniform": [1e-6, 1e-5]}}).unwrapped
    a = np.array([env.reset(seed=s)[1]["parameters"]["absorptance_in_band"] for s in range(60)])
    assert a.min() >= 1e-6 and a.max() <= 1e-5
    u = (np.log(a) - math.log(1e-6)) / (math.log(1e-5) - math.log(1e-6))
    assert stats.kstest(u, "uniform").pvalue > 1e-3
    # a uniform draw on the same range puts ~90 % above 2e-6; the log-uniform ~70 %
    assert np.mean(a > 2e-6) < 0.8


@pytest.mark.parametrize(
    "bad, field",
    [
        ({"absorptance": {"log_uniform": [0.0, 1e-5]}}, "randomization.absorptance.log_uniform[0]"),
        ({"absorptance": {"log_uniform": [1e-5, 1e-6]}}, "low <= high"),
        ({"absorptance": {"loguniform": [1e-6, 1e-5]}}, "randomization.absorptance"),
        ({"q0": {"log_uniform": [1e6]}}, "randomization.q0.log_uniform"),
    ],
)
def test_log_uniform_validation(bad, field):
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        gym.make("MDEP-v0", randomization=bad)
