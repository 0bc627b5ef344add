"""DAgger students (agents.distill): a loadable run folder, no ``info`` reaching the student, the seed guard."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401
from agents.controllers.ground import run_ground_episode
from agents.controllers.learned import FrameHistory, LearnedPolicy
from agents.distill import Student, check_seed_range, distill, load_distill_config, main, make_teacher
from agents.train_config import ConfigError

TASK = "MDEP-Delayed-v0"


def _config(**distill_kw) -> dict:
    d = {"teacher": "thermostat", "iterations": 2, "episodes_per_iteration": 1, "epochs": 2, "episode_seeds": [100, 999]}
    d.update(distill_kw)
    return {
        TASK: {
            "n_envs": 1,
            "policy": "MlpPolicy",
            "normalize": "dict(norm_obs=True, norm_reward=False)",
            "policy_kwargs": "dict(net_arch=dict(pi=[16], vf=[16]))",
            "env_wrapper": [{"gymnasium.wrappers.FrameStackObservation": {"stack_size": 3, "padding_type": "zero"}}],
        },
        "distill": d,
    }


class Recorder(gym.Wrapper):
    """Keeps the last raw observation (what the ground view's ``obs`` is)."""

    def reset(self, **kw):
        self.last, info = self.env.reset(**kw)
        return self.last, info

    def step(self, action):
        self.last, *rest = self.env.step(action)
        return (self.last, *rest)


@pytest.mark.parametrize("padding", ["zero", "reset"])
def test_frame_history_is_what_the_wrapper_stacks(padding):
    rec = Recorder(gym.make(TASK))
    env = gym.wrappers.FrameStackObservation(rec, 3, padding_type=padding)
    hist = FrameHistory(3, padding)
    stacked, _ = env.reset(seed=3)
    a = env.action_space.sample()
    for _ in range(4):
        np.testing.assert_array_equal(hist.push(rec.last), stacked)
        stacked, *_ = env.step(a)


def test_tiny_distillation_gives_a_folder_the_benchmark_loads(tmp_path):
    from agents.benchmark import _training_runs

    run = distill(_config(), tmp_path / "runs" / "student_tiny_s0", seed=0, verbose=False)
    for f in ("model.zip", "vecnormalize.npz", "config.yaml", "meta.json", "dataset.npz"):
        assert (run / f).exists(), f
    meta = json.loads((run / "meta.json").read_text())
    assert meta["algo"] == "ppo" and meta["env_id"] == TASK and meta["timesteps"] == 200
    assert all(100 <= s <= 999 for s in meta["episode_seeds"]) and len(set(meta["episode_seeds"])) == 2
    assert meta["iterations"][1]["student_decisions"] > 0, "iteration 1 executes the student's actions too"
    assert _training_runs(tmp_path / "runs", TASK) == {"student_tiny": [run]}

    pol = LearnedPolicy(run)
    assert pol.stack == 3
    rec = run_ground_episode(gym.make(TASK), pol, 1000, TASK)
    assert len(rec.rewards) == 100 and math.isfinite(rec.delta_v_over_c)
    # the loaded policy acts as the student did in training, on the same input
    data = np.load(run / "dataset.npz")
    from agents.artifacts import NormalizationStats

    student = Student(pol.model, NormalizationStats.load(run / "vecnormalize.npz"))
    x = data["inputs"][57]
    assert x.shape == (3, 20)
    a = student.act(x)
    assert a.shape == (3,) and np.all(np.abs(a) <= 1.0)


class PoisonedInfo(gym.Wrapper):
    """Every true-state entry of ``info`` replaced by garbage (the runner's clock ``t_s`` kept)."""

    KEEP = ("t_s", "T_limit_K", "step")

    def _poison(self, info):
        out = {}
        for k, v in info.items():
            if k in self.KEEP:
                out[k] = v
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                out[k] = -1.0e6 - 7.0 * float(v)
            else:
                out[k] = None if k != "parameters" else {"absorptance": 123.0}
        out["delta_v_over_c"] = out.get("delta_v_over_c", 0.0)
        out["beta"] = out.get("beta", 0.0)
        return out

    def reset(self, **kw):
        obs, info = self.env.reset(**kw)
        return obs, self._poison(info)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        return obs, r, term, trunc, self._poison(info)


def test_the_student_never_receives_info(tmp_path):
    # a non-privileged teacher: with info poisoned, the student's inputs, the labels and the
    # trained weights are bit-identical; a student that read info anywhere would differ
    clean = distill(_config(), tmp_path / "clean", seed=1, verbose=False)
    bad = distill(_config(), tmp_path / "bad", seed=1, verbose=False, env_wrappers=[PoisonedInfo])
    a, b = np.load(clean / "dataset.npz"), np.load(bad / "dataset.npz")
    np.testing.assert_array_equal(a["inputs"], b["inputs"])
    np.testing.assert_array_equal(a["labels"], b["labels"])
    pa, pb = LearnedPolicy(clean).model.policy.state_dict(), LearnedPolicy(bad).model.policy.state_dict()
    for k in pa:
        np.testing.assert_array_equal(pa[k].numpy(), pb[k].numpy(), err_msg=k)
    # and the poison reached the runner: the rollout figures (from info) differ
    ma, mb = (json.loads((r / "meta.json").read_text())["iterations"] for r in (clean, bad))
    assert ma[0]["rollout_safe_delta_v_mean"] != mb[0]["rollout_safe_delta_v_mean"]


@pytest.mark.parametrize("lo,hi", [(0, 50), (5, 8), (900, 1000), (1099, 1200), (9000, 10000), (20000, 20010), (7, 7)])
def test_training_seeds_never_touch_tuning_selection_or_held_out(lo, hi):
    with pytest.raises(ConfigError, match="episode_seeds"):
        check_seed_range(lo, hi)


@pytest.mark.parametrize("lo,hi", [(8, 8), (100, 999), (1100, 9999)])
def test_allowed_training_seed_ranges(lo, hi):
    assert check_seed_range(lo, hi) == list(range(lo, hi + 1))


def test_bad_distill_configs_are_one_line_errors(tmp_path, capsys):
    import yaml

    with pytest.raises(ConfigError, match="distill.teacher"):
        load_distill_config(_config(teacher="oracle"))
    with pytest.raises(ConfigError, match="unknown distill keys"):
        load_distill_config(_config(epoch=3))
    with pytest.raises(ConfigError, match="more than the 2 seeds"):
        load_distill_config(_config(episode_seeds=[100, 101], iterations=3))
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(_config(episode_seeds=[1000, 1099])))
    from mdep_env.cli_errors import run_command

    code = run_command(main, "python -m agents.distill", ["--config", str(p), "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "selection seeds (1000-1099)" in err
    assert not (tmp_path / "r").exists()


def test_blind_safe_teacher_plans_for_the_hottest_sail_until_it_has_seen_one():
    from agents.controllers.ground import decode, setup_of
    from agents.controllers.mpc import BlindSafeExactMPC

    task = "MDEP-Identify-v0"
    env = gym.make(task)
    obs, info = env.reset(seed=1001)
    setup = setup_of(env, task)
    t = BlindSafeExactMPC(target=0.93, margin=1.04)
    t.reset(setup)
    t.start(1001, info)
    a = info["parameters"]["absorptance_in_band"]
    ratios, seen = [], []
    commands, t_s = [], 0.0
    for k in range(8):  # the first light reaches the ground's telemetry after ~30 s here
        view = decode(obs, setup, t_s, k, list(commands))
        act = t.act_privileged(view, info)
        ratios.append(t._r)
        seen.append(view.T_seen_K > 100.0 and view.t_seen_s >= setup.control_interval_s)
        commands.append((t_s, setup.to_controls(np.asarray(act, dtype=np.float64))))
        obs, _, _, _, info = env.step(act)
        t_s = float(info["t_s"])
    assert not seen[0] and seen[-1], "the ground sees the lit sail within the first round trip"
    for r, s in zip(ratios, seen, strict=True):
        assert r == pytest.approx(1.0 if s else 1.0e-5 / a)


@pytest.mark.parametrize("w", [1.0, 3.0])
def test_over_weight_fits_the_power_expectile_below_the_mean(w):
    import torch

    from agents.distill import weighted_squared_error

    # two decisions the student cannot tell apart: teacher power (entry 0) -1 and +1 -> constant c
    target = torch.tensor([[-1.0, 0.2, 0.0], [1.0, 0.2, 0.0]])
    grid = np.linspace(-1.0, 1.0, 2001)
    losses = [float(weighted_squared_error(torch.tensor([[c, 0.2, 0.0]] * 2), target, w)) for c in grid]
    best = grid[int(np.argmin(losses))]
    assert best == pytest.approx((1.0 - w) / (1.0 + w), abs=1e-3)  # the 1/(1+w) expectile of {-1, +1}
    # an under-shoot of the power and any error of the other entries cost plain squares
    low = weighted_squared_error(torch.tensor([[-1.5, 0.2, 0.0]]), target[:1], w)
    other = weighted_squared_error(torch.tensor([[-1.0, 0.7, 0.0]]), target[:1], w)
    assert float(low) == pytest.approx(0.25 / 3) and float(other) == pytest.approx(0.25 / 3)


def test_over_weight_below_one_is_refused():
    with pytest.raises(ConfigError, match=r"distill.over_weight = 0.5 must be a number in \[1.0, 1000.0\]"):
        load_distill_config(_config(over_weight=0.5))


def test_the_robust_students_of_delayed_differ_only_in_their_input():
    """configs/distill/delayed_robust_*.yaml: the ablation's warm starts; one teacher and fit, three inputs."""
    names = ("raw", "frame_stack", "delay_aware")
    loaded = {n: load_distill_config(f"configs/distill/delayed_robust_{n}.yaml") for n in names}
    wrappers = {n: hp.pop("env_wrapper", None) for n, (_, hp, _, _) in loaded.items()}
    assert wrappers["raw"] is None
    stack = {"stack_size": 10, "padding_type": "zero"}
    assert wrappers["frame_stack"] == [{"gymnasium.wrappers.FrameStackObservation": stack}]
    assert wrappers["delay_aware"] == [{"agents.wrappers.DelayAwareObservation": {"n_commands": 18}}]
    first = loaded["raw"]
    for env_id, hp, agent, s in loaded.values():
        assert (env_id, hp, agent, s) == first
    env_id, _, _, s = first
    assert env_id == TASK and s.teacher == "robust_mpc" and s.episode_seeds[1] < 1000
    teacher = make_teacher(env_id, s)
    assert (teacher.target, teacher._cut.margin) == (0.93, 1.04)
