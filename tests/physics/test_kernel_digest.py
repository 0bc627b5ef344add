"""Bit for bit the same episodes and launches: SHA-256 digests recorded before the kernel was split (issue 27).

The digests below were computed on the unsplit kernel (main at 8bb165d) by this file's own
functions (``python tests/physics/test_kernel_digest.py`` prints them). An episode digest hashes
every observation, reward, termination flag and info dict (floats by their exact ``repr``) of one
episode of each registered id, with a fixed seed and fixed random actions; a launch digest hashes
the simulator's node records, spectra, final state vector, counters and ledger of a short launch,
one for each kind the kernel treats apart (band sail, high-pass and constant M_DE, approximate
delay, no diffraction, a focus, the lumped tail). Any change to a floating-point operation of the
stepper changes them; a change of what is computed but not of the result does not.
"""

from __future__ import annotations

import hashlib
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401 - registers the ids
from mdep_env.envs.ids import ENV_IDS
from mdep_env.physics import kernel as K
from mdep_env.physics.cavity import Simulator
from mdep_env.physics.reference_scenario import randomised_launch
from mdep_env.scenario import load_scenario

SEED = 321  # training/tuning range (below 1000)
ACTION_SEED = 7

EPISODE_DIGESTS = {
    "MDEP-v0": "436417df6da19e202d34b74380b92529690f320f0a9848d9e2842da791ff17fd",
    "MDEP-Seed-v0": "0b7b5571ef9457543f2fc2cec546b4a4d3567fbfd237976c0a04cfa0f4093d1d",
    "MDEP-Payload-v0": "b48134e319fa195b55fa68180743914b4c2242a50ba78ad1f801252597ebc865",
    "MDEP-Randomized-v0": "d7609097e42bc3b42b20c333d143e084826cf09318ba566de7df924ea78138cd",
    "MDEP-Delayed-v0": "74dd592d053f5e85e52289a1e97f88a965af3371b7608e1a83c5896596d939c0",
    "MDEP-Identify-v0": "fcf66702d9a33611251d2bc141a6966e28bcf85bc402798aff72ba52f559d3ba",
}

LAUNCH_DIGESTS = {
    "randomised-0": "1eb5611b03c3b1f583542ee7030f499e024f9c36ad0b7b923e2b35d39738faea",
    "randomised-1": "4280ecc441e5ad5dff350ad3c86ac9902a5a7af6ee130722fbc43eb62c7b79a0",
    "randomised-2": "ecea3838d4931d2ede04177e63203320e4b753889671132e02d94ef53569e911",
    "randomised-3": "2464617a6c9477e51bba4b59c681dc140cb6e024cf6f896cbd39701debca5479",
    "randomised-4": "e975598ff1acd2ba809448a28a7b1b9efc7be26e145fdd3fb02b434fb7006d00",
    "seed-3s": "c69cd88a1ddddf3ee8072b24a032d2a6eb417cb2bc750424f1fd5f0868688ba5",
    "lumped": "869a4269a122b9d735917d87855a69803c5bdfdb5a3533f1bad5961dc086bf82",
}


def _plain(x):
    """A JSON-able copy of an info value: floats by repr (exact), arrays as lists of reprs."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in sorted(x.items())}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return [x.dtype.str, list(x.shape), x.tobytes().hex()]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    return repr(x)


def episode_digest(env_id: str, before: tuple[int, ...] = ()) -> str:
    """SHA-256 of one episode of ``env_id`` (seed :data:`SEED`, uniform random actions from :data:`ACTION_SEED`).

    ``before``: seeds of whole episodes the same env plays first (its simulator's buffers, reused
    from episode to episode, then hold their data).
    """
    env = gym.make(env_id)
    for seed in before:
        env.reset(seed=seed)
        env.action_space.seed(seed)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            done = term or trunc
    rng = np.random.default_rng(ACTION_SEED)
    h = hashlib.sha256()
    obs, info = env.reset(seed=SEED)
    h.update(np.asarray(obs).tobytes())
    h.update(json.dumps(_plain(info)).encode())
    space = env.action_space
    done = False
    while not done:
        a = rng.uniform(space.low, space.high).astype(space.dtype)
        obs, reward, term, trunc, info = env.step(a)
        h.update(np.asarray(obs).tobytes())
        h.update(np.float64(reward).tobytes())
        h.update(bytes([bool(term), bool(trunc)]))
        h.update(json.dumps(_plain(info)).encode())
        done = term or trunc
    env.close()
    return h.hexdigest()


def _launch(name: str) -> Simulator:
    if name.startswith("randomised-"):
        scenario, steps = randomised_launch(int(name.split("-")[1]))
        sim = Simulator(scenario, record="spectrum")
        sim.reset()
        for t_s, change in steps:
            sim.advance_to(t_s)
            sim.set_controls(**change)
        sim.advance_to(scenario.launch.t_final_s)
        return sim
    if name == "seed-3s":
        sim = Simulator(load_scenario("seed", {"launch.t_final_s": 3.0}), record="spectrum")
    else:  # the lumped tail (tests/physics/test_lumped_tail.py's launch that never loses light)
        sim = Simulator(load_scenario("seed", {"laser.power_W": 1e9, "sail.mass_kg": 10.0, "launch.q0_m": 1e5,
                                               "ground_mirror.fill_factor": 0.999, "ground_mirror.cutoff_ratio": 0.05,
                                               "launch.t_final_s": 0.25, "solver.merge_after": 64}), record="spectrum")
        assert sim.lumping
    sim.run()
    return sim


def launch_digest(name: str) -> str:
    """SHA-256 of a launch's node records, spectra, state vector, counters (not the search hint) and ledger."""
    sim = _launch(name)
    rows, spectra = sim.node_records()
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(rows).tobytes())
    h.update(np.ascontiguousarray(spectra).tobytes())
    h.update(sim._y.tobytes())
    st = sim._st.copy()
    st[K.S_HINT] = 0.0
    h.update(st.tobytes())
    h.update(json.dumps(_plain(sim.ledger().as_dict())).encode())
    assert math.isfinite(float(sim._y[K.IB]))
    return h.hexdigest()


@pytest.mark.parametrize("env_id", sorted(EPISODE_DIGESTS))
def test_episode_is_bit_for_bit_the_recorded_one(env_id):
    assert episode_digest(env_id) == EPISODE_DIGESTS[env_id]


@pytest.mark.parametrize("env_id", ["MDEP-Randomized-v0", "MDEP-Delayed-v0", "MDEP-Identify-v0"])
def test_episode_after_other_episodes_is_the_recorded_one(env_id):
    """Each reset of these ids builds a simulator for its draw, on the last episode's buffers."""
    assert episode_digest(env_id, before=(11, 12, 13)) == EPISODE_DIGESTS[env_id]


@pytest.mark.parametrize("name", sorted(LAUNCH_DIGESTS))
def test_launch_is_bit_for_bit_the_recorded_one(name):
    assert launch_digest(name) == LAUNCH_DIGESTS[name]


def test_every_registered_id_has_a_digest():
    assert sorted(EPISODE_DIGESTS) == sorted(ENV_IDS)


if __name__ == "__main__":
    for env_id in EPISODE_DIGESTS:
        print(f'    "{env_id}": "{episode_digest(env_id)}",')
    for name in LAUNCH_DIGESTS:
        print(f'    "{name}": "{launch_digest(name)}",')
