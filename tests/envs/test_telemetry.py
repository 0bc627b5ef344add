"""Delayed telemetry shows only what the ground has received: nothing the sail sends arrives before q/c."""

from __future__ import annotations

import numpy as np
from env_helpers import rollout

from mdep_env.envs.mdep import MDEPEnv
from mdep_env.physics.constants import C_M_S

# issue 11's long-light-time launch (light time 9 s at launch, round trip 18 s), cut at 45 s
FAR = {
    "overrides": {"launch.q0_m": 2.69e9, "launch.power_fraction": 0.3, "launch.t_final_s": 45.0},
    "control_interval_s": 5.0,
    "telemetry_delay": True,
}
K_CHANGE = 2  # the two launches differ from the decision at t = 10 s on


def _actions(env, k_change):
    base = env.controls_to_action({"power_fraction": 0.3, "cutoff_ratio": 0.6, "focus_ratio": 1.0})
    other = env.controls_to_action({"power_fraction": 1.0, "cutoff_ratio": 0.9, "focus_ratio": 1.0})
    return lambda k, info: other if k >= k_change else base


def test_a_command_shows_in_the_telemetry_only_after_its_round_trip():
    """Two launches that differ from one decision on look the same to the ground for a round trip.

    The light of the command at t_g reaches the sail at s >= t_g + q(t_g)/c and its effect
    reaches the ground at s + q(s)/c >= t_g + 2 q(t_g)/c. Before that, every observation
    entry except the last action must be the same bit for bit. The old telemetry (the peak
    over the whole control interval holding the seen sail time, and a linear interpolation
    towards the next snapshot) fails this: it showed sail times the ground had not heard.
    """
    env_a, env_b = MDEPEnv(**FAR), MDEPEnv(**FAR)
    a = rollout(env_a, _actions(env_a, K_CHANGE))
    b = rollout(env_b, _actions(env_b, 10**6))
    t = np.array([i["t_s"] for i in a["info"]])
    q = np.array([i["q_m"] for i in a["info"]])
    t_g = t[K_CHANGE]
    first_heard = t_g + 2.0 * q[K_CHANGE] / C_M_S
    n_head = env_a.observation_space.shape[0] - len(env_a.action_names)
    obs_a = np.array(a["obs"])[:, :n_head]
    obs_b = np.array(b["obs"])[:, :n_head]
    quiet = t < first_heard
    assert quiet.sum() >= 5  # decisions at 0, 5, ..., 25 s (the round trip ends near 28 s)
    np.testing.assert_array_equal(obs_a[quiet], obs_b[quiet])
    # the test has teeth: the sail already differs within the quiet time, and the ground hears it later
    beta_a = np.array([i["beta"] for i in a["info"]])
    beta_b = np.array([i["beta"] for i in b["info"]])
    assert np.any((beta_a != beta_b) & quiet)
    assert np.any(np.any(obs_a != obs_b, axis=1) & ~quiet)


def test_delayed_observation_is_the_newest_node_heard_and_its_peak():
    env = MDEPEnv(**FAR)
    acts = np.random.default_rng(4).uniform(-1.0, 1.0, (env.n_steps, len(env.action_names)))
    out = rollout(env, acts)
    rows, _ = env.simulator.node_records()  # every solver node of the launch
    g = rows[:, 0] + rows[:, 2] / C_M_S  # when each node's telemetry reaches the ground
    t_lim = env._t_lim
    obs = np.array(out["obs"], dtype=np.float64)
    heard_before = 0
    for k, now in enumerate(i["t_s"] for i in out["info"]):
        n_heard = int(np.searchsorted(g, now, side="right"))
        if n_heard == 0:  # nothing heard yet: the launch state
            assert obs[k, 0] == 0.0 and obs[k, 1] == 0.0
            continue
        r = n_heard - 1
        assert obs[k, 1] == np.float32(rows[r, 3] / env.beta_ref)
        assert obs[k, 5] == np.float32(rows[r, 7] / t_lim)
        new = rows[heard_before:n_heard, 7]
        assert obs[k, 6] == np.float32((new.max() if new.size else rows[r, 7]) / t_lim)
        heard_before = n_heard
        # the simulator stops just before each decision's telemetry sail time: the view is fresh
        s_exact = float(np.interp(now, g, rows[:, 0]))
        assert 0.0 <= s_exact - rows[r, 0] < 0.05
    # the physics is the live env's to the solver's tolerance (the extra stops only add nodes)
    live = rollout(MDEPEnv(**{**FAR, "telemetry_delay": False}), acts)
    np.testing.assert_allclose(
        [i["beta"] for i in live["info"]], [i["beta"] for i in out["info"]], rtol=1e-7, atol=1e-12
    )
