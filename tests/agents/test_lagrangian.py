"""PPO-Lagrangian (agents.ppo_lagrangian): the multiplier's update, the cost, and a policy that never sees the cost."""

from __future__ import annotations

import csv
import json

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401
from agents.ppo_lagrangian import PPOLagrangian, step_cost, update_multiplier, update_pid_multiplier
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


def test_step_cost_adds_the_overheat_cost_only_past_the_limit():
    assert step_cost(1000.0, 1000.0, 0.9, overheat_cost=5.0) == pytest.approx(1.0)  # at the limit: not a violation
    assert step_cost(1000.5, 1000.0, 0.9, overheat_cost=5.0) == pytest.approx(6.0)
    assert step_cost(950.0, 1000.0, 0.9, overheat_cost=5.0) == pytest.approx(0.5)
    assert step_cost(1600.0, 1000.0, 0.9, failed=True, failure_cost=50.0, overheat_cost=5.0) == pytest.approx(56.0)


def test_the_pid_multiplier_against_a_hand_computation():
    kp, ki, kd, d = 0.05, 0.002, 0.02, 1.0
    # rollout 1: J_C = 51 (excess 50), no previous cost: I = 0.1, lambda = 2.5 + 0.1
    lam, i = update_pid_multiplier(0.0, None, 51.0, d, kp, ki, kd, 5.0)
    assert (lam, i) == pytest.approx((2.6, 0.1))
    # rollout 2: J_C = 61 (rising by 10): I = 0.1 + 0.12 = 0.22, lambda = 3.0 + 0.22 + 0.2
    lam, i = update_pid_multiplier(i, 51.0, 61.0, d, kp, ki, kd, 5.0)
    assert (lam, i) == pytest.approx((3.42, 0.22))
    # rollout 3: J_C = 0 (falling: no derivative term): I = 0.22 - 0.002, lambda = -0.05 + 0.218
    lam, i = update_pid_multiplier(i, 61.0, 0.0, d, kp, ki, kd, 5.0)
    assert (lam, i) == pytest.approx((0.168, 0.218))
    # the gradient step on the same history: 5 (capped) after rollout 2, 5 - 0.1 after rollout 3
    g = 0.0
    for jc in (51.0, 61.0, 0.0):
        g = update_multiplier(g, jc, d, 0.1, 5.0)
    assert g == pytest.approx(4.9) and g > 25 * lam
    # the integral is kept in [0, lambda_max] (no wind-up), lambda too; at the budget, lambda is the integral
    lam, i = update_pid_multiplier(4.9, None, 1e6, d, kp, ki, kd, 5.0)
    assert lam == 5.0 and i == 5.0
    lam, i = update_pid_multiplier(0.001, None, 0.0, d, kp, ki, kd, 5.0)
    assert lam == 0.0 and i == 0.0
    assert update_pid_multiplier(0.3, 1.0, 1.0, d, kp, ki, kd, 5.0) == pytest.approx((0.3, 0.3))
    # on the relative excess (J_C - d) / (J_C + d): J_C = 19 -> 0.9; J_C = 0 -> -1, as strong the other way
    lam, i = update_pid_multiplier(1.0, None, 19.0, d, 1.0, 0.05, 0.0, 5.0, relative=True)
    assert (lam, i) == pytest.approx((0.9 + 1.045, 1.045))
    lam, i = update_pid_multiplier(i, 19.0, 0.0, d, 1.0, 0.05, 0.0, 5.0, relative=True)
    assert (lam, i) == pytest.approx((0.0, 0.995))  # 0.995 - 1 clipped at 0
    assert update_pid_multiplier(0.5, None, 0.0, 0.0, 1.0, 0.05, 0.0, 5.0, relative=True) == (0.5, 0.5)  # 0 / 0: no excess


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


class _StopAfterTheEnvs(Exception):
    pass


def test_train_seeds_its_launches_below_the_held_out_ones(tmp_path, monkeypatch):
    """The training envs draw launches ``seed + i`` (below 1,000), the evaluation env (EvalCallback: its
    curves and best_model.zip) ``1,000 + seed``, a selection launch; a seed that would reach past the
    training range is a one-line error before anything is built."""
    import agents.train as train_module
    from agents.train import ConfigError

    seen: list[tuple[int, int]] = []
    real = train_module.make_env

    def recording(env_id, n_envs, seed, *args, **kw):
        seen.append((n_envs, seed))
        venv = real(env_id, n_envs, seed, *args, **kw)
        if len(seen) == 2:  # the training env and the evaluation env: nothing else is needed
            venv.close()
            raise _StopAfterTheEnvs
        return venv

    monkeypatch.setattr(train_module, "make_env", recording)
    cfg = {TASK: _hp(), "agents": {"algo": "ppo_lagrangian", "eval_freq": 64, "n_eval_episodes": 1}}
    with pytest.raises(_StopAfterTheEnvs):
        train(cfg, out=tmp_path / "s7", seed=7, progress_bar=False, verbose=0)
    assert seen == [(2, 7), (1, 1007)]
    seen.clear()
    with pytest.raises(_StopAfterTheEnvs):  # the last seed allowed: training launches 998-999
        train(cfg, out=tmp_path / "s998", seed=998, progress_bar=False, verbose=0)
    assert seen == [(2, 998), (1, 1998)]
    seen.clear()
    with pytest.raises(ConfigError, match=r"seed = 999 with n_envs = 2 trains on launches 999-1000; allowed seed <= 998"):
        train(cfg, out=tmp_path / "s999", seed=999, progress_bar=False, verbose=0)
    assert seen == [] and not (tmp_path / "s999" / "meta.json").exists()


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


def test_a_pid_run_trains_from_yaml_and_its_multiplier_state_survives_saving(tmp_path):
    from agents.artifacts import load_model

    agents = {"algo": "ppo_lagrangian", "eval_freq": 64, "n_eval_episodes": 1}
    hp = _hp(cost_limit=0.0, cost_margin=0.0, pid_kp=0.1, pid_ki=0.05, pid_kd=0.0, overheat_cost=1.0, pid_relative=True,
             action_log_std_init=[-1.0, -4.0, -4.0])
    run = train({TASK: hp, "agents": agents}, out=tmp_path / "pid_s0", progress_bar=False, verbose=0)
    rows = list(csv.DictReader(open(run / "progress.csv")))
    integrals = [float(r["lagrangian/pid_integral"]) for r in rows if r.get("lagrangian/pid_integral")]
    assert integrals and integrals[-1] > 0.0  # every step costs (margin 0, budget 0): the integral rose
    model = load_model(run / "model.zip", "ppo_lagrangian")
    assert model.use_pid and (model.pid_kp, model.pid_ki, model.pid_kd) == (0.1, 0.05, 0.0) and model.pid_relative
    assert model.pid_integral > 0.0 and model.pid_prev_cost is not None and model.overheat_cost == 1.0
    # a fresh model starts from the per-action log-std of the config (SB3's log_std_init is one number)
    # and from the per-action mean of the config in every state (the head's weights start at gain 0.01)
    env = gym.make(TASK, overrides={"launch.t_final_s": 50.0}, control_interval_s=5.0)
    fresh = PPOLagrangian(
        "MlpPolicy", env, action_log_std_init=[-1.0, -4.0, -4.0], action_mean_init=[-0.7, 0.0, 0.0],
        n_steps=32, batch_size=32, seed=3,
    )
    np.testing.assert_allclose(fresh.policy.log_std.detach().numpy(), [-1.0, -4.0, -4.0])
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        a, _ = fresh.predict(obs, deterministic=True)
        np.testing.assert_allclose(a, [-0.7, 0.0, 0.0], atol=0.05)
        obs, *_ = env.step(a)
    with pytest.raises(ValueError, match="action_log_std_init has 2 entries; the action has 3"):
        PPOLagrangian("MlpPolicy", fresh.env, action_log_std_init=[-1.0, -4.0], n_steps=32, batch_size=32)
    with pytest.raises(ValueError, match="action_mean_init has 1 entries; the action has 3"):
        PPOLagrangian("MlpPolicy", fresh.env, action_mean_init=[0.0], n_steps=32, batch_size=32)


CONFIGS = [
    "delayed_raw",
    "delayed_frame_stack",
    "delayed_delay_aware",
    "delayed_delay_aware_lambda5",
    "delayed_warm_start",
    "delayed_warm_start_quiet_cutoff",
    "delayed_warm_start_no_constraint",
    "delayed_pid",
    "delayed_pid_cool_start",
    "delayed_pid_overheat10",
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
        # round 4: the PID multiplier, the batch; and the cool start (initial action mean and log-std)
        "delayed_pid": {"lagrangian_lr", "lagrangian_max", "pid_kp", "pid_ki", "pid_kd", "n_envs", "batch_size"},
        "delayed_pid_cool_start": {
            "lagrangian_lr", "lagrangian_max", "pid_kp", "pid_ki", "pid_kd", "n_envs", "batch_size", "n_steps",
            "policy_kwargs", "action_log_std_init", "action_mean_init", "pid_relative",
        },
        "delayed_pid_overheat10": {
            "lagrangian_lr", "lagrangian_max", "pid_kp", "pid_ki", "pid_kd", "n_envs", "batch_size", "n_steps",
            "policy_kwargs", "action_log_std_init", "action_mean_init", "pid_relative", "overheat_cost",
        },
    }
    assert differ <= allowed.get(name, set())


def test_the_identify_config_is_the_delayed_one_on_identify():
    """configs/ppo_lagrangian/identify_pid_overheat10.yaml runs the Delayed row's config unchanged on Identify."""
    from pathlib import Path

    import yaml

    from agents.train_config import load_config

    root = Path(__file__).resolve().parents[2] / "configs" / "ppo_lagrangian"
    delayed = yaml.safe_load((root / "delayed_pid_overheat10.yaml").read_text())
    identify = yaml.safe_load((root / "identify_pid_overheat10.yaml").read_text())
    assert identify["MDEP-Identify-v0"] == delayed[TASK]
    assert {**identify["agents"], "eval_env": TASK} == delayed["agents"]
    assert identify["agents"]["eval_env"] == "MDEP-Identify-v0"
    env_id, _, agent = load_config(root / "identify_pid_overheat10.yaml")
    assert env_id == "MDEP-Identify-v0" and agent["algo"] == "ppo_lagrangian"
