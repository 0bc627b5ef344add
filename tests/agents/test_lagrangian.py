"""PPO-Lagrangian (agents.ppo_lagrangian): the multiplier's update, the cost, and a policy that never sees the cost."""

from __future__ import annotations

import csv
import json

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401
from agents.ppo_lagrangian import PPOLagrangian, step_cost, update_multiplier
from agents.train import train

TASK = "MDEP-Delayed-v0"
SHORT = "dict(overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0)"  # 10 decisions a launch


def test_the_multiplier_rises_above_budget_and_falls_to_exactly_zero_below():
    lam = 0.0
    for _ in range(3):
        lam = update_multiplier(lam, ep_cost_mean=5.0, cost_limit=1.0, lr=0.1, lam_max=None)
    assert lam == pytest.approx(1.2)  # 3 steps of 0.1 x (5 - 1)
    assert update_multiplier(lam, 1.0, 1.0, 0.1, None) == lam  # at the budget: unchanged
    seen = []
    for _ in range(20):
        lam = update_multiplier(lam, ep_cost_mean=0.0, cost_limit=1.0, lr=0.1, lam_max=None)
        seen.append(lam)
    assert all(b <= a for a, b in zip(seen, seen[1:], strict=False)) and lam == 0.0
    assert update_multiplier(0.0, 1e6, 1.0, 1.0, lam_max=50.0) == 50.0


def test_step_cost_is_the_margin_to_the_limit():
    assert step_cost(990.0, 1000.0, 0.98) == pytest.approx(0.5)
    assert step_cost(1000.0, 1000.0, 0.98) == pytest.approx(1.0)
    assert step_cost(1400.0, 1000.0, 0.98) == 1.0  # held at 1 past the limit
    assert step_cost(1600.0, 1000.0, 0.98, failed=True, failure_cost=100.0) == 101.0
    assert step_cost(970.0, 1000.0, 0.98) == 0.0
    assert step_cost(None, 1000.0, 0.98) == 0.0 and step_cost(990.0, None, 0.98) == 0.0


def _hp(**kw) -> dict:
    hp = {
        "n_envs": 2,
        "n_timesteps": 128,
        "policy": "MlpPolicy",
        "n_steps": 32,
        "batch_size": 32,
        "n_epochs": 1,
        "normalize": False,
        "policy_kwargs": "dict(net_arch=[16, 16])",
        "env_kwargs": SHORT,
        "env_wrapper": [{"agents.wrappers.DelayAwareObservation": {"n_commands": 18}}],
    }
    hp.update(kw)
    return hp


class _ScaleTemperatureInfo(gym.Wrapper):
    """Scales the true peak temperature in ``info`` (the cost's input) and nothing else."""

    def __init__(self, env, factor):
        super().__init__(env)
        self.factor = factor

    def step(self, a):
        obs, r, te, tr, info = self.env.step(a)
        info = dict(info, T_peak_step_K=info["T_peak_step_K"] * self.factor)
        return obs, r, te, tr, info


def _one_rollout(factor: float):
    """One rollout and update of a PPOLagrangian whose cost input is scaled by ``factor``; (model, the
    observations the policy was given in the rollout)."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.wrappers import DelayAwareObservation

    def make():
        env = gym.make(TASK, overrides={"launch.t_final_s": 50.0}, control_interval_s=5.0)
        return DelayAwareObservation(_ScaleTemperatureInfo(env, factor), n_commands=18)

    model = PPOLagrangian(
        "MlpPolicy", DummyVecEnv([make, make]), n_steps=32, batch_size=32, n_epochs=1, cost_margin=0.0,
        cost_limit=0.0, seed=5, policy_kwargs={"net_arch": [16, 16]},
    )
    model.learn(64)  # 2 envs x 32 steps: one rollout, one update
    return model, model.rollout_buffer.observations.copy()


def test_the_policy_never_sees_the_cost():
    """A temperature in ``info`` scaled by 1/2 halves the costs (below the limit), lowers the multiplier, and
    changes not one input of the policy."""
    m1, obs1 = _one_rollout(1.0)
    m05, obs05 = _one_rollout(0.5)
    assert m1.observation_space == m05.observation_space == m1.env.observation_space  # the env's input, nothing added
    c1, c05 = np.stack(m1._cost_recorder.costs), np.stack(m05._cost_recorder.costs)
    below = c1 < 1.0
    assert below.any()
    np.testing.assert_allclose(c05[below], 0.5 * c1[below], rtol=1e-12)
    assert m1.lagrangian_multiplier > m05.lagrangian_multiplier > 0.0
    np.testing.assert_array_equal(obs1, obs05)


def test_train_runs_it_from_yaml_logs_lambda_and_the_run_acts_on_the_ground_view(tmp_path):
    from agents.controllers.ground import run_ground_episode
    from agents.controllers.learned import LearnedPolicy

    agents = {"algo": "ppo_lagrangian", "eval_freq": 64, "n_eval_episodes": 1}
    cfg = {TASK: _hp(cost_limit=0.0, cost_margin=0.0, lagrangian_lr=0.5), "agents": agents}
    run = train(cfg, out=tmp_path / "lag_s0", progress_bar=False, verbose=0)
    meta = json.loads((run / "meta.json").read_text())
    assert meta["algo"] == "ppo_lagrangian" and meta["status"] == "finished"
    rows = list(csv.DictReader(open(run / "progress.csv")))
    lams = [float(r["lagrangian/lambda"]) for r in rows if r.get("lagrangian/lambda")]
    assert lams and lams[-1] > 0.0  # every step costs (margin 0, budget 0): the multiplier rose
    # the loaded run (without unpickling) rebuilds the delay-aware input from the ground view alone and
    # acts as the model acts on the training wrapper's input
    pol = LearnedPolicy(run)
    assert pol.algo == "ppo_lagrangian"
    env = gym.make(TASK, overrides={"launch.t_final_s": 50.0}, control_interval_s=5.0)
    actions = []
    orig = pol.act

    def act(view):
        a = orig(view)
        actions.append(a)
        return a

    pol.act = act
    run_ground_episode(env, pol, 10_000, TASK)
    from agents.wrappers import DelayAwareObservation

    wrapped = DelayAwareObservation(env, n_commands=18)
    obs, _ = wrapped.reset(seed=10_000)
    for a_run in actions:
        a, _ = pol.model.predict(obs, deterministic=True)
        np.testing.assert_array_equal(np.clip(a, -1, 1).astype(np.float32), a_run)
        obs, _, te, tr, _ = wrapped.step(a_run)
        if te or tr:
            break


CONFIGS = [
    "delayed_raw",
    "delayed_frame_stack",
    "delayed_delay_aware",
    "delayed_delay_aware_lambda5",
    "delayed_warm_start",
    "delayed_warm_start_quiet_cutoff",
    "delayed_warm_start_no_constraint",
]


@pytest.mark.parametrize("name", CONFIGS)
def test_the_shipped_configs_parse_and_differ_only_in_the_input_and_start(name):
    from pathlib import Path

    import yaml

    from agents.train import load_warm_start
    from agents.train_config import load_config

    root = Path(__file__).resolve().parents[2] / "configs" / "ppo_lagrangian"
    env_id, hp, agent = load_config(root / f"{name}.yaml")
    assert env_id == TASK and agent["algo"] == "ppo_lagrangian"
    assert (load_warm_start(root / f"{name}.yaml", "ppo_lagrangian") is not None) == name.startswith("delayed_warm_start")
    base = yaml.safe_load((root / "delayed_delay_aware.yaml").read_text())[TASK]
    mine = yaml.safe_load((root / f"{name}.yaml").read_text())[TASK]
    differ = {k for k in base.keys() | mine.keys() if base.get(k) != mine.get(k)}
    allowed = {
        "delayed_raw": {"env_wrapper"},
        "delayed_frame_stack": {"env_wrapper"},
        "delayed_delay_aware_lambda5": {"lagrangian_lr", "lagrangian_max"},
        "delayed_warm_start": {"normalize"},
        "delayed_warm_start_quiet_cutoff": {"normalize", "lagrangian_lr", "lagrangian_max"},
        "delayed_warm_start_no_constraint": {"normalize", "lagrangian_lr", "lagrangian_max"},
    }
    assert differ <= allowed.get(name, set())
