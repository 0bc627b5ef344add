"""agents.vec_env.MDEPBatchedVecEnv returns what SB3's DummyVecEnv returns, with wrappers and VecNormalize on top."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import mdep_env  # noqa: F401 - registers the ids
from agents.vec_env import MDEPBatchedVecEnv, WrapperChain
from agents.wrappers import ResidualFeedbackWrapper, SafetyMarginReward


def _equal(a, b, path=""):
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (path, set(a) ^ set(b))
        for k in a:
            _equal(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True), path
    else:
        assert type(a) is type(b), (path, type(a), type(b))
        assert a == b or (a != a and b != b), (path, a, b)


def _pair(env_id, n, wrap):
    ours = MDEPBatchedVecEnv(env_id, n, wrappers=[wrap] if wrap else [])
    ref = DummyVecEnv([(lambda: wrap(gym.make(env_id))) if wrap else functools.partial(gym.make, env_id)
                       for _ in range(n)])
    return ours, ref


@pytest.mark.parametrize(("env_id", "forfeit"), [("MDEP-Delayed-v0", True), ("MDEP-v0", False)])
def test_matches_dummy_vec_env_through_episode_ends_and_a_reward_wrapper(env_id, forfeit):
    wrap = WrapperChain([(SafetyMarginReward, {"penalty": 20.0, "margin": 0.9, "forfeit": forfeit,
                                               "violation_penalty": 0.5})])
    ours, ref = _pair(env_id, 3, wrap)
    ours.seed(7)
    ref.seed(7)
    assert np.array_equal(ours.reset(), ref.reset())
    for a, b in zip(ours.reset_infos, ref.reset_infos, strict=True):
        _equal(a, b, "reset")
    rng = np.random.default_rng(0)
    n_done = 0
    for k in range(205):  # past two 100-step episodes per sub-env
        act = rng.uniform(-1, 1, (3, *ours.action_space.shape)).astype(np.float32)
        o1, r1, d1, i1 = ours.step(act)
        o2, r2, d2, i2 = ref.step(act)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2), k
        assert r1.dtype == r2.dtype and o1.dtype == o2.dtype
        for a, b in zip(i1, i2, strict=True):
            b.pop("episode", None)  # (make_vec_env's Monitor; VecMonitor adds it on top of either)
            _equal(a, b, f"step {k}")
        n_done += int(d1.sum())
        for a, b in zip(ours.reset_infos, ref.reset_infos, strict=True):
            _equal(a, b, f"reset infos at step {k}")
    assert n_done >= 6
    assert ours.env_is_wrapped(SafetyMarginReward) == [True] * 3
    assert ours.get_attr("n_steps", [1]) == [100]
    ours.set_attr("tag", "a")
    ours.set_attr("tag", "b", [1])
    assert ours.get_attr("tag") == ["a", "b", "a"]
    ours.close()
    ref.close()


def test_under_vec_normalize_the_same_as_dummy():
    ours, ref = _pair("MDEP-Delayed-v0", 2, None)
    ours, ref = VecNormalize(ours, gamma=0.995), VecNormalize(ref, gamma=0.995)
    ours.seed(3)
    ref.seed(3)
    assert np.array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(1)
    for k in range(110):
        act = rng.uniform(-1, 1, (2, *ours.action_space.shape)).astype(np.float32)
        o1, r1, d1, i1 = ours.step(act)
        o2, r2, d2, i2 = ref.step(act)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2), k
        for j in np.flatnonzero(d1):
            assert np.array_equal(i1[j]["terminal_observation"], i2[j]["terminal_observation"])
    assert np.array_equal(ours.obs_rms.mean, ref.obs_rms.mean)


def test_a_wrapper_that_changes_the_action_is_refused_with_the_way_out():
    with pytest.raises(ValueError, match="change the action space.*per-env vector env"):
        MDEPBatchedVecEnv("MDEP-v0", 2, wrappers=[WrapperChain([(ResidualFeedbackWrapper, {})])])

    class Halve(gym.ActionWrapper):
        def action(self, action):
            return action * 0.5

    venv = MDEPBatchedVecEnv("MDEP-v0", 2, wrappers=[Halve])
    venv.seed(0)
    venv.reset()
    with pytest.raises(ValueError, match="changed the action.*per-env vector env"):
        venv.step(np.full((2, *venv.action_space.shape), 0.5, np.float32))


def test_not_an_mdep_id():
    with pytest.raises(ValueError, match="not an MDEP id"):
        MDEPBatchedVecEnv("Pendulum-v1", 2)
