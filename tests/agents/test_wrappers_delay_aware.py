"""The delay-aware observation: the commands still in flight, from the observation and the agent's own commands only."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from poisoned_info import PoisonInfo

import mdep_env  # noqa: F401
from agents.delay_aware import InFlightCommands, n_features
from agents.wrappers import DelayAwareObservation

N_OBS, NA = 20, 3


def _obs(clock: float, light_time: float) -> np.ndarray:
    o = np.zeros(N_OBS, np.float32)
    o[3], o[4] = clock, light_time  # t / t_F and (q/c) / (0.1 t_F)
    return o


def test_buffer_holds_the_commands_sent_after_t_minus_two_light_times_by_hand():
    # t_F = 500 s, dt = 5 s (0.01 t_F); light time 15.5 s = 0.31 x (0.1 t_F): round trip 31 s.
    # At decision 10 (t = 50 s) the telemetry left the sail at 34.5 s, so the commands sent after
    # t - 2 lt = 19 s are in flight: decisions 4..9 (20, 25, ..., 45 s), leads (t_j - 19 s) / 50 s.
    h = InFlightCommands(8, NA)
    h.reset()
    for k in range(10):
        h.push(_obs(0.01 * k, 0.31))
        h.sent(np.array([0.1 * k, -0.1 * k, 2.0], np.float32))  # 2.0 is clipped to 1 as the env clips it
    x = h.push(_obs(0.10, 0.31))
    assert x.shape == (n_features(N_OBS, NA, 8),)
    np.testing.assert_array_equal(x[:N_OBS], _obs(0.10, 0.31))
    buf = x[N_OBS : N_OBS + 8 * (NA + 1)].reshape(8, NA + 1)
    for slot, j in enumerate(range(9, 3, -1)):  # newest first
        np.testing.assert_allclose(buf[slot, :NA], [0.1 * j, -0.1 * j, 1.0], rtol=1e-6)
        np.testing.assert_allclose(buf[slot, NA], (5.0 * j - 19.0) / 50.0, rtol=1e-5)
    np.testing.assert_array_equal(buf[6:], 0.0)  # two empty slots
    np.testing.assert_allclose(x[-2:], [0.10, 6 / 8], rtol=1e-6)


def test_before_any_command_and_after_reset_the_buffer_is_empty():
    h = InFlightCommands(4, NA)
    x = h.push(_obs(0.0, 0.18))
    np.testing.assert_array_equal(x[N_OBS:-2], 0.0)
    h.sent(np.ones(NA))
    assert h.push(_obs(0.01, 0.18))[-1] == pytest.approx(0.25)
    h.reset()
    np.testing.assert_array_equal(h.push(_obs(0.0, 0.18))[N_OBS:], 0.0)


def test_more_commands_in_flight_than_slots_is_an_error_naming_n_commands():
    h = InFlightCommands(2, NA)
    for k in range(3):
        h.push(_obs(0.01 * k, 0.5))
        h.sent(np.zeros(NA))
    with pytest.raises(ValueError, match="n_commands = 2"):
        h.push(_obs(0.03, 0.5))


def _launch(env, actions, seed=3):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, _, te, tr, _ = env.step(a)
        out.append(obs)
        if te or tr:
            break
    return out


def test_the_wrapper_never_reads_info_and_equals_the_history_fed_by_hand():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (12, NA)).astype(np.float32)
    raw = _launch(gym.make("MDEP-Delayed-v0"), actions)
    wrapped = _launch(DelayAwareObservation(PoisonInfo(gym.make("MDEP-Delayed-v0")), n_commands=18), actions)
    h = InFlightCommands(18, NA)
    for k, (o, w) in enumerate(zip(raw, wrapped, strict=True)):
        np.testing.assert_array_equal(w, h.push(o))
        if k < len(actions):
            h.sent(actions[k])
    assert any(w[-1] > 0 for w in wrapped)  # commands were in flight


def test_a_command_flagged_in_flight_has_not_reached_the_observation():
    """Launches that differ from decision j on: while the builder counts command j in flight, the
    observations agree bit for bit (but for the last action); from the first decision it counts it
    landed, they differ (the beam power at the sail, entry 7, changes the moment it lands). Several j,
    so that the light time's boundary falls at different places between decisions."""
    env = gym.make("MDEP-Delayed-v0")
    a = np.tile(np.array([[0.2, 0.0, 0.0]], np.float32), (60, 1))
    oa = _launch(env, a)
    n_landed = 0
    for j in range(2, 40, 3):
        b = a.copy()
        b[j:, 0] = 1.0
        ob = _launch(env, b)
        h = InFlightCommands(18, NA)
        for k in range(min(len(oa), len(ob))):
            h.push(oa[k])
            flying_j = k > j and len(h.in_flight(oa[k])) >= k - j  # command j is among the in-flight ones
            same = np.array_equal(oa[k][:-NA], ob[k][:-NA])
            if flying_j or k <= j:
                assert same, f"decision {k}: command {j} flagged in flight but already seen"
            else:
                assert not same, f"decision {k}: command {j} counted landed but not seen yet"
                n_landed += 1
            if k < len(a):
                h.sent(a[k])
    assert n_landed > 100
