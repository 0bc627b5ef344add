"""The ``env`` and ``randomization`` sections of a scenario: options, defaults and their validation.

Pure checks of types and ranges, on the raw sections (no physics): :func:`mdep_env.scenario.build_scenario`
calls them for every scenario, and the env (:mod:`mdep_env.envs.config`) for its keyword options and
reset options. Whether a randomisation's draws fit the solver budget needs the physics, so the env's
loader checks that (:func:`mdep_env.envs.config.check_randomization_budget`). Every error is a
:class:`~mdep_env.core.errors.ScenarioError` that names the field and the allowed values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from mdep_env.core.errors import ScenarioError, short_repr

__all__ = [
    "ACTION_NAMES",
    "ENV_DEFAULTS",
    "RANDOMIZATION_KEYS",
    "env_options",
    "has_absorptance",
    "randomization",
]

ACTION_NAMES: tuple[str, ...] = ("power_fraction", "cutoff_ratio", "focus_ratio")
"""The three ground controls, in action-vector order (fixed ones are dropped)."""

ENV_DEFAULTS: dict[str, Any] = {
    "control_interval_s": None,  # None: t_F / 100
    "clip_actions": False,
    "telemetry_delay": False,
    "spectrum_bins": 8,
    "reward_scale": None,  # None: 1 / beta_ref
    "thermal_penalty": 1.0,
    "failure_penalty": 0.0,
    "energy_cost": 0.0,
    "fixed": None,
    "power_fraction_range": [0.0, 1.0],
    "cutoff_ratio_range": [0.3, 1.0],
    "focus_defocus_max": None,  # None: 4 phi d_S / d_DE
    "info_ledger": "end",
}
"""The ``env`` section: every option with its default (see :class:`MDEPEnv`)."""

RANDOMIZATION_KEYS: tuple[str, ...] = ("reflectance", "absorptance", "q0", "payload_ratio")
"""Keys of the ``randomization`` section (see :class:`MDEPEnv`)."""


def _bad(path: str, value: Any, allowed: str) -> ScenarioError:
    return ScenarioError(f"{path} = {short_repr(value)} is out of range; allowed {allowed}")


def _as_float(
    path: str, value: Any, lo: float, hi: float, lo_open: bool = False, hi_open: bool = False
) -> float:
    lb, rb = ("(" if lo_open else "["), (")" if hi_open else "]")
    allowed = f"{lb}{lo:g}, {hi:g}{rb}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating, str)):
        raise ScenarioError(f"{path} = {short_repr(value)} must be a number; allowed {allowed}")
    try:
        x = float(value)
    except ValueError:
        raise ScenarioError(f"{path} = {short_repr(value)} must be a number; allowed {allowed}") from None
    except OverflowError:  # an int beyond the float range
        x = math.inf
    if not math.isfinite(x) or x < lo or x > hi or (lo_open and x == lo) or (hi_open and x == hi):
        raise _bad(path, value, allowed)
    return x


def _as_bool(path: str, value: Any) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ScenarioError(f"{path} = {short_repr(value)} must be a boolean (true/false)")


def _as_int(path: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ScenarioError(f"{path} = {short_repr(value)} must be an integer; allowed [{lo}, {hi}]")
    if not lo <= int(value) <= hi:
        raise _bad(path, value, f"[{lo}, {hi}]")
    return int(value)


def _as_range(path: str, value: Any, lo: float, hi: float) -> tuple[float, float]:
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 2:
        raise ScenarioError(f"{path} = {short_repr(value)} must be a pair [low, high] within [{lo:g}, {hi:g}]")
    a = _as_float(f"{path}[0]", value[0], lo, hi)
    b = _as_float(f"{path}[1]", value[1], lo, hi)
    if not a < b:
        raise ScenarioError(
            f"{path} = {short_repr(value)} must have low < high (a constant control belongs in env.fixed)"
        )
    return a, b


def env_options(raw: Any, kwargs: Mapping[str, Any], t_final_s: float) -> dict[str, Any]:
    """The ``env`` section ``raw`` merged with keyword options, validated (``t_final_s``: the launch duration, s)."""
    raw = raw or {}
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"section 'env' must be a mapping, got {type(raw).__name__}")
    for src in (raw, kwargs):
        unknown = sorted(str(k) for k in set(src) - set(ENV_DEFAULTS))
        if unknown:
            raise ScenarioError(
                f"unknown env option(s) {short_repr(unknown)}; known: {', '.join(ENV_DEFAULTS)}"
            )
    o = {**ENV_DEFAULTS, **raw, **kwargs}
    t_f = t_final_s
    out: dict[str, Any] = {}
    dt = o["control_interval_s"]
    out["control_interval_s"] = (
        t_f / 100.0 if dt is None else _as_float("env.control_interval_s", dt, 0.0, t_f, lo_open=True)
    )
    if t_f / out["control_interval_s"] > 1e6:
        raise _bad(
            "env.control_interval_s", dt, f"[{t_f / 1e6:g}, {t_f:g}] s (at most 1e6 steps per episode)"
        )
    out["clip_actions"] = _as_bool("env.clip_actions", o["clip_actions"])
    out["telemetry_delay"] = _as_bool("env.telemetry_delay", o["telemetry_delay"])
    out["spectrum_bins"] = _as_int("env.spectrum_bins", o["spectrum_bins"], 1, 64)
    rs = o["reward_scale"]
    out["reward_scale"] = None if rs is None else _as_float("env.reward_scale", rs, 0.0, 1e12, lo_open=True)
    out["thermal_penalty"] = _as_float("env.thermal_penalty", o["thermal_penalty"], 0.0, 1e6)
    out["failure_penalty"] = _as_float("env.failure_penalty", o["failure_penalty"], 0.0, 1e6)
    out["energy_cost"] = _as_float("env.energy_cost", o["energy_cost"], 0.0, 1e6)
    out["power_fraction_range"] = _as_range("env.power_fraction_range", o["power_fraction_range"], 0.0, 1.0)
    out["cutoff_ratio_range"] = _as_range("env.cutoff_ratio_range", o["cutoff_ratio_range"], 0.0, 10.0)
    fd = o["focus_defocus_max"]
    out["focus_defocus_max"] = (
        None if fd is None else _as_float("env.focus_defocus_max", fd, 0.0, 0.5, lo_open=True)
    )
    led = o["info_ledger"]
    if led not in ("step", "end", "none"):
        raise ScenarioError(f"env.info_ledger = {short_repr(led)} is not allowed; allowed one of 'step', 'end', 'none'")
    out["info_ledger"] = led
    fixed = o["fixed"]
    if fixed is None:
        fixed = {}
    elif isinstance(fixed, (list, tuple)):
        fixed = {name: None for name in fixed}
    elif not isinstance(fixed, Mapping):
        raise ScenarioError(
            f"env.fixed = {short_repr(fixed)} must be a mapping {{control: value or null}} or a list of controls; "
            f"controls: {', '.join(ACTION_NAMES)}"
        )
    for name in fixed:
        if name not in ACTION_NAMES:
            raise ScenarioError(f"env.fixed has unknown control {short_repr(name)}; allowed {', '.join(ACTION_NAMES)}")
    out["fixed"] = dict(fixed)
    return out


def randomization(
    raw: Any, sail_has_absorptance: bool, where: str = "randomization"
) -> dict[str, tuple[str, float, float]]:
    """Validate a randomization mapping: key -> ("rel", 1 - x, 1 + x), ("abs", lo, hi) or ("log", lo, hi).

    A number x is a relative half-width, a pair [lo, hi] an absolute uniform range, and
    ``{log_uniform: [lo, hi]}`` an absolute log-uniform range (0 < lo). ``sail_has_absorptance``
    (:func:`has_absorptance`) decides whether the absorptance may be drawn.
    """
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"{where} must be a mapping with keys {', '.join(RANDOMIZATION_KEYS)}")
    unknown = sorted(str(k) for k in set(raw) - set(RANDOMIZATION_KEYS))
    if unknown:
        raise ScenarioError(
            f"unknown {where} key(s) {short_repr(unknown)}; known: {', '.join(RANDOMIZATION_KEYS)}"
        )
    abs_range = {
        "reflectance": (0.0, 2.0),
        "absorptance": (0.0, 1.0),
        "q0": (0.0, 1e16),
        "payload_ratio": (0.0, 1e3),
    }
    out: dict[str, tuple[str, float, float]] = {}
    for key, val in raw.items():
        path = f"{where}.{key}"
        if val is None:
            continue
        if isinstance(val, Mapping):
            out[key] = _log_uniform(path, val, abs_range[key])
        elif isinstance(val, Sequence) and not isinstance(val, str):
            lo, hi = abs_range[key]
            if len(val) != 2:
                raise ScenarioError(f"{path} = {short_repr(val)} must be a pair [low, high] within [{lo:g}, {hi:g}]")
            a = _as_float(f"{path}[0]", val[0], lo, hi)
            b = _as_float(f"{path}[1]", val[1], lo, hi)
            if a > b:
                raise ScenarioError(f"{path} = {short_repr(val)} must have low <= high")
            if key == "q0" and a == 0.0:
                raise _bad(f"{path}[0]", val[0], "(0, 1e16] m")
            out[key] = ("abs", a, b)
        else:
            x = _as_float(path, val, 0.0, 1.0, hi_open=True)
            if x > 0.0:
                out[key] = ("rel", 1.0 - x, 1.0 + x)
    if "absorptance" in out and not sail_has_absorptance:
        raise ScenarioError(
            f"{where}.absorptance needs a sail with an absorptance: a 'thermal' section with model 'band', "
            "or sail.mirror 'constant' or 'band'"
        )
    return out


def _log_uniform(path: str, val: Mapping[str, Any], rng: tuple[float, float]) -> tuple[str, float, float]:
    """``{log_uniform: [lo, hi]}``: an absolute value with ln(x) ~ U(ln lo, ln hi), 0 < lo <= hi."""
    lo, hi = max(rng[0], 0.0), rng[1]
    allowed = f"{{log_uniform: [low, high]}} with 0 < low <= high <= {hi:g}"
    if set(val) != {"log_uniform"}:
        raise ScenarioError(f"{path} = {dict(val)!r} is not allowed; allowed {allowed}")
    pair = val["log_uniform"]
    if not isinstance(pair, Sequence) or isinstance(pair, str) or len(pair) != 2:
        raise ScenarioError(f"{path}.log_uniform = {pair!r} must be a pair [low, high]; allowed {allowed}")
    a = _as_float(f"{path}.log_uniform[0]", pair[0], lo, hi, lo_open=True)
    b = _as_float(f"{path}.log_uniform[1]", pair[1], lo, hi, lo_open=True)
    if a > b:
        raise ScenarioError(f"{path}.log_uniform = {pair!r} must have low <= high")
    return ("log", a, b)


def has_absorptance(extra: Mapping[str, Any], sail_mirror: str) -> bool:
    """Whether the sail has an absorptance to draw: a band thermal model in ``extra``, or a constant or band sail."""
    th = extra.get("thermal")
    if "thermal" in extra and (th or {}).get("model", "band") == "band":
        return True
    return sail_mirror in ("constant", "band")
