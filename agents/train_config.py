"""Read and check an rl-zoo3-style training config (agents.train) without running code from it.

The YAML file has one top-level key per env id, as in rl-zoo3 (``MDEP-v0``, ``MDEP-
Randomized-v0``...), holding ``n_envs``, ``n_timesteps``, ``policy``, the algorithm's keyword
arguments (:mod:`agents.algorithms`: PPO, SAC, RecurrentPPO), ``normalize`` (bool or a
``"dict(...)"`` string), ``policy_kwargs`` (a ``"dict(...)"`` string), ``env_kwargs`` and
``env_wrapper`` (rl-zoo3's syntax: a dotted class name, or a list of ``{dotted name: kwargs}``). A
second top-level key ``agents``, which rl-zoo3 ignores, holds agents.train's settings
(:data:`AGENT_DEFAULTS`), among them ``algo`` (``ppo``, ``sac``, ``recurrent_ppo``); without it
the config's folder names the algorithm as in rl-zoo3 (``configs/sac/x.yaml``), else PPO.

The ``dict(...)`` strings are parsed by :mod:`agents.literals` (never ``eval``); wrapper
classes must be Gymnasium wrappers from :data:`WRAPPER_MODULES`; every key is checked, and
an error is a :class:`ConfigError` whose one-line message names the file, the field and what
is allowed.
"""

from __future__ import annotations

import copy
import importlib
from pathlib import Path
from typing import Any

# ConfigError and algo_kwargs live with the algorithms (a run folder's loader reads them too); kept importable here
from agents.algorithms import ALGORITHMS, Algorithm, ConfigError, algo_kwargs, algo_of_folder, algorithm
from agents.literals import parse_kwargs
from mdep_env.yaml_input import YAMLInputError, load_yaml_text

__all__ = [
    "AGENT_DEFAULTS",
    "ConfigError",
    "algo_kwargs",
    "load_config",
    "make_wrapper",
    "normalize_kwargs",
    "ppo_kwargs",
    "wrapper_spec",
]

MAX_CONFIG_BYTES = 1_000_000
# rl-zoo3 keys agents.train reads; the algorithm's keywords are the rest
ZOO_KEYS = {"n_envs", "n_timesteps", "policy", "normalize", "policy_kwargs", "env_kwargs", "env_wrapper"}
# rl-zoo3 keys agents.train does not implement: an error, not silently ignored
UNSUPPORTED_ZOO_KEYS = {"frame_stack", "callback", "vec_env_wrapper", "n_envs_eval", "eval_env_kwargs"}
# PPO.__init__ keywords a config may set (the others are set by agents.train); SAC's and
# RecurrentPPO's are in agents.algorithms
PPO_KEYS = ALGORITHMS["ppo"].keys
NORMALIZE_KEYS = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
# env_wrapper classes are imported only from these packages (importing runs a module's code)
WRAPPER_MODULES = ("agents.", "mdep_env.", "gymnasium.wrappers.", "stable_baselines3.common.", "sb3_contrib.common.")
MOVED_WRAPPERS = {
    "agents.controllers.learned.SafetyMarginReward": "agents.wrappers.SafetyMarginReward",
    "agents.common.StructuredActionWrapper": "agents.wrappers.StructuredActionWrapper",
}
"""Wrappers' old dotted paths (configs and run folders written before issue 27) -> where they are now."""

AGENT_DEFAULTS: dict[str, Any] = {
    "algo": None,  # "ppo", "sac" or "recurrent_ppo"; None: the config's folder name if it is one, else "ppo"
    "seed": 0,
    # "batched" (one process, one compiled call steps every sub-env: wrappers must pass the action through),
    # "dummy" (one process, env by env), "subproc" (n_envs worker processes), "mdep" (MDEPVectorEnv), or
    # "auto" (batched unless a wrapper changes the action space, then dummy)
    "vec_env": "auto",
    "eval_env": None,  # None: the training env id
    "eval_freq": 20000,  # env steps (divided by n_envs for the callback)
    "n_eval_episodes": 10,
    "checkpoint_freq": 100000,  # env steps
    "checkpoint_minutes": 10.0,  # wall time between checkpoints (None: by steps only)
    "device": "cpu",
    # what agents.train writes into a run folder's config.yaml: the checkpoint the run was resumed from
    # (null for a fresh run), so that the file trains again as it is; a path here needs --resume
    "resumed_from": None,
}
VEC_ENVS = ("auto", "batched", "dummy", "subproc", "mdep")
DEVICES = ("cpu", "cuda", "auto")


def _positive_int(value: Any, where: str, minimum: int = 1) -> int:
    if isinstance(value, bool):
        raise ConfigError(f"{where} = {value!r} must be an integer >= {minimum}")
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{where} = {str(value)[:40]!r} must be an integer >= {minimum}") from None
    if not f.is_integer() or f < minimum or f > 2**53:
        raise ConfigError(f"{where} = {str(value)[:40]} must be an integer >= {minimum} (at most 2**53)")
    return int(f)


def _check_agent(agent: dict[str, Any], src: str, folder_algo: str | None = None) -> dict[str, Any]:
    unknown = set(agent) - set(AGENT_DEFAULTS)
    if unknown:
        raise ConfigError(f"{src}: unknown 'agents' keys {sorted(unknown)}; known {sorted(AGENT_DEFAULTS)}")
    a = dict(agent)
    if a["algo"] is None:
        a["algo"] = folder_algo or "ppo"
    else:
        try:
            a["algo"] = algorithm(a["algo"], f"{src}: agents.algo").name
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        if folder_algo is not None and folder_algo != a["algo"]:
            raise ConfigError(
                f"{src}: agents.algo = {a['algo']!r} but the config's folder names {folder_algo!r}; "
                "make them agree (or move the file)"
            )
    a["seed"] = _positive_int(a["seed"], f"{src}: agents.seed", 0)
    for key in ("eval_freq", "n_eval_episodes", "checkpoint_freq"):
        a[key] = _positive_int(a[key], f"{src}: agents.{key}")
    cm = a["checkpoint_minutes"]
    if cm is not None:
        if isinstance(cm, bool) or not isinstance(cm, (int, float)) or not cm > 0 or cm == float("inf"):
            raise ConfigError(f"{src}: agents.checkpoint_minutes = {cm!r} must be a number > 0 or null")
        a["checkpoint_minutes"] = float(cm)
    if a["vec_env"] not in VEC_ENVS:
        raise ConfigError(f"{src}: agents.vec_env = {a['vec_env']!r} is invalid; allowed {', '.join(VEC_ENVS)}")
    rf = a["resumed_from"]
    if rf is not None and (not isinstance(rf, str) or not 0 < len(rf) <= 4096):
        raise ConfigError(f"{src}: agents.resumed_from = {str(rf)[:40]!r} must be a checkpoint path or null")
    if a["device"] not in DEVICES:
        raise ConfigError(f"{src}: agents.device = {a['device']!r} is invalid; allowed {', '.join(DEVICES)}")
    return a


def _check_hp(hp: dict[str, Any], src: str, algo: Algorithm = ALGORITHMS["ppo"]) -> None:
    bad = set(hp) & UNSUPPORTED_ZOO_KEYS
    if bad:
        raise ConfigError(f"{src}: {sorted(bad)} not supported by agents.train; remove them")
    unknown = set(hp) - ZOO_KEYS - algo.keys
    if unknown:
        raise ConfigError(
            f"{src}: unknown keys {sorted(unknown)}; allowed rl-zoo3 keys {sorted(ZOO_KEYS)} "
            f"and {algo.class_name} keywords {sorted(algo.keys)}"
        )
    hp["n_envs"] = _positive_int(hp.get("n_envs", 1), f"{src}: n_envs")
    hp["n_timesteps"] = _positive_int(hp.get("n_timesteps", 1_000_000), f"{src}: n_timesteps")
    hp.setdefault("policy", algo.policies[0])
    if hp["policy"] not in algo.policies:
        raise ConfigError(
            f"{src}: policy = {str(hp['policy'])[:40]!r} is invalid for {algo.name}; allowed {', '.join(algo.policies)}"
        )
    # parse every string field now: a bad one fails before anything is built
    for key in ("policy_kwargs", "env_kwargs"):
        if key in hp:
            parse_kwargs(hp[key], f"{src}: {key}")
    normalize_kwargs(hp, src)
    spec = wrapper_spec(hp, src)
    for name, _ in spec:
        _wrapper_class(name, src)
    algo_kwargs(hp, algo.name, src)


def read_config_mapping(path: str | Path | dict[str, Any]) -> tuple[Any, str]:
    """(parsed data, its name for messages) of a config file, or a copy of an already parsed dict.

    Raises
    ------
    ConfigError
        On a missing or oversized file, or YAML that does not parse (bounded: alias expansion, depth
        and duplicate keys, :mod:`mdep_env.yaml_input`).
    """
    if isinstance(path, dict):
        return copy.deepcopy(path), "config"
    src = str(path)
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{src}: no such config file")
    if p.stat().st_size > MAX_CONFIG_BYTES:
        raise ConfigError(f"{src}: {p.stat().st_size} bytes; a training config is at most {MAX_CONFIG_BYTES}")
    try:
        return load_yaml_text(p.read_text(), src) or {}, src
    except YAMLInputError as exc:
        raise ConfigError(f"not valid YAML: {exc}") from None


def load_config(path: str | Path | dict[str, Any], env_id: str | None = None) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """Return (env id, zoo hyper-parameters, agent settings) of a YAML file (or of its parsed dict).

    Raises
    ------
    ConfigError
        On a missing/oversized/unparsable file, an unknown key, a bad value or a string that is not a literal.
    """
    import mdep_env.envs.registration as reg

    data, src = read_config_mapping(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{src}: must be a mapping of env ids to settings")
    if env_id is None:
        ids = [k for k in data if k in reg.ENV_IDS]
        if not ids:
            raise ConfigError(f"{src}: no top-level key is an MDEP env id ({', '.join(reg.ENV_IDS)})")
        env_id = ids[0]
    if env_id not in data:
        raise ConfigError(f"{src}: no top-level key {env_id!r}")
    if not isinstance(data[env_id], dict):
        raise ConfigError(f"{src}: {env_id} must be a mapping of settings")
    hp = dict(data[env_id])
    agents = data.get("agents") or {}
    if not isinstance(agents, dict):
        raise ConfigError(f"{src}: agents must be a mapping of settings")
    folder_algo = None if isinstance(path, dict) else algo_of_folder(path)
    agent = _check_agent({**AGENT_DEFAULTS, **agents}, src, folder_algo)
    if agent["eval_env"] is not None and agent["eval_env"] not in reg.ENV_IDS:
        raise ConfigError(f"{src}: agents.eval_env = {agent['eval_env']!r} is not one of {', '.join(reg.ENV_IDS)}")
    _check_hp(hp, f"{src}: {env_id}", ALGORITHMS[agent["algo"]])
    return env_id, hp, agent


def wrapper_spec(hp: dict[str, Any], src: str = "config") -> list[tuple[str, dict[str, Any]]]:
    """rl-zoo3 env_wrapper -> [(dotted class name, kwargs)]."""
    w = hp.get("env_wrapper")
    if w is None:
        return []
    items = [w] if isinstance(w, (str, dict)) else w
    if not isinstance(items, list):
        raise ConfigError(f"{src}: env_wrapper must be a dotted class name or a list of {{name: kwargs}}")
    out = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            ((name, kw),) = item.items()
            if kw is not None and not isinstance(kw, dict):
                raise ConfigError(f"{src}: env_wrapper {name}: keyword arguments must be a mapping")
            out.append((str(name), dict(kw or {})))
        else:
            raise ConfigError(f"{src}: env_wrapper items must be a dotted class name or {{name: kwargs}}")
    return out


def _wrapper_class(dotted: str, src: str = "config"):
    import gymnasium as gym

    if not dotted.startswith(WRAPPER_MODULES) or dotted.count(".") < 1:
        raise ConfigError(f"{src}: env_wrapper {dotted!r} is not allowed; wrappers come from {', '.join(WRAPPER_MODULES)}")
    mod, _, name = MOVED_WRAPPERS.get(dotted, dotted).rpartition(".")
    try:
        cls = getattr(importlib.import_module(mod), name)
    except (ImportError, AttributeError):
        raise ConfigError(f"{src}: env_wrapper {dotted!r} does not exist") from None
    if not (isinstance(cls, type) and issubclass(cls, gym.Wrapper)):
        raise ConfigError(f"{src}: env_wrapper {dotted!r} is not a gymnasium.Wrapper class")
    return cls


def make_wrapper(spec: list[tuple[str, dict[str, Any]]]):
    """The wrappers of a spec as one picklable callable (None for none)."""
    if not spec:
        return None
    from agents.vec_env import WrapperChain

    return WrapperChain([(_wrapper_class(n), kw) for n, kw in spec])


def env_kwargs(hp: dict[str, Any], src: str = "config") -> dict[str, Any]:
    return parse_kwargs(hp.get("env_kwargs"), f"{src}: env_kwargs")


def ppo_kwargs(hp: dict[str, Any], src: str = "config") -> dict[str, Any]:
    """PPO keyword arguments: the config's PPO keys, ``lin_<x>`` schedules and the parsed policy_kwargs."""
    return algo_kwargs(hp, "ppo", src)


def normalize_kwargs(hp: dict[str, Any], src: str = "config") -> dict[str, Any] | None:
    """VecNormalize keyword arguments of ``normalize`` (None: no normalisation)."""
    n = hp.get("normalize", False)
    if n is True:
        return {}
    if not n:
        return None
    kw = parse_kwargs(n, f"{src}: normalize")
    bad = set(kw) - NORMALIZE_KEYS
    if bad:
        raise ConfigError(f"{src}: normalize keys {sorted(bad)} are invalid; allowed {sorted(NORMALIZE_KEYS)}")
    return kw
