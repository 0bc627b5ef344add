"""The action check's fast path (a float ndarray inside [-1, 1]) against the full check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mdep_env.envs.mdep import MDEPEnv


@pytest.fixture(scope="module")
def env():
    return MDEPEnv()


def test_fast_path_returns_what_the_full_check_returns(env):
    rng = np.random.default_rng(0)
    for dtype in (np.float32, np.float64):
        for a in rng.uniform(-1.0, 1.0, (50, env.action_space.shape[0])).astype(dtype):
            fast = env._validate_action(a)
            full = env._validate_action(a.tolist())  # a list takes the full path
            assert type(fast) is type(full) is list
            assert all(type(v) is float for v in fast + full)
            assert fast == full == a.astype(np.float64).tolist()
    edge = np.array([-1.0, 1.0, 0.0], np.float32)
    assert env._validate_action(edge) == [-1.0, 1.0, 0.0]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1.0000001, -1.5])
def test_fast_path_lets_no_bad_value_through(env, bad):
    for dtype in (np.float32, np.float64):
        a = np.array([0.0, bad, 0.0], dtype)
        with pytest.raises(ValueError, match=r"action\[1\] \(cutoff_ratio\)"):
            env._validate_action(a)
