"""Warm starts (agents.warm_start): PPO starts as the distilled student, its value pretrained, imitation decaying."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch as th

import mdep_env  # noqa: F401
from agents.distill import distill
from agents.train import train
from agents.train_config import ConfigError
from agents.warm_start import WarmStart, discounted_returns, warm_start_settings

TASK = "MDEP-Delayed-v0"
SHORT = "dict(overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0)"
INPUT = [{"agents.wrappers.DelayAwareObservation": {"n_commands": 18}}]
NET = "dict(net_arch=dict(pi=[16], vf=[16]))"


@pytest.fixture(scope="module")
def student(tmp_path_factory):
    """A tiny DAgger student of the thermostat on the delay-aware input (full Delayed launches)."""
    cfg = {
        TASK: {
            "n_envs": 1,
            "policy": "MlpPolicy",
            "normalize": "dict(norm_obs=True, norm_reward=False)",
            "policy_kwargs": NET,
            "env_wrapper": INPUT,
        },
        "distill": {"teacher": "thermostat", "iterations": 2, "episodes_per_iteration": 1, "epochs": 3},
    }
    return distill(cfg, tmp_path_factory.mktemp("students") / "student_da_s0", seed=0, verbose=False)


def _config(student_dir, **warm) -> dict:
    return {
        TASK: {
            "n_envs": 2,
            "n_timesteps": 128,
            "policy": "MlpPolicy",
            "n_steps": 32,
            "batch_size": 32,
            "n_epochs": 1,
            "gamma": 0.99,
            "normalize": "dict(norm_obs=True, norm_reward=False)",
            "policy_kwargs": NET,
            "env_kwargs": SHORT,
            "env_wrapper": INPUT,
        },
        "agents": {"algo": "ppo_lagrangian", "eval_freq": 64, "n_eval_episodes": 1},
        "warm_start": {"student": str(student_dir), "value_epochs": 5, "imitation_decay_steps": 1000, **warm},
    }


def test_discounted_returns_restart_at_each_launch():
    g = discounted_returns(np.array([1.0, 2.0, 3.0, 10.0, 20.0]), np.array([0, 0, 0, 1, 1]), 0.5)
    np.testing.assert_allclose(g, [1 + 0.5 * (2 + 0.5 * 3), 2 + 0.5 * 3, 3, 10 + 0.5 * 20, 20])


def test_the_imitation_weight_decays_linearly_to_zero():
    w = WarmStart(student="x", imitation_coef=2.0, imitation_decay_steps=100)
    assert [w.coef_at(t) for t in (0, 50, 100, 1000)] == [2.0, 1.0, 0.0, 0.0]


def test_bad_sections_are_one_line_errors():
    with pytest.raises(ConfigError, match="unknown warm_start keys"):
        warm_start_settings({"student": "x", "kl": 1})
    with pytest.raises(ConfigError, match="warm_start.imitation_coef = -1"):
        warm_start_settings({"student": "x", "imitation_coef": -1})
    with pytest.raises(ConfigError, match="warm_start.log_std"):
        warm_start_settings({"student": "x", "log_std": [-2.0, 5.0]})
    assert warm_start_settings({"student": "x", "log_std": [-2.0, -5.0, -5.0]}).log_std == [-2.0, -5.0, -5.0]
    with pytest.raises(ConfigError, match="warm_start.student"):
        warm_start_settings({"value_epochs": 3})


def test_the_student_dataset_records_rewards_by_launch(student):
    data = np.load(student / "dataset.npz")
    assert len(data["rewards"]) == len(data["inputs"]) == len(data["episode"]) == 200  # 2 launches x 100 decisions
    assert list(np.unique(data["episode"])) == [0, 1]
    assert data["inputs"].shape[1] == 20 + 18 * 4 + 2  # the delay-aware input


def test_warm_started_ppo_starts_as_the_student_and_fine_tunes(student, tmp_path):
    from agents.artifacts import NormalizationStats, load_model
    from agents.policy import model_hyperparameters, run_hyperparameters

    run = train(_config(student), out=tmp_path / "warm_s0", progress_bar=False, verbose=0, n_timesteps=128)
    meta = json.loads((run / "meta.json").read_text())
    ws = meta["warm_start"]
    assert ws["student"] == str(student) and ws["value_pretrain_decisions"] == 100  # the teacher's launch
    assert ws["value_data"] == "teacher"
    rows = list(csv.DictReader(open(run / "progress.csv")))
    # SB3 writes an update's records with the next rollout's: the first update came after 64 steps
    coefs = [float(r["warm_start/imitation_coef"]) for r in rows if r.get("warm_start/imitation_coef")]
    assert coefs[0] == pytest.approx(1.0 - 64 / 1000)
    # after one short update the policy mean is still close to the student's on the student's data
    hp = model_hyperparameters(run_hyperparameters(student / "config.yaml"), "ppo")
    s_model = load_model(student / "model.zip", "ppo", hp=hp)
    r_hp = {"policy": "MlpPolicy", "policy_kwargs": hp["policy_kwargs"]}
    r_model = load_model(run / "model.zip", "ppo_lagrangian", hp=r_hp)
    stats = NormalizationStats.load(student / "vecnormalize.npz")
    x = th.as_tensor(stats.normalize_obs(np.load(student / "dataset.npz")["inputs"][:50]), dtype=th.float32)
    with th.no_grad():
        mu_s = s_model.policy.get_distribution(x).distribution.mean
        mu_r = r_model.policy.get_distribution(x).distribution.mean
        std_r = r_model.policy.log_std.exp()
    assert float((mu_s - mu_r).abs().max()) < 0.1
    np.testing.assert_allclose(std_r.numpy(), np.exp(-2.0), rtol=0.05)  # the config's log_std, not the student's


def test_value_pretraining_fits_the_teachers_returns(student):
    from stable_baselines3.common.vec_env import VecNormalize

    from agents import warm_start
    from agents.ppo_lagrangian import PPOLagrangian
    from agents.train import make_env
    from agents.train_config import load_config, normalize_kwargs

    cfg = _config(student)
    env_id, hp, _ = load_config(cfg)
    venv = VecNormalize(make_env(env_id, 1, 0, hp, "dummy"), **normalize_kwargs(hp))
    model = PPOLagrangian("MlpPolicy", venv, gamma=0.99, seed=0, policy_kwargs={"net_arch": {"pi": [16], "vf": [16]}})
    data = np.load(student / "dataset.npz")
    teacher = data["episode"] == 0  # DAgger iteration 0: one launch of the teacher
    g = discounted_returns(data["rewards"], data["episode"], 0.99)[teacher]
    stats = warm_start._load_student(student)[1]
    x = th.as_tensor(stats.normalize_obs(data["inputs"][teacher]), dtype=th.float32)

    def mse():
        with th.no_grad():
            return float(((model.policy.predict_values(x).flatten().numpy() - g) ** 2).mean())

    info = warm_start.apply(model, venv, warm_start_settings(cfg["warm_start"]))
    before_vs_after = mse()
    assert info["value_pretrain_mse"] == pytest.approx(before_vs_after, rel=0.5)
    assert before_vs_after < float(((g - 0.0) ** 2).mean())  # better than predicting 0
    np.testing.assert_array_equal(venv.obs_rms.mean, stats.obs_mean)
    venv.close()


def test_a_student_of_another_input_is_refused(student, tmp_path):
    cfg = _config(student)
    cfg[TASK]["env_wrapper"] = [{"agents.wrappers.DelayAwareObservation": {"n_commands": 6}}]
    with pytest.raises(ConfigError, match="inputs of shape"):
        train(cfg, out=tmp_path / "bad", progress_bar=False, verbose=0, n_timesteps=64)
    cfg = _config(student)
    cfg["agents"]["algo"] = "ppo"
    with pytest.raises(ConfigError, match="warm_start needs agents.algo = ppo_lagrangian"):
        train(cfg, out=tmp_path / "bad2", progress_bar=False, verbose=0, n_timesteps=64)
