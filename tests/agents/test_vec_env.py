"""MDEPSB3VecEnv: SB3's VecEnv over the parallel MDEPVectorEnv returns what DummyVecEnv returns, and trains."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3.common.vec_env import DummyVecEnv

import mdep_env  # noqa: F401
from agents.train import train
from agents.vec_env import MDEPSB3VecEnv, WrapperChain, unbatch_infos
from agents.wrappers import ResidualFeedbackWrapper

ROOT = Path(__file__).resolve().parents[2]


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


def test_matches_dummy_vec_env_with_the_residual_wrapper():
    wrap = WrapperChain([(ResidualFeedbackWrapper, {})])
    ours = MDEPSB3VecEnv("MDEP-v0", 3, wrappers=[wrap], num_workers=2)
    ref = DummyVecEnv([lambda: wrap(gym.make("MDEP-v0")) for _ in range(3)])
    try:
        ours.seed(7)
        ref.seed(7)
        assert np.array_equal(ours.reset(), ref.reset())
        for a, b in zip(ours.reset_infos, ref.reset_infos, strict=True):
            _equal(a, b, "reset")
        rng = np.random.default_rng(0)
        n_done = 0
        for k in range(205):  # two 100-step episodes per sub-env
            act = rng.uniform(-1, 1, (3, *ours.action_space.shape)).astype(np.float32)
            o1, r1, d1, i1 = ours.step(act)
            o2, r2, d2, i2 = ref.step(act)
            assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2), k
            assert r1.dtype == r2.dtype
            for a, b in zip(i1, i2, strict=True):
                _equal(a, b, f"step {k}")
            if d1.any():
                n_done += int(d1.sum())
                assert all("terminal_observation" in i1[j] for j in np.flatnonzero(d1))
                for a, b in zip(ours.reset_infos, ref.reset_infos, strict=True):
                    _equal(a, b, f"reset infos at step {k}")
        assert n_done == 6
        assert ours.env_is_wrapped(ResidualFeedbackWrapper) == [True] * 3
        assert ours.get_attr("n_steps", [1]) == [100]
        ours.set_attr("tag", "a")
        ours.set_attr("tag", "b", [1])
        assert ours.get_attr("tag") == ["a", "b", "a"]
    finally:
        ours.close()
        ref.close()


def test_unbatch_infos_respects_masks_and_nesting():
    infos = {
        "a": np.array([1.0, 2.0]),
        "_a": np.array([True, False]),
        "d": {"x": np.array([3, 4]), "_x": np.array([False, True])},
        "_d": np.array([False, True]),
    }
    out = unbatch_infos(infos, 2)
    assert out == [{"a": 1.0}, {"d": {"x": 4}}]
    assert type(out[0]["a"]) is float and type(out[1]["d"]["x"]) is int


def test_bad_env_id_names_the_allowed_ids():
    with pytest.raises(ValueError, match="MDEP-v0"):
        MDEPSB3VecEnv("CartPole-v1", 2)


def test_smoke_training_runs_on_the_parallel_vec_env(tmp_path):
    cfg = yaml.safe_load((ROOT / "configs" / "ppo" / "smoke.yaml").read_text())
    cfg["agents"]["vec_env"] = "mdep"
    path = tmp_path / "smoke_mdep.yaml"
    path.write_text(yaml.safe_dump(cfg))
    run = train(path, out=tmp_path / "run", progress_bar=False, verbose=0)
    meta = json.loads((run / "meta.json").read_text())
    assert meta["vec_env"] == "mdep"
    assert (run / "model.zip").exists()
    rows = (run / "monitor" / "vec.monitor.csv").read_text().splitlines()
    assert len(rows) > 2  # header lines and at least one finished episode (10 steps each)
