"""Registration: ids, idempotence, the ``module:`` form, make kwargs."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import pytest

from mdep_env.envs import registration
from mdep_env.envs.mdep import MDEPEnv
from mdep_env.scenario import ScenarioError, load_scenario


def test_ids_registered_with_their_scenarios():
    for env_id, kwargs in registration.ENV_IDS.items():
        spec = gym.spec(env_id)
        assert spec.entry_point == registration.ENTRY_POINT
        assert spec.kwargs == kwargs
        load_scenario(kwargs["scenario"])  # every registered scenario exists and validates
        spec.to_json()  # kwargs stay JSON-serialisable


def test_register_is_idempotent():
    assert registration.register_envs() == []
    assert registration.register_envs() == []


def test_import_mdep_env_registers_in_a_fresh_interpreter():
    # the package hook (mdep_env/__init__.py calls register_envs) and the "mdep_env:" form
    code = (
        "import gymnasium as gym\n"
        "import mdep_env\n"
        "assert 'MDEP-v0' in gym.registry, 'import mdep_env did not register MDEP-v0'\n"
        "env = gym.make('MDEP-v0'); env.reset(seed=0); env.close()\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
    code2 = "import gymnasium as gym\nenv = gym.make('mdep_env:MDEP-v0'); env.reset(seed=0); env.close()\n"
    subprocess.run([sys.executable, "-c", code2], check=True, timeout=120)


def test_make_merges_kwargs_and_names_bad_fields():
    env = gym.make("MDEP-v0", control_interval_s=10.0, overrides={"laser.power_W": 4e10})
    assert env.unwrapped.n_steps == 50
    assert env.unwrapped.scenario.laser.power_W == 4e10
    with pytest.raises(ScenarioError, match=r"laser\.power_W.*allowed"):
        gym.make("MDEP-v0", overrides={"laser.power_W": -1.0})
    with pytest.raises(
        ScenarioError, match=r"env\.control_interval_s = 600.0 is out of range; allowed \(0, 500\]"
    ):
        gym.make("MDEP-v0", control_interval_s=600.0)
    with pytest.raises(ScenarioError, match="unknown env option"):
        gym.make("MDEP-v0", control_interval=5.0)
    with pytest.raises(ScenarioError, match="unknown scenario"):
        gym.make("MDEP-v0", scenario="no_such_scenario")


@pytest.mark.parametrize("env_id", ["MDEP-Delayed-v0", "MDEP-Identify-v0"])
def test_user_overrides_merge_over_the_tasks_own(env_id):
    own = gym.spec(env_id).kwargs["task_overrides"]
    assert own and "overrides" not in gym.spec(env_id).kwargs  # make would replace a registered `overrides`
    env = gym.make(env_id, overrides={"laser.power_W": 4e10, "launch.t_final_s": 50.0})
    s = env.unwrapped.scenario
    assert s.laser.power_W == 4e10 and s.launch.t_final_s == 50.0  # the user's keys
    assert s.launch.q0_m == own["launch.q0_m"] and s.launch.power_fraction == own["launch.power_fraction"]
    assert env.unwrapped._title == f"{env_id} with overrides"
    env.close()
    # on a key both set, the user's value wins
    env = gym.make(env_id, overrides={"launch.q0_m": 3.0e9})
    assert env.unwrapped.scenario.launch.q0_m == 3.0e9
    assert env.unwrapped.scenario.launch.power_fraction == own["launch.power_fraction"]
    env.close()
    # the task without user overrides is the task's scenario (the merge adds nothing)
    plain = gym.make(env_id).unwrapped.scenario
    assert plain == MDEPEnv("mdep_default", overrides=own).scenario


def test_merged_overrides_refuse_a_non_mapping():
    with pytest.raises(ScenarioError, match="overrides must be a mapping"):
        gym.make("MDEP-Delayed-v0", overrides=[("launch.q0_m", 3e9)])
    with pytest.raises(ScenarioError, match="task_overrides must be a mapping"):
        MDEPEnv("mdep_default", task_overrides="launch.q0_m")


def test_vector_envs_merge_the_same_way():
    own = gym.spec("MDEP-Delayed-v0").kwargs["task_overrides"]
    vec = gym.make_vec("MDEP-Delayed-v0", num_envs=2, overrides={"launch.t_final_s": 50.0})  # the batched env
    try:
        for env in vec.unwrapped.batch.envs:
            assert env.scenario.launch.t_final_s == 50.0 and env.scenario.launch.q0_m == own["launch.q0_m"]
    finally:
        vec.close()


def test_scenario_by_name_path_and_dict(tmp_path):
    a = MDEPEnv("mdep_payload")
    assert a.scenario.sail.payload_ratio == 1.0
    d = load_scenario("mdep_default").to_dict()
    b = MDEPEnv(d)
    assert b.scenario.extra["thermal"]["variant"] == "low"
    import yaml

    p = tmp_path / "mine.yaml"
    p.write_text(yaml.safe_dump(d))
    c = MDEPEnv(str(p), overrides={"env.spectrum_bins": 4})
    assert c.observation_space.shape == (9 + 4 + 3,)
