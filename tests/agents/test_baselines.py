"""Every baseline runs on every registered scenario (short launches); the policies behave as documented."""

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401
from agents.baselines import BASELINES, ConstantProtocol, FeedbackHeuristic, load_cache, make_baseline
from agents.common import cutoff_threshold, run_episode
from agents.controllers.ground import PrivilegedPolicy, decode, setup_of
from mdep_env.envs.registration import ENV_IDS


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
@pytest.mark.parametrize("name", sorted(BASELINES))
def test_every_baseline_runs_on_every_scenario(env_id, name, short_kwargs):
    env = gym.make(env_id, **short_kwargs)
    pol = make_baseline(name)
    rec = run_episode(env, pol, seed=3, env_id=env_id)
    assert len(rec.t_s) >= 2
    assert rec.t_s[-1] == pytest.approx(50.0) or rec.terminated
    assert np.isfinite(rec.delta_v_over_c) and rec.delta_v_over_c > 0
    assert rec.laser_energy_J > 0
    # the action stays in the env's Box (asked as the runner asks: the ground view, and info if privileged)
    obs, info = env.reset(seed=3)
    setup = setup_of(env, env_id)
    pol.reset(setup)
    view = decode(obs, setup, 0.0, 0, [])
    a = pol.act_privileged(view, info) if isinstance(pol, PrivilegedPolicy) else pol.act(view)
    assert env.action_space.contains(a)


def test_cache_holds_the_searched_protocols():
    cache = load_cache()
    bc = cache["best_constant"]
    assert bc["T_peak_K"] < 1000.0 and 0.0 < bc["power_fraction"] <= 1.0
    ol = cache["open_loop"]
    assert len(ol["power"]) == len(ol["edges"]) - 1 == 10
    assert ol["T_peak_K"] < 1000.0 and ol["delta_v_over_c"] > bc["delta_v_over_c"]


def test_seed_protocol_destroys_the_default_sail_quickly():
    env = gym.make("MDEP-v0", overrides={"launch.t_final_s": 50.0}, control_interval_s=5.0)
    rec = run_episode(env, make_baseline("seed"), 0)
    assert rec.terminated and rec.violation and rec.t_s[-1] <= 25.0


def test_constant_protocol_applies_its_controls(short_kwargs):
    env = gym.make("MDEP-v0", **short_kwargs)
    rec = run_episode(env, ConstantProtocol(0.6, 0.6), 0)
    assert np.allclose(rec.power_fraction[1:], 0.6) and np.allclose(rec.cutoff_ratio[1:], 0.6)


def test_feedback_cutoff_tracks_the_threshold(short_kwargs):
    env = gym.make("MDEP-v0", **short_kwargs)
    rec = run_episode(env, FeedbackHeuristic(), 0)
    # cut-off in force in step k (reported at its end) was set from the beta at its start
    for b, c in zip(rec.beta[:-1], rec.cutoff_ratio[1:], strict=True):
        assert c >= cutoff_threshold(b)
    assert not rec.violation
