"""What the env's numbers mean: latency, reward identity, penalty, termination, telemetry, spectrum."""

from __future__ import annotations

import math

import numpy as np
import pytest
from env_helpers import make_short, rollout

from mdep_env.envs.mdep import MDEPEnv
from mdep_env.physics.constants import C_M_S

# a far launch: light time ~10 s, 1 s control intervals
FAR = {
    "overrides": {"launch.q0_m": 3.0e9, "launch.t_final_s": 30.0},
    "control_interval_s": 1.0,
    "info_ledger": "step",
}


def _act(env, power=1.0, cutoff=0.6, focus=1.0):
    return env.controls_to_action({"power_fraction": power, "cutoff_ratio": cutoff, "focus_ratio": focus})


def test_laser_cut_reaches_the_sail_only_after_the_light_time():
    env = MDEPEnv(**FAR)
    k_cut = 5
    full = rollout(env, lambda k, i: _act(env, 1.0))
    cut = rollout(env, lambda k, i: _act(env, 1.0 if k < k_cut else 0.0))
    t = np.array([i["t_s"] for i in full["info"]])
    f_full = np.array([i["force_N"] for i in full["info"]])
    f_cut = np.array([i["force_N"] for i in cut["info"]])
    beta_full = np.array([i["beta"] for i in full["info"]])
    beta_cut = np.array([i["beta"] for i in cut["info"]])
    t_g = cut["info"][k_cut]["t_s"]  # the ground time of the cut (present lab time at the ground)
    # the light that left the array at t_g reaches the sail at t with t - q(t)/c = t_g
    q = np.array([i["q_m"] for i in full["info"]])
    arrival = float(np.interp(t_g, t - q / C_M_S, t))
    assert 14.0 < arrival < 16.0
    before = t < arrival - 1e-6
    after = (t > arrival + 1e-6) & (t < 2 * 3.0e9 / C_M_S - 0.5)  # before the first recycled light
    assert before.sum() >= 14 and after.sum() >= 3
    # until the cut arrives the sail cannot tell: same trajectory, same acceleration
    np.testing.assert_allclose(f_cut[before], f_full[before], rtol=1e-12)
    np.testing.assert_allclose(beta_cut[before], beta_full[before], rtol=1e-12)
    # afterwards no light is on the sail: no force, beta frozen
    assert np.all(f_full[after] > 0) and np.all(f_cut[after] == 0.0)
    assert np.all(np.diff(beta_cut[after]) == 0.0) and np.all(np.diff(beta_full[after]) > 0)
    # the laser energy emitted at the ground stops growing at once
    e_cut = [i["ledger"]["emitted_J"] for i in cut["info"]]
    e_full = [i["ledger"]["emitted_J"] for i in full["info"]]
    assert e_cut[k_cut + 1] == pytest.approx(e_cut[k_cut], rel=1e-12)
    assert e_full[k_cut + 1] > e_full[k_cut] * 1.01


def test_cutoff_change_acts_on_light_at_the_ground_mirror():
    env = MDEPEnv(overrides={"launch.q0_m": 3.0e9, "launch.t_final_s": 45.0}, control_interval_s=1.0)
    k_cut = 25  # the first recycled light is back at M_DE from ~10 s and at the sail from ~20 s
    base = rollout(env, lambda k, i: _act(env, 1.0, 0.6))
    kill = rollout(env, lambda k, i: _act(env, 1.0, 0.6 if k < k_cut else 1.0))  # w_c = w_L: no recycling
    t = np.array([i["t_s"] for i in base["info"]])
    q = np.array([i["q_m"] for i in base["info"]])
    t_g = kill["info"][k_cut]["t_s"]
    arrival = float(np.interp(t_g, t - q / C_M_S, t))  # M_DE -> sail takes q/c
    f_base = np.array([i["force_N"] for i in base["info"]])
    f_kill = np.array([i["force_N"] for i in kill["info"]])
    before = t < arrival - 1e-6
    after = t > arrival + 1e-6
    np.testing.assert_allclose(f_kill[before], f_base[before], rtol=1e-12)
    # after the arrival only the direct beam pushes: about half the force of direct + first recycled
    assert np.all(f_kill[after] < 0.7 * f_base[after])


def test_reward_of_a_safe_episode_is_the_scaled_final_delta_v():
    env = MDEPEnv()  # the whole default launch, at a safe constant protocol
    out = rollout(env, lambda k, i: _act(env, 0.6, 0.6))
    assert out["trunc"][-1] and not any(out["term"])
    assert not any(i["overheated"] for i in out["info"][1:])
    final = out["info"][-1]
    assert final["t_s"] == pytest.approx(500.0, rel=1e-12)
    assert sum(out["rew"]) == pytest.approx(env.reward_scale * final["delta_v_over_c"], rel=1e-12)
    assert env.reward_scale == pytest.approx(1.0 / env.beta_ref)
    assert 1.0 < sum(out["rew"]) < 3.0  # of order one
    assert len(out["rew"]) == env.n_steps == 100


def test_reward_identity_holds_with_telemetry_delay_and_odd_intervals():
    env = make_short(telemetry_delay=True, control_interval_s=7.0)  # 50 s in 8 steps, the last 1 s
    out = rollout(env, lambda k, i: _act(env, 0.5, 0.6))
    assert len(out["rew"]) == 8 and out["trunc"][-1]
    assert out["info"][-1]["t_s"] == pytest.approx(50.0, rel=1e-12)
    assert sum(out["rew"]) == pytest.approx(env.reward_scale * out["info"][-1]["beta"], rel=1e-12)


def test_thermal_penalty_fires_above_the_limit_and_scales():
    runs = {}
    for pen in (1.0, 3.0):
        env = make_short(thermal_penalty=pen)
        runs[pen] = rollout(
            env, lambda k, i, env=env: _act(env, 1.0, 0.6)
        )  # in-band heat peaks ~1096 K early
    out = runs[1.0]
    hot = [i for i in out["info"][1:] if i["overheated"]]
    assert hot, "full power should pass the 1000 K limit in the first seconds"
    assert not any(out["term"])
    for r, i in zip(out["rew"], out["info"][1:], strict=True):
        terms = i["reward_terms"]
        assert r == pytest.approx(sum(terms.values()), rel=1e-12, abs=1e-15)
        excess = max(0.0, i["T_peak_step_K"] / 1000.0 - 1.0)
        assert terms["thermal"] == pytest.approx(-excess, rel=1e-12, abs=0)
        assert (terms["thermal"] < 0) == i["overheated"]
    th1 = np.array([i["reward_terms"]["thermal"] for i in runs[1.0]["info"][1:]])
    th3 = np.array([i["reward_terms"]["thermal"] for i in runs[3.0]["info"][1:]])
    np.testing.assert_allclose(th3, 3.0 * th1, rtol=1e-12)
    assert sum(out["rew"]) < env.reward_scale * out["info"][-1]["beta"]


def test_full_power_at_the_seed_cutoff_overheats_and_terminates():
    env = MDEPEnv(failure_penalty=5.0)
    out = rollout(env, lambda k, i: _act(env, 1.0, 0.5))
    last = out["info"][-1]
    assert out["term"][-1] and not out["trunc"][-1]
    assert last["failed"] and last["T_peak_step_K"] > last["T_failure_K"] == 1500.0
    assert last["t_s"] < 60.0  # the redshifted light returned below the sail's band within a minute
    assert last["reward_terms"]["failure"] == -5.0
    assert all(i["reward_terms"]["failure"] == 0.0 and not i["failed"] for i in out["info"][1:-1])


def test_energy_cost_is_the_laser_energy_of_the_step():
    env = make_short(energy_cost=2.0)
    out = rollout(env, lambda k, i: _act(env, 0.25 + 0.05 * k, 0.6))
    for k, i in enumerate(out["info"][1:]):
        expect = -2.0 * (0.25 + 0.05 * k) * 5.0 / 50.0
        assert i["reward_terms"]["energy"] == pytest.approx(expect, rel=1e-9)


def test_telemetry_delay_shows_the_sail_as_seen_from_the_ground():
    live = MDEPEnv(**FAR)
    late = MDEPEnv(**FAR, telemetry_delay=True)
    acts = lambda k, i: _act(live, 1.0 if k < 12 else 0.3)  # noqa: E731
    a = rollout(live, acts)
    b = rollout(late, acts)
    t = np.array([i["t_s"] for i in a["info"]])
    q = np.array([i["q_m"] for i in a["info"]])
    beta = np.array([i["beta"] for i in a["info"]])
    g = t + q / C_M_S  # when the light of each snapshot reaches the ground
    # the physics is the same (the delayed env's extra solver stops change it at the tolerance)
    np.testing.assert_allclose([i["beta"] for i in b["info"]], beta, rtol=1e-8)
    obs_b = np.array(b["obs"], dtype=np.float64)
    seen_beta = obs_b[:, 1] * late.beta_ref
    seen_q = np.exp(obs_b[:, 0] / late._lq) * late.scenario.launch.q0_m
    # the ground sees the sail state whose light reaches it now (interpolated here between the
    # 1 s snapshots), at most ~10 ms of sail time old and never newer
    expect_beta = np.interp(t, g, beta, left=0.0)
    stale_beta = np.interp(t - 0.01, g, beta, left=0.0)
    assert np.all(seen_beta <= expect_beta * (1 + 2e-6) + 1e-12)
    assert np.all(seen_beta >= stale_beta * (1 - 2e-6))
    np.testing.assert_allclose(seen_beta, expect_beta, rtol=2e-3, atol=1e-9)
    np.testing.assert_allclose(seen_q, np.interp(t, g, q, left=q[0]), rtol=2e-6)
    assert np.all(seen_beta[t <= g[0]] == 0.0)  # nothing heard from the sail before q0/c
    assert np.all(seen_beta[1:] < beta[1:])  # the ground sees the past
    # the ground clock and the last action are not delayed
    np.testing.assert_array_equal(obs_b[:, 3], np.array(a["obs"])[:, 3])
    np.testing.assert_array_equal(obs_b[:, -3:], np.array(a["obs"])[:, -3:])


def test_spectrum_bins_hold_the_power_at_the_sail():
    env = make_short(spectrum_bins=16)
    out = rollout(env, lambda k, i: _act(env, 0.5, 0.4))
    nb = 16
    for obs, info in zip(out["obs"][1:], out["info"][1:], strict=True):
        spec = obs[9 : 9 + nb].astype(np.float64)
        assert spec.sum() == pytest.approx(float(obs[7]), rel=1e-5)
        assert spec.sum() * env._p_max == pytest.approx(info["power_W"], rel=1e-5)
    # with the cut-off at 0.4 w_L, recycled light spreads over several bins below w_L
    assert np.count_nonzero(out["obs"][-1][9 : 9 + nb]) >= 3


def test_first_observation_is_the_sail_at_rest():
    env = make_short()
    obs, info = env.reset(seed=0)
    assert obs[0] == 0.0 and obs[1] == 0.0 and obs[3] == 0.0
    assert obs[4] == pytest.approx(3.5e7 / C_M_S / 5.0, rel=1e-6)
    assert obs[7] == pytest.approx(0.1, rel=1e-6)  # P0 of P_max = 10 P0
    np.testing.assert_allclose(obs[-3:], env.controls_to_action(info["controls"]), rtol=1e-6)
    assert math.isclose(info["power_W"], 5e10)
