"""The batched env (mdep_env.envs.batched) against the single MDEPEnv it transcribes: bit for bit per sub-episode."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401 - registers the ids
from mdep_env.envs.batched import BatchedEpisodes, MDEPBatchedVectorEnv
from mdep_env.envs.mdep import MDEPEnv
from mdep_env.envs.registration import ENV_IDS
from mdep_env.envs.tasks import TASKS


def _same(a, b) -> bool:
    """Equal values, NaN equal to NaN, recursively through dicts (as the infos nest)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return type(a) is type(b) and a == b


def _compare(env_id: str, n: int, steps: int, seed: int, kwargs=None, scale: float = 1.0) -> int:
    """Step ``n`` slots and ``n`` single envs side by side with the same seeds and actions; returns the resets seen."""
    kw = {**ENV_IDS[env_id], **(kwargs or {})}
    batch = BatchedEpisodes(n, kw)
    singles = [MDEPEnv(**kw) for _ in range(n)]
    for i in range(n):
        o_b, info_b = batch.reset_slot(i, seed=seed + i)
        o_s, info_s = singles[i].reset(seed=seed + i)
        assert np.array_equal(o_b, o_s) and _same(info_b, info_s)
    rng = np.random.default_rng(seed)
    resets = 0
    for t in range(steps):
        act = (scale * rng.uniform(-1.0, 1.0, (n, batch.action_space.shape[0]))).astype(np.float32)
        batch.step(act)
        rows = batch.out.tolist()
        for i in range(n):
            o, r, te, tr, info = singles[i].step(act[i])
            assert np.array_equal(batch.obs[i], o), (env_id, t, i, batch.obs[i] - o)
            assert rows[i][0] == r, (env_id, t, i)
            assert (rows[i][1] > 0, rows[i][2] > 0) == (te, tr)
            assert _same(batch.info(i, rows[i]), info), (env_id, t, i)
            if te or tr:
                resets += 1
                o_b, info_b = batch.reset_slot(i)
                o_s, info_s = singles[i].reset()
                assert np.array_equal(o_b, o_s) and _same(info_b, info_s)
    return resets


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_every_registered_id_is_bit_for_bit_the_single_env_across_resets(env_id):
    n_steps = 100 if env_id in TASKS else 60  # the tasks run 100 steps an episode: resets inside the batch
    steps = 2 * n_steps + 10 if env_id in TASKS else 30
    resets = _compare(env_id, 3, steps, seed=7)
    if env_id in TASKS:
        assert resets >= 3


def test_clipped_actions_energy_cost_and_ledger_every_step_match():
    kw = {"clip_actions": True, "energy_cost": 0.3, "failure_penalty": 1.0, "info_ledger": "step"}
    _compare("MDEP-Delayed-v0", 2, 40, seed=3, kwargs=kw, scale=1.3)


def test_a_bad_action_names_the_sub_env_and_the_range():
    batch = BatchedEpisodes(2, ENV_IDS["MDEP-v0"])
    batch.reset_slot(0, seed=0)
    batch.reset_slot(1, seed=1)
    act = np.zeros((2, batch.action_space.shape[0]), np.float32)
    act[1, 0] = 2.0
    with pytest.raises(ValueError, match=r"sub-env 1: action\[0\].*allowed \[-1, 1\]"):
        batch.step(act)
    act[1, 0] = np.nan
    with pytest.raises(ValueError, match="sub-env 1.*not finite"):
        batch.step(act)


def test_a_synced_slot_steps_on_as_the_single_env():
    """The hand-back path: after batched steps, the slot's own MDEPEnv continues bit for bit."""
    kw = ENV_IDS["MDEP-Delayed-v0"]
    batch = BatchedEpisodes(1, kw)
    single = MDEPEnv(**kw)
    batch.reset_slot(0, seed=5)
    single.reset(seed=5)
    rng = np.random.default_rng(1)
    acts = rng.uniform(-1, 1, (30, 1, batch.action_space.shape[0])).astype(np.float32)
    for a in acts[:20]:
        batch.step(a)
        single.step(a[0])
    env = batch.sync(0)
    for a in acts[20:]:
        o1, r1, *_ = env.step(a[0])
        o2, r2, *_ = single.step(a[0])
        assert np.array_equal(o1, o2) and r1 == r2


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_make_vec_builds_the_batched_env_and_matches_sync_vector_env(mode):
    env_id = "MDEP-Delayed-v0"
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode=mode)
    assert isinstance(venv.unwrapped, MDEPBatchedVectorEnv)
    assert venv.metadata["autoreset_mode"].value == mode
    ref = gym.make_vec(env_id, num_envs=3, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode})
    o1, i1 = venv.reset(seed=11)
    o2, i2 = ref.reset(seed=11)
    assert np.array_equal(o1, o2)
    rng = np.random.default_rng(0)
    for _ in range(215):
        a = rng.uniform(-1, 1, (3,) + venv.single_action_space.shape).astype(np.float32)
        o1, r1, te1, tr1, i1 = venv.step(a)
        o2, r2, te2, tr2, i2 = ref.step(a)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
        assert np.array_equal(te1, te2) and np.array_equal(tr1, tr2)
        assert np.array_equal(i1["beta"], i2["beta"]) and np.array_equal(i1["_beta"], i2["_beta"])
        if mode == "SameStep" and (tr1.any() or te1.any()):
            assert np.array_equal(np.stack(i1["final_obs"][i1["_final_obs"]]),
                                  np.stack(i2["final_obs"][i2["_final_obs"]]))
    venv.close()
    ref.close()
