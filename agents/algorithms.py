"""The training algorithms agents.train runs, as data: their SB3 class, config keys and value ranges.

Four algorithms, from the field's libraries: ``ppo`` (Stable-Baselines3 ``PPO``), ``sac``
(Stable-Baselines3 ``SAC``), ``recurrent_ppo`` (sb3-contrib ``RecurrentPPO``, an LSTM policy) and
``ppo_lagrangian`` (SB3's ``PPO`` with a Lagrange multiplier on a thermal cost budget, the small
layer of :mod:`agents.ppo_lagrangian`).
A config names its algorithm with ``agents.algo`` or, as rl-zoo3 does, by the folder it sits in
(``configs/sac/x.yaml``); rl-zoo3's ``ppo_lstm`` is accepted for ``recurrent_ppo``.

Each :class:`Algorithm` lists the keyword arguments of its SB3 class that a config may set
(the others are set by agents.train or need objects a YAML file cannot hold safely, such as
``action_noise`` or ``replay_buffer_class``), the keys that accept rl-zoo3's ``lin_<x>``
schedule, and its policy names. Values are checked here (:func:`check_values`) so that a bad
one is a one-line :class:`ConfigError` before anything is built.
"""

from __future__ import annotations

import importlib
import inspect
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.literals import parse_kwargs

__all__ = [
    "ALGORITHMS",
    "Algorithm",
    "ConfigError",
    "algo_kwargs",
    "algo_of_folder",
    "algorithm",
    "canonical_name",
    "check_policy_kwargs",
    "check_values",
]


class ConfigError(ValueError):
    """A training config that cannot be used; the message is one line naming the file and field."""


_PPO_KEYS = frozenset(
    {
        "learning_rate",
        "n_steps",
        "batch_size",
        "n_epochs",
        "gamma",
        "gae_lambda",
        "clip_range",
        "clip_range_vf",
        "normalize_advantage",
        "ent_coef",
        "vf_coef",
        "max_grad_norm",
        "use_sde",
        "sde_sample_freq",
        "target_kl",
        "stats_window_size",
    }
)
# the keywords agents.ppo_lagrangian.PPOLagrangian adds to PPO's
_LAGRANGIAN_KEYS = frozenset(
    {
        "cost_limit",
        "cost_margin",
        "failure_cost",
        "lagrangian_init",
        "lagrangian_lr",
        "lagrangian_max",
        "cost_gamma",
        "cost_gae_lambda",
        "overheat_cost",
        "pid_kp",
        "pid_ki",
        "pid_kd",
        "action_log_std_init",
        "action_mean_init",
        "pid_relative",
    }
)
_SAC_KEYS = frozenset(
    {
        "learning_rate",
        "buffer_size",
        "learning_starts",
        "batch_size",
        "tau",
        "gamma",
        "train_freq",
        "gradient_steps",
        "optimize_memory_usage",
        "n_steps",
        "ent_coef",
        "target_update_interval",
        "target_entropy",
        "use_sde",
        "sde_sample_freq",
        "use_sde_at_warmup",
        "stats_window_size",
    }
)


@dataclass(frozen=True)
class Algorithm:
    """One training algorithm.

    Attributes
    ----------
    name : str
        Canonical name (``meta.json["algo"]``, ``agents.algo``).
    module, class_name : str
        Where its SB3 class lives (imported only when used).
    keys : frozenset of str
        Keyword arguments of the class a config may set.
    schedules : tuple of str
        Keys that accept rl-zoo3's ``lin_<x>`` (linear decay from x to 0).
    policies : tuple of str
        Its policy aliases (SB3's ``policy_aliases``); the first is the default.
    recurrent : bool
        Whether its policy carries a hidden state across the steps of an episode.
    off_policy : bool
        Whether it learns from a replay buffer.
    """

    name: str
    module: str
    class_name: str
    keys: frozenset[str]
    schedules: tuple[str, ...]
    policies: tuple[str, ...]
    recurrent: bool = False
    off_policy: bool = False

    def cls(self):
        """The SB3 class (imports SB3 or sb3-contrib)."""
        return getattr(importlib.import_module(self.module), self.class_name)

    def default(self, key: str) -> Any:
        """The class's default value of keyword ``key`` (from the first class in its MRO whose ``__init__`` names it:
        a subclass such as PPOLagrangian passes PPO's keywords on through ``**kwargs``)."""
        for klass in self.cls().__mro__:
            params = inspect.signature(klass.__init__).parameters
            if key in params:
                return params[key].default
        raise KeyError(f"{self.class_name} takes no keyword {key!r}")


ALGORITHMS: dict[str, Algorithm] = {
    "ppo": Algorithm(
        "ppo",
        "stable_baselines3",
        "PPO",
        _PPO_KEYS,
        ("learning_rate", "clip_range", "clip_range_vf"),
        ("MlpPolicy", "CnnPolicy", "MultiInputPolicy"),
    ),
    "sac": Algorithm(
        "sac",
        "stable_baselines3",
        "SAC",
        _SAC_KEYS,
        ("learning_rate",),
        ("MlpPolicy", "CnnPolicy", "MultiInputPolicy"),
        off_policy=True,
    ),
    "ppo_lagrangian": Algorithm(
        "ppo_lagrangian",
        "agents.ppo_lagrangian",
        "PPOLagrangian",
        _PPO_KEYS | _LAGRANGIAN_KEYS,
        ("learning_rate", "clip_range", "clip_range_vf"),
        ("MlpPolicy", "CnnPolicy", "MultiInputPolicy"),
    ),
    "recurrent_ppo": Algorithm(
        "recurrent_ppo",
        "sb3_contrib",
        "RecurrentPPO",
        _PPO_KEYS,
        ("learning_rate", "clip_range", "clip_range_vf"),
        ("MlpLstmPolicy", "CnnLstmPolicy", "MultiInputLstmPolicy"),
        recurrent=True,
    ),
}
# rl-zoo3's name, SB3's class name, OmniSafe's name
ALIASES = {
    "ppo_lstm": "recurrent_ppo",
    "recurrentppo": "recurrent_ppo",
    "ppo_lag": "ppo_lagrangian",
    "ppolag": "ppo_lagrangian",
}


def canonical_name(name: Any) -> str | None:
    """The canonical algorithm name of ``name`` (case-insensitive, aliases resolved), or None."""
    if not isinstance(name, str):
        return None
    n = name.strip().lower()
    n = ALIASES.get(n, n)
    return n if n in ALGORITHMS else None


def algorithm(name: Any, where: str = "algo") -> Algorithm:
    """The :class:`Algorithm` called ``name``; a ValueError naming the allowed ones otherwise."""
    n = canonical_name(name)
    if n is None:
        allowed = ", ".join([*ALGORITHMS, *ALIASES])
        raise ValueError(f"{where} = {str(name)[:40]!r} is not a known algorithm; allowed {allowed}")
    return ALGORITHMS[n]


def algo_of_folder(path: str | Path) -> str | None:
    """rl-zoo3's convention: the algorithm named by a config file's folder (``configs/sac/x.yaml`` -> ``sac``)."""
    return canonical_name(Path(path).parent.name)


# ------------------------------------------------------------------ value checks

def _is_int(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and float(v).is_integer()


def _is_num(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and v == v and abs(v) != float("inf")


def _int_at_least(lo: int):
    return (lambda v: _is_int(v) and v >= lo), f"an integer >= {lo}"


def _in_open_closed(lo: float, hi: float):
    return (lambda v: _is_num(v) and lo < v <= hi), f"a number in ({lo}, {hi}]"


def _at_least(lo: float):
    return (lambda v: _is_num(v) and v >= lo), f"a number >= {lo}"


def _is_bool(v: Any) -> bool:
    return isinstance(v, bool)


def _train_freq(v: Any) -> bool:
    if _is_int(v):
        return v >= 1
    return (
        isinstance(v, (list, tuple))
        and len(v) == 2
        and _is_int(v[0])
        and v[0] >= 1
        and v[1] in ("step", "episode")
    )


def _sac_ent_coef(v: Any) -> bool:
    if isinstance(v, str):
        if v == "auto":
            return True
        if v.startswith("auto_"):
            try:
                return float(v[5:]) > 0
            except ValueError:
                return False
        return False
    return _is_num(v) and v >= 0


_COMMON = {
    "gamma": _in_open_closed(0.0, 1.0),
    "batch_size": _int_at_least(1),
    "n_steps": _int_at_least(1),
    "use_sde": (_is_bool, "true or false"),
    "sde_sample_freq": ((lambda v: _is_int(v) and (v >= 1 or v == -1)), "an integer >= 1 or -1"),
    "stats_window_size": _int_at_least(1),
}
_CHECKS: dict[str, dict[str, tuple[Any, str]]] = {
    "ppo": {
        **_COMMON,
        "n_epochs": _int_at_least(1),
        "gae_lambda": _in_open_closed(0.0, 1.0),
        "ent_coef": _at_least(0.0),
        "vf_coef": _at_least(0.0),
        "max_grad_norm": ((lambda v: _is_num(v) and v > 0), "a number > 0"),
        "normalize_advantage": (_is_bool, "true or false"),
    },
    "sac": {
        **_COMMON,
        "buffer_size": _int_at_least(1),
        "learning_starts": _int_at_least(0),
        "tau": _in_open_closed(0.0, 1.0),
        "train_freq": (_train_freq, "an integer >= 1 or [integer >= 1, 'step' | 'episode']"),
        "gradient_steps": ((lambda v: _is_int(v) and (v >= 1 or v == -1)), "an integer >= 1, or -1 (one per env step)"),
        "ent_coef": (_sac_ent_coef, "'auto', 'auto_<initial value > 0>' or a number >= 0"),
        "target_update_interval": _int_at_least(1),
        "target_entropy": ((lambda v: v == "auto" or _is_num(v)), "'auto' or a number"),
        "optimize_memory_usage": (_is_bool, "true or false"),
        "use_sde_at_warmup": (_is_bool, "true or false"),
    },
}
_CHECKS["recurrent_ppo"] = _CHECKS["ppo"]
_CHECKS["ppo_lagrangian"] = {
    **_CHECKS["ppo"],
    "cost_limit": _at_least(0.0),
    "failure_cost": _at_least(0.0),
    "cost_margin": ((lambda v: _is_num(v) and 0.0 <= v < 1.0), "a number in [0, 1)"),
    "lagrangian_init": _at_least(0.0),
    "lagrangian_lr": _at_least(0.0),
    "overheat_cost": _at_least(0.0),
    "pid_relative": ((lambda v: isinstance(v, bool)), "true or false"),
    "pid_kp": ((lambda v: v is None or (_is_num(v) and v >= 0)), "a number >= 0 or null"),
    "pid_ki": ((lambda v: v is None or (_is_num(v) and v >= 0)), "a number >= 0 or null"),
    "pid_kd": ((lambda v: v is None or (_is_num(v) and v >= 0)), "a number >= 0 or null"),
    "action_log_std_init": (
        (lambda v: v is None or (isinstance(v, list) and all(_is_num(x) and -10 <= x <= 2 for x in v))),
        "null or a list of numbers in [-10, 2], one per action entry",
    ),
    "action_mean_init": (
        (lambda v: v is None or (isinstance(v, list) and all(_is_num(x) and -1 <= x <= 1 for x in v))),
        "null or a list of numbers in [-1, 1], one per action entry",
    ),
    "lagrangian_max": ((lambda v: v is None or (_is_num(v) and v > 0)), "a number > 0 or null"),
    "cost_gamma": ((lambda v: v is None or (_is_num(v) and 0.0 < v <= 1.0)), "a number in (0, 1] or null"),
    "cost_gae_lambda": ((lambda v: v is None or (_is_num(v) and 0.0 < v <= 1.0)), "a number in (0, 1] or null"),
}


def check_values(algo: Algorithm, kw: dict[str, Any], src: str) -> None:
    """Raise ValueError (one line naming ``src``, the key and the allowed values) on an out-of-range value.

    Schedule keys holding a ``lin_<x>`` string are checked by the caller; ``learning_rate``,
    ``clip_range``, ``clip_range_vf`` and ``target_kl`` here only when they are numbers.
    """
    for key, value in kw.items():
        if key in ("learning_rate", "clip_range") and not isinstance(value, str):
            ok, what = (_is_num(value) and value > 0), "a number > 0 or 'lin_<number>'"
        elif key in ("clip_range_vf", "target_kl") and not isinstance(value, str):
            ok, what = (value is None or (_is_num(value) and value > 0)), "a number > 0 or null"
        elif key in _CHECKS[algo.name]:
            test, what = _CHECKS[algo.name][key]
            ok = bool(test(value))
        else:
            continue
        if not ok:
            raise ValueError(f"{src}: {key} = {repr(value)[:40]} is invalid for {algo.name}; allowed {what}")


# set by the algorithm itself, never by policy_kwargs
_SET_BY_ALGORITHM = {"self", "observation_space", "action_space", "lr_schedule", "use_sde"}


def check_policy_kwargs(algo: Algorithm, policy: str, policy_kwargs: dict[str, Any], src: str) -> None:
    """Raise ValueError (one line) if ``policy_kwargs`` holds a key the policy class does not take.

    SB3 would raise a TypeError from deep inside the model's construction; this names the field
    and the keys the policy accepts (e.g. RecurrentPPO's ``lstm_hidden_size``, ``n_lstm_layers``).
    """
    cls = algo.cls().policy_aliases[policy]
    params = inspect.signature(cls.__init__).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    allowed = set(params) - _SET_BY_ALGORITHM
    unknown = set(policy_kwargs) - allowed
    if unknown:
        raise ValueError(
            f"{src}: {sorted(unknown)} are not keywords of {algo.class_name}'s {policy}; allowed {sorted(allowed)}"
        )


def algo_kwargs(hp: dict[str, Any], algo: str = "ppo", src: str = "config") -> dict[str, Any]:
    """The algorithm's keyword arguments: its config keys (values checked), ``lin_<x>`` schedules, policy_kwargs.

    ``train_freq: [4, step]`` (a YAML list) becomes the tuple SB3 expects.
    """
    spec = ALGORITHMS[algo]
    kw = {k: v for k, v in hp.items() if k in spec.keys}
    try:
        check_values(spec, kw, src)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    if isinstance(kw.get("train_freq"), list):
        kw["train_freq"] = (int(kw["train_freq"][0]), str(kw["train_freq"][1]))
    for key in spec.schedules:
        v = kw.get(key)
        if isinstance(v, str):
            if not v.startswith("lin_"):
                raise ConfigError(f"{src}: {key} = {v[:40]!r} must be a number or rl-zoo3's 'lin_<number>'")
            try:
                x0 = float(v[4:])
            except ValueError:
                raise ConfigError(f"{src}: {key} = {v[:40]!r}: 'lin_' must be followed by a number") from None
            kw[key] = lambda p, x0=x0: p * x0  # rl-zoo3's linear schedule
    if "policy_kwargs" in hp:
        kw["policy_kwargs"] = parse_kwargs(hp["policy_kwargs"], f"{src}: policy_kwargs")
    return kw
