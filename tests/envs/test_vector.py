"""Pickling, vector envs (MDEPVectorEnv, Gymnasium sync/async, SB3 SubprocVecEnv), rendering, an SB3 smoke run."""

from __future__ import annotations

import copy
import multiprocessing as mp
import os
import pickle
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
from env_helpers import SHORT, make_short
from gymnasium.vector import AutoresetMode

from mdep_env.envs.batched import MDEPBatchedVectorEnv
from mdep_env.envs.mdep import observation_names
from mdep_env.envs.vector import MDEPVectorEnv
from mdep_env.scenario import ScenarioError


def test_pickle_mid_episode_continues_identically():
    env = make_short(scenario="mdep_randomized", telemetry_delay=True)
    env.reset(seed=5)
    acts = np.random.default_rng(0).uniform(-1, 1, (12, 3)).astype(np.float32)
    for a in acts[:3]:
        env.step(a)
    clones = [pickle.loads(pickle.dumps(env)), cloudpickle.loads(cloudpickle.dumps(env)), copy.deepcopy(env)]
    for a in acts[3:]:
        ref = env.step(a)
        for c in clones:
            out = c.step(a)
            np.testing.assert_array_equal(out[0], ref[0])
            assert out[1:] == ref[1:]
        if ref[2] or ref[3]:
            break
    # the next episode of a clone is the original's too
    np.testing.assert_array_equal(clones[0].reset(seed=9)[0], env.reset(seed=9)[0])
    env2 = gym.make("MDEP-v0", render_mode="rgb_array")
    env2.reset(seed=0)
    env2.render()
    pickle.loads(pickle.dumps(env2.unwrapped))  # the figure is not pickled


@pytest.mark.parametrize("mode", ["sync", "async", "vector_entry_point"])
def test_gymnasium_make_vec(mode):
    venv = gym.make_vec("MDEP-v0", num_envs=2, vectorization_mode=mode, **SHORT)
    obs, info = venv.reset(seed=[1, 2])
    assert obs.shape == (2, 20) and obs.dtype == np.float32
    dones = 0
    for _ in range(12):  # past the end of the 10-step episodes: autoreset
        obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
        assert obs.shape == (2, 20) and rew.shape == (2,)
        dones += int(np.sum(term | trunc))
        assert "beta" in info
    assert dones >= 2
    venv.close()


def test_sb3_subproc_vec_env_with_module_prefix():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("mdep_env:MDEP-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv, env_kwargs=SHORT)
    try:
        obs = venv.reset()
        assert obs.shape == (2, 20)
        for _ in range(12):
            obs, rew, done, infos = venv.step(np.stack([venv.action_space.sample() for _ in range(2)]))
            assert len(infos) == 2 and "q_m" in infos[0]
        frames = venv.get_images()
        assert frames[0].ndim == 3
    finally:
        venv.close()


def test_sb3_ppo_runs_on_the_env():
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("MDEP-v0", n_envs=1, seed=0, env_kwargs=SHORT)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, device="cpu", seed=0, verbose=0)
    model.learn(64)
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (1, 3)
    venv.close()


def test_render_rgb_array():
    env = gym.make("MDEP-v0", render_mode="rgb_array", **SHORT)
    assert env.metadata["render_fps"] > 0
    env.reset(seed=0)
    frame0 = env.render()
    for _ in range(4):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape == frame0.shape and not np.array_equal(frame, frame0)
    env.close()
    assert make_short().render() is None  # no render mode: nothing drawn
    seed = gym.make("MDEP-Seed-v0", render_mode="rgb_array")
    seed.reset(seed=0)
    seed.step(seed.action_space.sample())
    assert seed.render().ndim == 3  # no thermal model: the temperature panel stays empty


def test_record_video(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(gym.make("MDEP-v0", render_mode="rgb_array", **SHORT), str(tmp_path))
    env.reset(seed=0)
    done = False
    while not done:
        _, _, te, tr, _ = env.step(env.action_space.sample())
        done = te or tr
    env.close()
    assert list(tmp_path.glob("*.mp4"))


# ---------------------------------------------------------------- MDEPVectorEnv (make_vec with num_workers)
#
# Every comparison is against gymnasium.vector.SyncVectorEnv over the same seeds and actions:
# observations, rewards and flags bit for bit, and the info dict of arrays with its `_key` masks
# (same keys at every level, same dtypes, same values, NaN-equal).

ROOT = Path(__file__).resolve().parents[2]
N_ENVS = 3  # with 2 workers: sub-envs 0-1 in the main process, sub-env 2 in the worker (uneven blocks)
MODES = ("NextStep", "SameStep", "Disabled")


def _sync(env_id="MDEP-v0", num_envs=N_ENVS, mode="NextStep", **kwargs):
    return gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode}, **kwargs
    )


def _same_array(x, y, where):
    assert isinstance(x, np.ndarray), f"{where}: {type(x).__name__}, SyncVectorEnv gives an array"
    assert (x.dtype, x.shape) == (y.dtype, y.shape), f"{where}: {x.dtype}{x.shape} != Sync's {y.dtype}{y.shape}"
    if x.dtype == object:
        for i, (u, v) in enumerate(zip(x, y, strict=True)):
            _same_value(u, v, f"{where}[{i}]")
        return
    np.testing.assert_array_equal(x, y, err_msg=where)  # NaN-equal
    assert x.tobytes() == y.tobytes(), f"{where}: equal but not bit for bit (signed zeros or NaN payloads)"


def _same_value(u, v, where):
    """One element of an object array (final_obs: an observation or None; a None info)."""
    if v is None:
        assert u is None, f"{where}: {u!r}, Sync gives None"
    elif isinstance(v, np.ndarray):
        _same_array(u, v, where)
    else:
        assert type(u) is type(v), f"{where}: {type(u).__name__} != Sync's {type(v).__name__}"
        assert u == v or (u != u and v != v), f"{where}: {u!r} != Sync's {v!r}"


def _same_info(a, b, where="info"):
    """The vector info dicts ``a`` (MDEPVectorEnv) and ``b`` (SyncVectorEnv) are equal, recursively."""
    assert type(a) is dict, f"{where}: {type(a).__name__}, Sync gives a dict"
    assert a.keys() == b.keys(), (
        f"{where}: keys only in MDEPVectorEnv {sorted(a.keys() - b.keys())}, only in Sync {sorted(b.keys() - a.keys())}"
    )
    for key, v in b.items():
        if isinstance(v, dict):
            _same_info(a[key], v, f"{where}[{key!r}]")
        else:
            _same_array(a[key], v, f"{where}[{key!r}]")


def _same_reset(out, ref, where):
    _same_array(out[0], ref[0], f"{where}: obs")
    _same_info(out[1], ref[1], f"{where}: info")


def _same_step(out, ref, where):
    for name, x, y in zip(("obs", "rew", "term", "trunc"), out[:4], ref[:4], strict=True):
        _same_array(x, y, f"{where}: {name}")
    _same_info(out[4], ref[4], f"{where}: info")


def _batches(seed, n_steps, num_envs, dim):
    return np.random.default_rng(seed).uniform(-1, 1, (n_steps, num_envs, dim)).astype(np.float32)


def _run_both(vec, ref, n_steps, seed=0, action_seed=0, stagger=None):
    """Step ``vec`` and ``ref`` side by side under seeded random actions, comparing every output.

    ``stagger``: {step: (reset_mask, seeds, options)}, a partial reset of both before that step.
    With ``Disabled`` the sub-envs that end are reset through ``reset_mask`` (after checking that
    stepping first raises). Returns the outputs of ``vec`` and a few counters.
    """
    n, dim = vec.num_envs, vec.single_action_space.shape[0]
    disabled = vec.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    out = vec.reset(seed=seed)
    _same_reset(out, ref.reset(seed=seed), "reset")
    traj = [out]
    stats = {"ends": np.zeros(n, int), "terminated": 0, "mixed": 0, "final": 0}
    for k, a in enumerate(_batches(action_seed, n_steps, n, dim)):
        if stagger and k in stagger:
            mask, seeds, options = stagger[k]
            out = vec.reset(seed=seeds, options={"reset_mask": mask.copy(), **options})
            _same_reset(out, ref.reset(seed=seeds, options={"reset_mask": mask.copy(), **options}), f"reset before {k}")
            traj.append(out)
        out = vec.step(a)
        _same_step(out, ref.step(a), f"step {k}")
        traj.append(out)
        info, done = out[4], out[2] | out[3]
        stats["ends"] += done
        stats["terminated"] += int(out[2].sum())
        stats["final"] += "final_info" in info
        # a batch mixing reset infos (with "parameters") and step infos (with "reward_terms")
        stats["mixed"] += "_parameters" in info and "_reward_terms" in info
        if disabled and done.any():
            with pytest.raises(RuntimeError, match=r"sub-env \d ended on the last step and autoreset_mode is Disabled"):
                vec.step(a)  # refused: the next comparison shows that no sub-env moved
            seeds = [1000 * k + i if d else None for i, d in enumerate(done)]
            out = vec.reset(seed=seeds, options={"reset_mask": done.copy()})
            _same_reset(out, ref.reset(seed=seeds, options={"reset_mask": done.copy()}), f"reset after {k}")
            assert set(np.flatnonzero(out[1]["_t_s"])) == set(np.flatnonzero(done))
            traj.append(out)
    return traj, stats


def _same_traj(a, b):
    assert len(a) == len(b)
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        assert len(x) == len(y)
        if len(x) == 2:
            _same_reset(x, y, f"output {k}")
        else:
            _same_step(x, y, f"output {k}")


# sub-env 1 restarts before step 30 (with a one-episode override): from then on its episodes end
# 30 steps after the others', so batches mix reset, step and end infos; 235 steps give every
# sub-env two full 100-step episodes in every autoreset mode
STAGGER = {30: (np.array([False, True, False]), [None, 500, None], {"overrides": {"sail.payload_ratio": 0.5}})}


@pytest.fixture(scope="module")
def mdep_vec():
    """``make_vec("MDEP-v0", num_envs=3, num_workers=2, autoreset_mode=mode)``, one per mode, closed after the module."""
    made = {}

    def get(mode="NextStep"):
        if mode not in made:
            made[mode] = gym.make_vec("MDEP-v0", num_envs=N_ENVS, num_workers=2, autoreset_mode=mode)
        return made[mode]

    yield get
    for v in made.values():
        v.close()


@pytest.fixture(scope="module")
def single_worker_vec():
    """Every sub-env in the main process: no worker process."""
    v = MDEPVectorEnv(N_ENVS, num_workers=1)
    yield v
    v.close()


@pytest.mark.parametrize("mode", MODES)
def test_mdep_vector_env_matches_sync_vector_env(mdep_vec, mode):
    vec = mdep_vec(mode)
    assert isinstance(vec.unwrapped, MDEPVectorEnv) and vec.num_workers == 2 and len(vec._procs) == 2
    assert vec.metadata["autoreset_mode"] is AutoresetMode(mode)
    ref = _sync(mode=mode)
    assert vec.metadata == ref.metadata
    assert (vec.single_observation_space, vec.observation_space) == (ref.single_observation_space, ref.observation_space)
    assert (vec.single_action_space, vec.action_space) == (ref.single_action_space, ref.action_space)
    traj, stats = _run_both(vec, ref, 235, seed=7, action_seed=1, stagger=STAGGER)
    ref.close()
    assert stats["ends"].tolist() == [2, 2, 2]  # two full episodes each (the restarted one not counted)
    assert (stats["mixed"] > 0) == (mode != "Disabled")  # Disabled: reset infos come from reset() only
    assert stats["final"] == (4 if mode == "SameStep" else 0)  # steps 99, 129, 199, 229
    staggered = traj[31][1]  # the partial reset: sub-env 1 only, with its override
    assert staggered["_parameters"].tolist() == [False, True, False]
    assert staggered["parameters"]["payload_ratio"][1] == 0.5


@pytest.mark.parametrize(
    ("env_id", "kwargs", "mode"),
    [
        ("MDEP-Seed-v0", {}, "NextStep"),  # no thermal model: T_K and friends are None (object arrays)
        ("MDEP-v0", {"info_ledger": "step"}, "SameStep"),  # the ledger dict at every step
        # failures terminate the episodes at different steps (and domain randomisation at every reset)
        ("MDEP-Randomized-v0", {"overrides": {"thermal.failure_K": 900.0, "thermal.limit_K": 700.0}}, "SameStep"),
        ("MDEP-Randomized-v0", {"overrides": {"thermal.failure_K": 900.0, "thermal.limit_K": 700.0}}, "Disabled"),
    ],
    ids=["seed-no-thermal", "ledger-every-step", "failures-same-step", "failures-disabled"],
)
def test_mdep_vector_env_matches_sync_with_other_info_layouts(env_id, kwargs, mode):
    # spin_us=0: the workers and the main process block on their semaphores at once
    vec = gym.make_vec(env_id, num_envs=N_ENVS, num_workers=2, autoreset_mode=mode, spin_us=0, **kwargs)
    ref = _sync(env_id, mode=mode, **kwargs)
    try:
        stagger = {30: (np.array([False, True, False]), [None, 500, None], {})}
        traj, stats = _run_both(vec, ref, 150, seed=3, action_seed=2, stagger=stagger)
    finally:
        vec.close()
        ref.close()
    info = traj[1][4]
    if env_id == "MDEP-Seed-v0":
        assert vec.single_action_space.shape == (2,)
        assert info["T_K"].dtype == object and info["T_K"].tolist() == [None] * N_ENVS
        assert stats["ends"].tolist() == [1, 1, 1]
    elif "info_ledger" in kwargs:
        assert info["_ledger"].all() and info["ledger"]["emitted_J"].dtype == np.float64
    else:
        assert stats["terminated"] >= 5 and len(set(stats["ends"].tolist())) > 1
        assert (stats["mixed"] > 0) == (mode != "Disabled")


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_info_key_changing_type_merges_like_sync(mdep_vec, mode):
    # T_limit_K is a float column of the fixed info layout; an int or None in some sub-envs makes the vector
    # env fall back to Gymnasium's ordered merge. The layout is forced through set_attr on the sub-envs'
    # private _t_lim (the penalty uses a precomputed inverse, so the physics is unchanged).
    vec = mdep_vec(mode)
    ref = _sync(mode=mode)
    lim = vec.get_attr("_t_lim")
    assert lim == ref.get_attr("_t_lim") == (1000.0,) * N_ENVS
    acts = _batches(3, 160, N_ENVS, 3)
    try:
        _same_reset(vec.reset(seed=1), ref.reset(seed=1), "reset")
        patterns = (
            [1000.0, 1000, 999.5],  # a float64 array (the int cast)
            [1000, 1000.0, 999.5],  # an int64 array (999.5 truncated, as Sync does)
            [1000.0, None, 1000.0],  # None in a float array: NaN
            [None, 1000.0, 1000],  # an object array
        )
        dtypes = []
        for p, values in enumerate(patterns):
            vec.set_attr("_t_lim", values)
            ref.set_attr("_t_lim", values)
            for k in range(40 * p, 40 * (p + 1)):  # steps 99-100 cross the end of the episodes
                out = vec.step(acts[k])
                _same_step(out, ref.step(acts[k]), f"step {k}")
            dtypes.append(out[4]["T_limit_K"].dtype)
        assert dtypes == [np.float64, np.int64, np.float64, object]
    finally:
        vec.set_attr("_t_lim", list(lim))
        ref.close()


def test_single_worker_matches_sync_and_a_two_worker_env(single_worker_vec, mdep_vec):
    vec = single_worker_vec
    assert vec.num_workers == 1 and vec._procs == [None]  # no worker process
    ref = _sync()
    traj, stats = _run_both(vec, ref, 235, seed=7, action_seed=1, stagger=STAGGER)
    ref.close()
    assert stats["ends"].tolist() == [2, 2, 2]
    # the same seed and actions in another vector env (2 workers) give the same trajectory
    two = mdep_vec("NextStep")
    ref = _sync()
    traj2, _ = _run_both(two, ref, 235, seed=7, action_seed=1, stagger=STAGGER)
    ref.close()
    _same_traj(traj2, traj)


def test_reset_seed_reproduces_the_first_episode_after_many_steps(mdep_vec):
    vec = mdep_vec("NextStep")
    acts = _batches(4, 100, N_ENVS, 3)

    def episode():
        out = [vec.reset(seed=21)]
        out += [vec.step(a) for a in acts]
        assert out[-1][3].all()
        return out

    first = episode()
    assert not np.array_equal(first[1][0][0], first[1][0][1])  # different actions, different sub-envs
    # other seeds, unseeded autoresets, partial resets, a one-episode override
    vec.reset(seed=99)
    for k, a in enumerate(_batches(5, 230, N_ENVS, 3)):
        if k == 50:
            vec.reset(options={"reset_mask": np.array([True, False, True]), "overrides": {"laser.power_W": 4e10}})
        vec.step(a)
    _same_traj(episode(), first)


@pytest.mark.parametrize("process", [False, True])
def test_make_vec_builds_the_batched_or_the_process_vector_env_and_passes_env_kwargs(process):
    extra = {"num_workers": 2} if process else {}
    vec = gym.make_vec("MDEP-v0", num_envs=2, control_interval_s=10.0, spectrum_bins=4, telemetry_delay=True, **extra)
    try:
        assert isinstance(vec.unwrapped, MDEPVectorEnv if process else MDEPBatchedVectorEnv) and vec.num_envs == 2
        assert isinstance(vec.metadata["autoreset_mode"], AutoresetMode)
        assert vec.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        assert vec.get_attr("n_steps") == (50, 50)
        assert [o["telemetry_delay"] for o in vec.get_attr("options")] == [True, True]
        assert vec.call("observation_names") == (observation_names(4),) * 2
        assert vec.single_observation_space.shape == (9 + 4 + 3,)
        assert vec.spec.id == "MDEP-v0" and vec.spec.kwargs["control_interval_s"] == 10.0
        ref = gym.make_vec(
            "MDEP-v0", num_envs=2, vectorization_mode="sync", control_interval_s=10.0, spectrum_bins=4, telemetry_delay=True
        )
        _run_both(vec, ref, 60, seed=4, action_seed=4)
        ref.close()
    finally:
        vec.close()
    # the other modes still give Gymnasium's own vector envs
    sync = gym.make_vec("MDEP-v0", num_envs=2, vectorization_mode="sync")
    assert type(sync) is gym.vector.SyncVectorEnv
    sync.close()


def test_clip_actions_are_clipped_and_counted_by_the_sub_envs():
    vec = MDEPVectorEnv(2, num_workers=2, clip_actions=True, **SHORT)
    ref = _sync(num_envs=2, clip_actions=True, **SHORT)
    try:
        _same_reset(vec.reset(seed=0), ref.reset(seed=0), "reset")
        counts = []
        for k, a in enumerate(([[1.5, -2.0, 0.0], [0.5, 0.2, 3.0]], [[0.0, 1.0001, 0.0], [-1.0, 1.0, 0.0]])):
            out = vec.step(np.array(a))
            _same_step(out, ref.step(np.array(a)), f"step {k}")
            counts.append(out[4]["clipped_actions"].tolist())
        assert counts == [[2, 1], [3, 1]]
        assert out[4]["controls"]["cutoff_ratio"][0] == 1.0
        with pytest.raises(ValueError, match=r"actions\[1, 2\] \(focus_ratio\) = inf is not finite"):
            vec.step(np.array([[2.0, 0.0, 0.0], [0.0, 0.0, np.inf]]))  # clip_actions does not take non-finite
        out = vec.step(np.zeros((2, 3)))
        _same_step(out, ref.step(np.zeros((2, 3))), "after the refused batch")
        assert out[4]["step"].tolist() == [3, 3]
    finally:
        vec.close()
        ref.close()


@pytest.mark.parametrize(
    ("actions", "exc", "match"),
    [
        (lambda a: _set(a, (2, 1), np.nan), ValueError, r"actions\[2, 1\] \(cutoff_ratio\) = nan is not finite"),
        (lambda a: _set(a, (0, 2), -np.inf), ValueError, r"actions\[0, 2\] \(focus_ratio\) = -inf is not finite"),
        (
            lambda a: _set(a, (1, 0), 1.5),
            ValueError,
            r"actions\[1, 0\] \(power_fraction\) = 1.5 is out of range; allowed \[-1, 1\]",
        ),
        (lambda a: _set(a, (2, 2), -1.0000001), ValueError, r"actions\[2, 2\] \(focus_ratio\) .* is out of range"),
        (lambda a: a[:2], ValueError, r"actions have shape \(2, 3\); expected \(3, 3\)"),
        (lambda a: a[:, :2], ValueError, r"actions have shape \(3, 2\); expected \(3, 3\)"),
        (lambda a: a.ravel(), ValueError, r"actions have shape \(9,\)"),
        (lambda a: "full power", ValueError, "actions are not numeric"),
        (lambda a: [[0.0, None, 0.0]] * 3, ValueError, r"actions\[0, 1\] \(cutoff_ratio\) = nan is not finite"),
    ],
    ids=["nan", "-inf", "above", "below", "too-few-envs", "too-few-controls", "flat", "text", "none"],
)
def test_rejected_action_batch_names_the_field_and_moves_no_sub_env(mdep_vec, actions, exc, match):
    vec = mdep_vec("NextStep")
    ref = _sync()  # never sees the bad batch
    acts = _batches(6, 4, N_ENVS, 3)
    _same_reset(vec.reset(seed=2), ref.reset(seed=2), "reset")
    for k in range(3):
        _same_step(vec.step(acts[k]), ref.step(acts[k]), f"step {k}")
    with pytest.raises(exc, match=match):
        vec.step(actions(acts[3].copy()))
    out = vec.step(acts[3])
    _same_step(out, ref.step(acts[3]), "the step after the refused batch")
    assert out[4]["step"].tolist() == [4] * N_ENVS
    ref.close()


def _set(a, idx, value):
    a = a.astype(np.float64)
    a[idx] = value
    return a


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"num_envs": 0}, ValueError, r"num_envs = 0 is invalid; allowed an integer >= 1"),
        ({"num_envs": 2.0}, ValueError, r"num_envs = 2.0 is invalid"),
        ({"num_envs": True}, ValueError, r"num_envs = True is invalid"),
        (
            {"num_envs": 3, "num_workers": 4},
            ValueError,
            r"num_workers = 4 is invalid; allowed an integer in \[1, num_envs = 3\]",
        ),
        ({"num_envs": 3, "num_workers": 0}, ValueError, r"num_workers = 0 is invalid"),
        (
            {"num_envs": 2, "autoreset_mode": "EveryStep"},
            ValueError,
            r"autoreset_mode = 'EveryStep' is invalid; allowed 'NextStep'",
        ),
        ({"num_envs": 2, "spin_us": -1.0}, ValueError, r"spin_us = -1.0 is invalid; allowed \[0, 1e6\] microseconds"),
        ({"num_envs": 2, "spin_us": 2e6}, ValueError, r"spin_us = 2000000.0 is invalid"),
        ({"num_envs": 2, "spin_us": "fast"}, ValueError, r"spin_us = 'fast' is invalid"),
        ({"num_envs": 2, "spin_us": float("nan")}, ValueError, r"spin_us = nan is invalid"),
        ({"num_envs": 2, "start_method": "teleport"}, ValueError, r"start_method = 'teleport' is invalid"),
        ({"num_envs": 2, "spectrum_bins": -1}, ScenarioError, r"env\.spectrum_bins = -1 is out of range; allowed \[1, 64\]"),
        ({"num_envs": 2, "control_interval": 5.0}, ScenarioError, r"unknown env option\(s\) \['control_interval'\]"),
        ({"num_envs": 2, "overrides": {"laser.power_W": -1.0}}, ScenarioError, r"laser\.power_W"),
        ({"num_envs": 2, "render_mode": "human"}, ValueError, r"render_mode = 'human' is not supported"),
    ],
)
def test_constructor_errors_name_the_field_and_start_no_worker(kwargs, exc, match):
    before = set(mp.active_children())
    with pytest.raises(exc, match=match):
        MDEPVectorEnv(**kwargs)
    assert set(mp.active_children()) <= before
    if kwargs.get("spectrum_bins") == -1:  # the same through make_vec
        with pytest.raises(ScenarioError, match=r"env\.spectrum_bins = -1"):
            gym.make_vec("MDEP-v0", num_envs=2, spectrum_bins=-1)


def test_reset_argument_errors(mdep_vec):
    vec = mdep_vec("Disabled")
    with pytest.raises(ValueError, match=r"seed is a list of 2 seeds; allowed exactly num_envs = 3"):
        vec.reset(seed=[1, 2])
    for mask in (np.array([1, 0, 1]), np.array([True, False]), [True, False, True]):
        with pytest.raises(ValueError, match=r"options\['reset_mask'\] must be a numpy bool array of shape \(3,\)"):
            vec.reset(options={"reset_mask": mask})
    with pytest.raises(ValueError, match=r"options\['reset_mask'\] must select at least one sub-env"):
        vec.reset(options={"reset_mask": np.zeros(3, bool)})
    with pytest.raises(ScenarioError, match="unknown reset option"):
        vec.reset(seed=0, options={"seed": 3})
    # still consistent: a full reset and a few steps match a fresh SyncVectorEnv
    ref = _sync(mode="Disabled")
    _run_both(vec, ref, 5, seed=8, action_seed=8)
    ref.close()


def test_call_get_attr_set_attr(mdep_vec):
    vec = mdep_vec("NextStep")
    ref = _sync()
    vec.reset(seed=4)
    ref.reset(seed=4)
    assert vec.get_attr("np_random_seed") == ref.get_attr("np_random_seed") == (4, 5, 6)  # the worker's sub-env too
    assert vec.get_attr("n_steps") == (100,) * N_ENVS
    controls = {"power_fraction": 0.25, "cutoff_ratio": 0.65, "focus_ratio": 1.0}
    out, want = vec.call("controls_to_action", controls), ref.call("controls_to_action", controls)
    assert len(out) == N_ENVS
    for x, y in zip(out, want, strict=True):
        _same_array(x, y, "controls_to_action")
    assert vec.call("action_to_controls", action=np.array([0.0, 0.0, 0.0])) == ref.call(
        "action_to_controls", action=np.array([0.0, 0.0, 0.0])
    )
    vec.set_attr("tag", ["a", "b", "c"])
    assert vec.get_attr("tag") == ("a", "b", "c")
    vec.set_attr("tag", 7)
    assert vec.get_attr("tag") == (7, 7, 7)
    vec.set_attr("tag", (None, 2.5, "z"))
    assert vec.call("tag") == (None, 2.5, "z")  # an attribute through call
    with pytest.raises(ValueError, match=r"set_attr got 2 values; allowed one, or exactly num_envs = 3"):
        vec.set_attr("tag", [1, 2])
    assert vec.get_attr("tag") == (None, 2.5, "z")
    with pytest.raises(AttributeError, match="no_such_attribute"):
        vec.get_attr("no_such_attribute")
    assert vec.render() is None  # no render mode
    # after the failed call every reply has been read: stepping still matches
    acts = _batches(9, 3, N_ENVS, 3)
    for k, a in enumerate(acts):
        _same_step(vec.step(a), ref.step(a), f"step {k}")
    ref.close()


def _within(seconds, fn, vec):
    """``fn()``'s result, or its exception, if it returns within ``seconds``; else the test fails
    (and ``vec``'s workers are killed so that closing it does not hang too). Only a hang trips it."""
    out = []

    def run():
        try:
            out.append((True, fn()))
        except BaseException as exc:  # noqa: BLE001 - handed back to the test
            out.append((False, exc))

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    if t.is_alive():
        for proc in vec._procs[1:]:
            proc.kill()
        t.join(30)
        pytest.fail(f"no return within {seconds} s: the main process and a worker wait for each other")
    return out[0]


def test_render_rgb_array_and_close():
    vec = MDEPVectorEnv(2, num_workers=2, render_mode="rgb_array", **SHORT)
    ref = _sync(num_envs=2, render_mode="rgb_array", **SHORT)
    procs = list(vec._procs[1:])
    try:
        assert vec.render_mode == "rgb_array" and vec.metadata["render_fps"] > 0
        _same_reset(vec.reset(seed=0), ref.reset(seed=0), "reset")
        acts = _batches(10, 4, 2, 3)
        for k, a in enumerate(acts):
            _same_step(vec.step(a), ref.step(a), f"step {k}")
        # a frame (~1 MB) is larger than a pipe's buffer: the worker must not block sending it
        ok, frames = _within(120, vec.render, vec)
        assert ok, frames
        want = ref.render()
        assert isinstance(frames, tuple) and len(frames) == 2
        for f, w in zip(frames, want, strict=True):
            assert f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3 and f.shape == w.shape
            np.testing.assert_array_equal(f, w)  # each sub-env drew its own launch
        assert not np.array_equal(frames[0], frames[1])
        _same_step(vec.step(acts[0]), ref.step(acts[0]), "step after render")
    finally:
        vec.close()
        ref.close()
    assert vec.closed and all(p.exitcode == 0 for p in procs)  # the workers exited on their own
    vec.close()  # idempotent
    assert vec.closed
    for call in (lambda: vec.step(np.zeros((2, 3))), lambda: vec.reset(seed=0), vec.render, lambda: vec.get_attr("n_steps")):
        with pytest.raises(RuntimeError, match="closed"):
            call()


def test_sub_env_errors_are_re_raised_and_a_killed_worker_raises():
    vec = MDEPVectorEnv(2, num_workers=2, **SHORT)  # sub-env 0 in the main process, sub-env 1 in worker 1
    ref = _sync(num_envs=2, **SHORT)
    try:
        # a sub-env's own error (step before reset) is re-raised; every reply is read and the env recovers
        with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
            vec.step(np.zeros((2, 3)))
        _run_both(vec, ref, 3, seed=0, action_seed=11)
        # an error in the worker only (its sub-env is made to look finished): raised with the worker's traceback
        vec.set_attr("_done", [False, True])
        with pytest.raises(RuntimeError, match=r"episode is over") as err:
            vec.step(np.zeros((2, 3)))
        notes = "\n".join(getattr(err.value, "__notes__", []))
        assert "raised in MDEPVectorEnv worker 1 (sub-envs 1..1)" in notes and "Traceback" in notes, notes
        _run_both(vec, ref, 3, seed=5, action_seed=12)  # a reset makes the batch consistent again
        # a killed worker: the next step raises (it does not wait forever) and the env is closed
        worker = vec._procs[1]
        worker.kill()
        worker.join(timeout=30)
        assert worker.exitcode is not None
        ok, exc = _within(120, lambda: vec.step(np.zeros((2, 3))), vec)
        assert not ok and isinstance(exc, RuntimeError), exc
        assert re.search(r"MDEPVectorEnv worker 1 \(sub-envs 1\.\.1\) died \(exit code -9\)", str(exc)), str(exc)
        assert vec.closed
        with pytest.raises(RuntimeError, match="closed"):
            vec.step(np.zeros((2, 3)))
    finally:
        vec.close()
        ref.close()
    assert vec.closed


_ORPHAN_SCRIPT = """
import multiprocessing.forkserver as fs, multiprocessing.resource_tracker as rt, os, signal
from mdep_env.envs.vector import MDEPVectorEnv

if __name__ == "__main__":
    env = MDEPVectorEnv(2, num_workers=2, overrides={"launch.t_final_s": 50.0}, control_interval_s=5.0)
    env.reset(seed=0)
    env.step([[0.0, 0.0, 0.0]] * 2)
    print(env._procs[1].pid, fs._forkserver._forkserver_pid, rt._resource_tracker._pid, flush=True)
    os.kill(os.getpid(), signal.SIGKILL)  # the main process dies without closing anything
"""


def _running(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="reads process states from /proc")
def test_workers_exit_when_the_main_process_dies(tmp_path):
    script = tmp_path / "orphan.py"
    script.write_text(_ORPHAN_SCRIPT)
    log = tmp_path / "out.txt"
    with open(log, "w") as out:  # a file, not a pipe: a surviving worker would hold a pipe open
        proc = subprocess.Popen([sys.executable, str(script)], stdout=out, stderr=subprocess.STDOUT, cwd=ROOT)
        assert proc.wait(timeout=180) == -signal.SIGKILL, log.read_text()
    worker, *helpers = (int(x) for x in log.read_text().split()[:3])
    try:
        deadline = time.monotonic() + 10.0  # the workers wait in 1 s slices: ten times that
        while _running(worker) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _running(worker), (
            f"worker {worker} still runs after its main process was killed: it waits for a command forever"
        )
    finally:
        for pid in (worker, *helpers):  # the processes this test started (worker, forkserver, resource tracker)
            if _running(pid):
                os.kill(pid, signal.SIGKILL)


# ---------------------------------------------------------------- wrappers, odd infos, large messages


class _Float32Damp(gym.ActionWrapper):
    """Arithmetic that depends on the action's dtype (float32 * float32 differs from float64)."""

    def action(self, action):
        return action * np.float32(0.7)


class _OddInfo(gym.Wrapper):
    """Infos Gymnasium batches as object arrays (np.bool_) or that float64 would round (ints > 2**53)."""

    def step(self, action):
        obs, rew, term, trunc, info = self.env.step(action)
        info = dict(info, flag=np.bool_(info["beta"] > 0.0), uid=2**60 + 1 + info["step"])
        return obs, rew, term, trunc, info


def _wrapped():
    return _OddInfo(_Float32Damp(gym.make("MDEP-v0").unwrapped))


def test_wrappers_odd_infos_and_float32_actions_match_sync():
    ours = MDEPVectorEnv(2, num_workers=2, wrappers=[_Float32Damp, _OddInfo])
    ref = gym.vector.SyncVectorEnv([_wrapped, _wrapped])
    try:
        _same_reset(ours.reset(seed=3), ref.reset(seed=3), "reset")
        for k, batch in enumerate(_batches(1, 12, 2, ours.single_action_space.shape[0])):
            out = ours.step(batch)
            _same_step(out, ref.step(batch), f"step {k}")
            assert out[4]["flag"].dtype == object and out[4]["uid"][0] == 2**60 + 2 + k
    finally:
        ours.close()
        ref.close()


def test_large_command_messages_do_not_block():
    vec = MDEPVectorEnv(2, num_workers=2)
    try:
        blob = np.arange(200_000, dtype=np.float64)  # 1.6 MB, far more than a pipe holds
        done = []
        t = threading.Thread(target=lambda: done.append(vec.set_attr("blob", blob)), daemon=True)
        t.start()
        t.join(timeout=60)
        assert done, "set_attr with a large value hangs"
        assert all(np.array_equal(b, blob) for b in vec.get_attr("blob"))
    finally:
        vec.close()
