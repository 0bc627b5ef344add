"""Bit-for-bit guard for refactors: SHA-256 of every registered env's episode and of reference launches.

The digests below were taken before issue 27's split of the long functions (``reference_launch``,
``MDEPEnv.__init__``, ``MDEPVectorEnv.__init__``, the agents' runner and policy base) and must not
move: a refactor that changes one bit of an observation, a reward, an ``info`` value or a reference
node shows here. A deliberate physics change regenerates them
(``python tests/test_digests.py`` prints the table) and says why in its commit. The digests are of
this platform's floating point (numpy, numba, libm): another machine may differ in the last bit.
"""

from __future__ import annotations

import hashlib
import json
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401  (registers the ids)
from mdep_env.envs.ids import ENV_IDS

N_STEPS = 12  # decisions per episode: enough to pass the first control changes and a thermal step
SEED = 7  # a training-range seed (below 1,000)
REFERENCE_SEEDS = (0, 1, 2)  # randomised_launch kinds: conventions, delays, mirrors, diffraction models


def _feed(h: Any, value: object) -> None:
    """Hash a value exactly: arrays by dtype, shape and bytes; mappings in key order; floats by their bits."""
    if isinstance(value, dict):
        for k in sorted(value, key=str):
            h.update(f"k:{k};".encode())
            _feed(h, value[k])
    elif isinstance(value, (list, tuple)):
        h.update(f"l{len(value)};".encode())
        for v in value:
            _feed(h, v)
    elif isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        h.update(f"a:{a.dtype.str}{a.shape};".encode())
        h.update(a.tobytes() if a.dtype != object else repr(a.tolist()).encode())
    elif isinstance(value, (float, np.floating)):
        h.update(b"f" + np.float64(value).tobytes())
    elif isinstance(value, (bool, np.bool_)):
        h.update(b"b1" if value else b"b0")
    elif isinstance(value, (int, np.integer)):
        h.update(f"i{int(value)};".encode())
    elif value is None or isinstance(value, str):
        h.update(f"s:{value!r};".encode())
    else:
        h.update(f"r:{type(value).__name__}:{value!r};".encode())


def episode_digest(env_id: str) -> str:
    """SHA-256 over reset and N_STEPS steps of fixed pseudo-random actions: observations, rewards, flags, infos."""
    env = gym.make(env_id)
    try:
        h = hashlib.sha256()
        obs, info = env.reset(seed=SEED)
        _feed(h, [obs, info])
        rng = np.random.default_rng(SEED)
        for _ in range(N_STEPS):
            a = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(env.action_space.dtype)
            obs, reward, terminated, truncated, info = env.step(a)
            _feed(h, [obs, reward, terminated, truncated, info])
            if terminated or truncated:
                break
        return h.hexdigest()
    finally:
        env.close()


def reference_digest(seed: int) -> str:
    """SHA-256 of every field of the reference solver's result on ``randomised_launch(seed)`` (run time aside)."""
    from mdep_env.physics.reference_scenario import randomised_launch, reference_for_scenario

    s, steps = randomised_launch(seed)
    r = reference_for_scenario(s, steps, round_trip_fraction=0.2)  # the changes read as ground times: any schedule will do
    fields = {k: v for k, v in vars(r).items() if k not in ("runtime_s", "components_at")}
    fields["components_at_mid"] = r.components_at(0.5 * float(r.t_s[-1]))
    h = hashlib.sha256()
    _feed(h, fields)
    return h.hexdigest()


def vector_digest() -> str:
    """SHA-256 of a two-env MDEPVectorEnv (one worker: the main process) on the randomised scenario."""
    from mdep_env.envs.vector import MDEPVectorEnv

    env = MDEPVectorEnv(2, num_workers=1, scenario="mdep_randomized")
    try:
        h = hashlib.sha256()
        _feed(h, list(env.reset(seed=SEED)))
        rng = np.random.default_rng(SEED)
        for _ in range(N_STEPS // 2):
            a = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(env.action_space.dtype)
            _feed(h, list(env.step(a)))
        return h.hexdigest()
    finally:
        env.close()


def closed_form_digest() -> str:
    """SHA-256 of ``nonrelativistic_dep_launch`` on diffracting protocols, both methods, every capture model."""
    import dataclasses

    from mdep_env.physics import closed_form as cf

    h = hashlib.sha256()
    protocol = dataclasses.replace(cf.LaunchProtocol(), emitter_diameter_m=1e3, t_final_s=2000.0)
    for diffraction in ("none", "gaussian", "kulkarni"):
        for method in ("ivp", "quadrature"):
            r = cf.nonrelativistic_dep_launch(protocol, diffraction=diffraction, reflect=0.98, absorb=1e-3, method=method)
            _feed(h, dataclasses.asdict(r))
    return h.hexdigest()


def controller_digest() -> str:
    """SHA-256 of the episode records of the env-side baselines and the ground controllers (both runners)."""
    import dataclasses

    from agents.baselines import FeedbackHeuristic, HandSchedule, open_loop
    from agents.common import run_episode
    from agents.controllers.ground import run_ground_episode
    from agents.controllers.open_loop import NominalOpenLoop
    from agents.controllers.thermostat import Thermostat

    h = hashlib.sha256()
    env = gym.make("MDEP-v0")
    for policy in (FeedbackHeuristic(), HandSchedule(), open_loop()):
        _feed(h, dataclasses.asdict(run_episode(env, policy, seed=SEED, env_id="MDEP-v0")))
    for ground in (NominalOpenLoop(), Thermostat()):
        _feed(h, dataclasses.asdict(run_ground_episode(env, ground, seed=SEED, env_id="MDEP-v0")))
    env.close()
    return h.hexdigest()


EPISODES: dict[str, str] = {
    "MDEP-Delayed-v0": "cc9ae5dc7669ec4d6c5b3c713ff7396038657a576351710f997f05418b25bf17",
    "MDEP-Identify-v0": "ed6d4c44a7793157b8734ef4440b38b0bcd75b96828b106db4dd2b8f277e3260",
    "MDEP-Payload-v0": "f8f278fba7989ca11400ad2954f11f88c8ccb091a484c2a679a088b786c5df20",
    "MDEP-Randomized-v0": "8d4b16d0a13cf6a8762430dcf4e38f6802f5aebdb46d2c95742d637382abe76b",
    "MDEP-Seed-v0": "b104473b24f2cf26ac200147ae86ad9a9637104032259495566b8f52cf4f6057",
    "MDEP-v0": "b59293ef3ab80e061d9c168e10bd140c4c2ca1bd2e0b6d98eb449775aa000dab",
}
REFERENCE: dict[int, str] = {
    0: "953133d4f7748a8b43167ac4d932a6ae4ebc86811b552c8f342270f3b6bafb01",
    1: "5eef7b698ab2c0d0f3514673e345f35c047c19e782465d5a0d58cef15b8bef63",
    2: "892d195c424799595b75f73a96f32fb3461dfd0aa810ff440b8e62a573d9d573",
}
VECTOR = "9cb828fa5e8962d4c54e4f1975c8f267d218bf0710b9ca3d0ab00e905a0c4b5b"
CLOSED_FORM = "93cd5995f82d0a17888a019a7c177322011cd80a32326bb830432cc7b1650973"
CONTROLLERS = "15cfa1284074858fbe4da3eec6cf02d5bd3e6dbfeabb3629342809e6f592d5ed"


def test_every_registered_id_has_a_digest() -> None:
    assert sorted(EPISODES) == sorted(ENV_IDS)


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_episode_digest(env_id: str) -> None:
    assert episode_digest(env_id) == EPISODES[env_id]


@pytest.mark.parametrize("seed", REFERENCE_SEEDS)
def test_reference_launch_digest(seed: int) -> None:
    assert reference_digest(seed) == REFERENCE[seed]


def test_vector_digest() -> None:
    assert vector_digest() == VECTOR


def test_closed_form_digest() -> None:
    assert closed_form_digest() == CLOSED_FORM


def test_controller_digest() -> None:
    assert controller_digest() == CONTROLLERS


def test_digest_sees_one_bit() -> None:
    a, b = hashlib.sha256(), hashlib.sha256()
    _feed(a, {"x": np.array([1.0])})
    _feed(b, {"x": np.array([np.nextafter(1.0, 2.0)])})
    assert a.hexdigest() != b.hexdigest()


if __name__ == "__main__":
    out = {"episodes": {e: episode_digest(e) for e in sorted(ENV_IDS)},
           "reference": {s: reference_digest(s) for s in REFERENCE_SEEDS},
           "vector": vector_digest(), "closed_form": closed_form_digest(), "controllers": controller_digest()}
    json.dump(out, sys.stdout, indent=1)
