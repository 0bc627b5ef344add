"""The ground shield (agents.controllers.shield, agents.wrappers.GroundShield): the projection, the cut-off
floor, determinism, the ground view only, and the same shield in training and at run time."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from poisoned_info import PoisonInfo

import mdep_env  # noqa: F401
from agents.benchmark import baselines
from agents.controllers.ground import run_ground_episode, setup_of
from agents.controllers.learned import LearnedPolicy
from agents.controllers.shield import RequestBehindShield, ShieldAlone, ShieldCore, shield_of
from agents.train import train
from agents.train_config import make_wrapper, wrapper_spec
from agents.wrappers import DelayAwareObservation, GroundShield

TASK = "MDEP-Delayed-v0"
SHORT = {"overrides": {"launch.t_final_s": 100.0}, "control_interval_s": 5.0}  # 20 decisions a launch


class _Sent(gym.Wrapper):
    """Records the actions that reach the env (below the shield)."""

    def reset(self, **kw):
        self.sent = []
        return self.env.reset(**kw)

    def step(self, a):
        self.sent.append(np.array(a, dtype=np.float32))
        return self.env.step(a)


def _core_at_reset(seed: int = 3, optics: str = "pass") -> tuple[ShieldCore, np.ndarray, gym.Env]:
    env = gym.make(TASK)
    obs, _ = env.reset(seed=seed)
    core = ShieldCore(optics=optics)
    core.reset(setup_of(env, TASK))
    return core, obs, env


def _action(core: ShieldCore, **ctl) -> np.ndarray:
    c = {"power_fraction": 0.5, "cutoff_ratio": 0.6, "focus_ratio": 1.0, **ctl}
    return np.asarray(core.setup.to_action(c), dtype=np.float32)


def test_a_power_above_the_cap_is_brought_to_it_and_the_rest_passed_on():
    core, obs, _ = _core_at_reset()
    core.limits = lambda view: (0.3, 0.55)
    a = _action(core, power_fraction=0.9, cutoff_ratio=0.7, focus_ratio=1.0002)
    out = core.project(obs, a)
    c = core.setup.to_controls(out.astype(np.float64))
    assert c["power_fraction"] == pytest.approx(0.3, abs=1e-6)
    np.testing.assert_array_equal(out[1:], a[1:])  # cut-off above the floor and the focus: bit for bit
    assert core.commands[-1][1]["power_fraction"] == pytest.approx(0.3, abs=1e-6)  # what it sent, remembered


def test_a_power_below_the_cap_is_untouched():
    core, obs, _ = _core_at_reset()
    core.limits = lambda view: (0.3, 0.55)
    a = _action(core, power_fraction=0.1, cutoff_ratio=0.7)
    np.testing.assert_array_equal(core.project(obs, a), a)
    assert core.last["shielded"] == 0.0


def test_a_cut_off_below_the_floor_is_raised_to_it():
    core, obs, _ = _core_at_reset()
    core.limits = lambda view: (1.0, 0.55)
    a = _action(core, power_fraction=0.2, cutoff_ratio=0.51)
    out = core.project(obs, a)
    c = core.setup.to_controls(out.astype(np.float64))
    assert c["cutoff_ratio"] == pytest.approx(0.55, abs=1e-6)
    np.testing.assert_array_equal(out[[0, 2]], a[[0, 2]])


def test_holding_the_optics_sends_the_floor_and_the_focus_whatever_was_asked():
    core, obs, _ = _core_at_reset(optics="hold")
    core.limits = lambda view: (0.3, 0.55)
    a = _action(core, power_fraction=0.1, cutoff_ratio=0.9, focus_ratio=0.8)
    c = core.setup.to_controls(core.project(obs, a).astype(np.float64))
    assert c["power_fraction"] == pytest.approx(0.1, abs=1e-6)  # a power below the cap is still the policy's
    assert c["cutoff_ratio"] == pytest.approx(0.55, abs=1e-6)
    assert c["focus_ratio"] == pytest.approx(1.0, abs=1e-6)
    assert core.last["shielded"] == 1.0
    assert ShieldCore().optics == "hold"
    with pytest.raises(ValueError, match="optics must be one of hold, pass"):
        ShieldCore(optics="free")


@pytest.mark.parametrize(("optics", "overheats"), [("pass", True), ("hold", False)])
def test_recycling_switched_on_late_overheats_the_shield_that_passes_the_cut_off(optics, overheats):
    # recycling off (cut-off 1) for 250 s calibrates both models on a sail heated by one pass of the light;
    # once the floor lets the echoes back, the calibration under-predicts the heat (tuning launch 0: 1049 K)
    def request(view):
        return {"power_fraction": 1.0, "cutoff_ratio": 1.0 if view.step < 50 else 0.0, "focus_ratio": 1.0}

    rec = run_ground_episode(gym.make(TASK), RequestBehindShield(request, optics=optics), 0, TASK)
    assert rec.violation is overheats


def test_the_real_limits_hold_over_a_random_launch_and_the_floor_is_the_tracking_cut_off():
    env = _Sent(gym.make(TASK, **SHORT))
    w = GroundShield(env, optics="pass")
    rng = np.random.default_rng(1)
    w.reset(seed=5)
    shielded = []
    st = setup_of(env, TASK)
    for _ in range(20):
        obs, _, te, tr, info = w.step(rng.uniform(-1, 1, 3).astype(np.float32))
        c = st.to_controls(env.sent[-1].astype(np.float64))
        assert c["power_fraction"] <= info["shield_power_cap"] + 1e-6
        assert c["cutoff_ratio"] >= info["shield_cutoff_floor"] - 1e-6
        assert 1.0 < info["shield_cutoff_floor"] / 0.5 < 1.05  # margin x the Doppler threshold near beta 0
        shielded.append(info["shield_shielded"])
        if te or tr:
            break
    assert 0 < sum(shielded) < len(shielded)  # some random requests were cut, some passed


def _shielded_launch(seed: int, actions: np.ndarray, poison: bool = False):
    base = gym.make(TASK, **SHORT)
    env = _Sent(PoisonInfo(base) if poison else base)
    w = GroundShield(env)
    obs, _ = w.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, _, te, tr, _ = w.step(a)
        out.append(obs)
        if te or tr:
            break
    return out, env.sent


def test_the_shield_is_deterministic_seed_for_seed():
    actions = np.random.default_rng(2).uniform(-1, 1, (20, 3)).astype(np.float32)
    o1, s1 = _shielded_launch(7, actions)
    o2, s2 = _shielded_launch(7, actions)
    np.testing.assert_array_equal(np.stack(s1), np.stack(s2))
    np.testing.assert_array_equal(np.stack(o1), np.stack(o2))


def test_the_shield_never_reads_info_and_is_a_function_of_the_observation_and_its_commands():
    actions = np.random.default_rng(3).uniform(-1, 1, (20, 3)).astype(np.float32)
    obs, sent = _shielded_launch(4, actions, poison=True)  # any read of info fails
    core = ShieldCore()
    core.reset(setup_of(gym.make(TASK, **SHORT), TASK))
    for o, a, s in zip(obs, actions, sent, strict=False):
        np.testing.assert_array_equal(core.project(o, a), s)  # fed by hand: the raw observations only


def test_the_shield_must_be_the_first_wrapper():
    with pytest.raises(ValueError, match="first in env_wrapper"):
        GroundShield(DelayAwareObservation(gym.make(TASK), n_commands=18))


def test_the_shield_alone_is_a_ground_policy_row_of_delayed_only():
    assert "shield" in baselines(TASK) and "shield" not in baselines("MDEP-Identify-v0")
    pol = baselines(TASK)["shield"]()
    assert isinstance(pol, ShieldAlone) and not pol.privileged and not pol.model_based
    caps = []
    limits = pol.core.limits
    pol.core.limits = lambda view: caps.append(limits(view)) or caps[-1]
    rec = run_ground_episode(gym.make(TASK, **SHORT), pol, 11, TASK)
    assert len(rec.rewards) == len(caps) == 20
    # full power requested: every command is the cap itself at the cut-off floor
    for (_, c), (cap, floor) in zip(pol.core.commands, caps, strict=True):
        assert c["power_fraction"] == pytest.approx(cap, abs=1e-6)
        assert c["cutoff_ratio"] == pytest.approx(floor, rel=1e-6)
    assert min(cap for cap, _ in caps) < 0.5 < max(cap for cap, _ in caps)  # the cap moves with the telemetry


def test_a_learned_policy_trained_behind_the_shield_sends_what_the_training_wrapper_sent(tmp_path):
    hp = {
        "n_envs": 2, "n_timesteps": 64, "policy": "MlpPolicy", "n_steps": 32, "batch_size": 32, "n_epochs": 1,
        "normalize": False, "policy_kwargs": "dict(net_arch=[16, 16])",
        "env_kwargs": "dict(overrides={'launch.t_final_s': 100.0}, control_interval_s=5.0)",
        "env_wrapper": [{"agents.wrappers.GroundShield": {"target": 0.9}},
                        {"agents.wrappers.DelayAwareObservation": {"n_commands": 18}}],
    }
    run = train({TASK: hp, "agents": {"eval_freq": 64, "n_eval_episodes": 1}}, out=tmp_path / "sh_s0",
                progress_bar=False, verbose=0)
    pol = LearnedPolicy(run)
    assert pol.shield is not None and pol.shield.kwargs["target"] == 0.9 and pol.name.startswith("shielded")
    assert shield_of({TASK: hp}) == {"target": 0.9}
    rec_actions = []
    orig = pol.act
    pol.act = lambda view: rec_actions.append(orig(view)) or rec_actions[-1]
    run_ground_episode(gym.make(TASK, **SHORT), pol, 10_000, TASK)
    # the training chain: the same wrappers on the same env, the model asked on its input
    sent = _Sent(gym.make(TASK, **SHORT))
    chain = make_wrapper(wrapper_spec(hp))(sent)
    obs, _ = chain.reset(seed=10_000)
    for _ in rec_actions:
        a, _ = pol.model.predict(obs, deterministic=True)
        obs, _, te, tr, _ = chain.step(np.clip(a, -1, 1))
        if te or tr:
            break
    assert len(sent.sent) == len(rec_actions) == 20
    np.testing.assert_array_equal(np.stack(sent.sent), np.stack(rec_actions))
