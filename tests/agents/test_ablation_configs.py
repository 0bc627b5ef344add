"""The ablation's cells (configs/ablation/*.yaml, docs/learning.md round 6) differ from the base config only where
their cell does: the input wrapper, the safety (the forfeit reward and a multiplier held at 0, the PID-Lagrangian,
or the shield with the forfeit reward) and the start (a warm_start section and norm_reward false).

The pieces a cell adds are read from the configs they come from (the forfeit reward of configs/ppo/delayed.yaml,
the frame stack of configs/ppo_lagrangian/delayed_frame_stack.yaml, the warm start's schedule of
configs/ppo_lagrangian/delayed_warm_start_quiet_cutoff.yaml), not written here a second time.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from agents.train_config import load_config, read_config_mapping

ROOT = Path(__file__).resolve().parents[2]
CELLS = ROOT / "configs" / "ablation"
TASK = "MDEP-Delayed-v0"
OBS = ("raw", "fs", "da")
SAFETY = ("forfeit", "lag", "shield")
START = ("scratch", "warm")
STUDENTS = {"raw": "raw_s0", "fs": "frame_stack_s0", "da": "delay_aware_s0"}


def _cfg(rel: str) -> dict:
    return read_config_mapping(ROOT / rel)[0]


def _wrapper(rel: str, short: str) -> dict:
    """The env_wrapper entry of class ``short`` in a config."""
    (entry,) = [w for w in _cfg(rel)[TASK]["env_wrapper"] if next(iter(w)).rsplit(".", 1)[-1] == short]
    return entry


def expected(obs: str, safety: str, start: str, shield: dict | None = None) -> dict:
    """The base config with the cell's changes made (``shield``: the cell's GroundShield entry, as found)."""
    cfg = copy.deepcopy(_cfg("configs/ppo_lagrangian/delayed_pid_overheat10.yaml"))
    hp = cfg[TASK]
    inputs = {"raw": [], "fs": [_wrapper("configs/ppo_lagrangian/delayed_frame_stack.yaml", "FrameStackObservation")],
              "da": hp.pop("env_wrapper")}
    hp.pop("env_wrapper", None)
    wrappers = inputs[obs]
    if safety in ("forfeit", "shield"):
        wrappers = [_wrapper("configs/ppo/delayed.yaml", "SafetyMarginReward"), *wrappers]
        hp.update(pid_kp=0.0, pid_ki=0.0, pid_kd=0.0)  # the multiplier held at 0
    if safety == "shield":
        wrappers = [shield, *wrappers]  # first: the shield reads the raw observation (agents.wrappers.GroundShield)
    if wrappers:
        hp["env_wrapper"] = wrappers
    if start == "warm":
        hp["normalize"] = hp["normalize"].replace("norm_reward=True", "norm_reward=False")
        cfg["warm_start"] = dict(_cfg("configs/ppo_lagrangian/delayed_warm_start_quiet_cutoff.yaml")["warm_start"])
        cfg["warm_start"]["student"] = f"/work/runs/shield/students/{STUDENTS[obs]}"
    return cfg


def _cell_files() -> list[Path]:
    return sorted(CELLS.glob("*.yaml"))


def test_every_cell_without_the_shield_has_a_config() -> None:
    names = {p.stem for p in _cell_files()}
    wanted = {f"{o}_{s}_{t}" for o in OBS for s in ("forfeit", "lag") for t in START}
    assert wanted <= names
    assert names <= {f"{o}_{s}_{t}" for o in OBS for s in SAFETY for t in START}


@pytest.mark.parametrize("path", _cell_files(), ids=lambda p: p.stem)
def test_a_cell_differs_from_the_base_only_in_what_its_cell_changes(path: Path) -> None:
    obs, safety, start = path.stem.split("_")
    cfg = read_config_mapping(path)[0]
    shield = None
    if safety == "shield":
        (shield,) = [w for w in cfg[TASK]["env_wrapper"] if next(iter(w)).endswith(".GroundShield")]
        assert next(iter(shield.values())) == {"optics": "pass"}  # the shield the ablation's runs were trained behind
    assert cfg == expected(obs, safety, start, shield)
    env_id, hp, agent = load_config(path)  # the project's checks: keys, values, literals
    assert env_id == TASK and agent["algo"] == "ppo_lagrangian"


def test_the_check_sees_a_changed_key() -> None:
    changed = expected("da", "lag", "scratch")
    changed[TASK]["learning_rate"] = 1e-3
    assert changed != _cfg("configs/ablation/da_lag_scratch.yaml")
    assert expected("da", "lag", "scratch") != expected("da", "forfeit", "scratch")
