"""The ``env`` and ``randomization`` sections of a scenario: options, defaults and their validation.

Parsing lives here so that :mod:`mdep_env.envs.mdep` holds only the environment. Every error is a
:class:`~mdep_env.scenario.ScenarioError` that names the field and the allowed values.
"""

from __future__ import annotations

import copyreg
import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from mdep_env.scenario import Scenario, ScenarioError, Section, load_scenario, short_repr

__all__ = [
    "ACTION_NAMES",
    "ENV_DEFAULTS",
    "RANDOMIZATION_KEYS",
    "check_randomization_budget",
    "drawn_overrides",
    "load_env_scenario",
    "validate_env_section",
    "validate_randomization_section",
]

ACTION_NAMES: tuple[str, ...] = ("power_fraction", "cutoff_ratio", "focus_ratio")
"""The three ground controls, in action-vector order (fixed ones are dropped)."""

_CONTROL_FIELD = {
    "power_fraction": "launch.power_fraction",
    "cutoff_ratio": "ground_mirror.cutoff_ratio",
    "focus_ratio": "launch.focus_ratio",
}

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



def _reduce_section(sec: Section):
    return Section, (dict(sec._values),)


# WORKAROUND (remove when scenario.Section is picklable): Section.__getattr__ recurses when
# pickle/deepcopy look up __setstate__ on an instance whose _values is not set yet, so a Scenario
# (held by the env and the Simulator) cannot be pickled. This reducer rebuilds it from its values.
copyreg.pickle(Section, _reduce_section)



def load_env_scenario(
    scenario: str | Mapping[str, Any] | Scenario = "mdep_default",
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """Load a scenario and apply dotted overrides, including ``env.*``, ``randomization.*`` and ``thermal.*``.

    Every section is validated (:func:`mdep_env.scenario.build_scenario` calls
    :func:`validate_env_section` and :func:`validate_randomization_section`).
    """
    return load_scenario(scenario, overrides)


def validate_env_section(s: Scenario) -> None:
    """Validate the scenario's ``env`` section (unknown keys, types, ranges); raise :class:`ScenarioError`."""
    _env_options(s, {})


def validate_randomization_section(s: Scenario) -> None:
    """Validate the scenario's ``randomization`` section; raise :class:`ScenarioError`.

    Past the types and ranges, the whole box of draws must be within the solver budget
    (:func:`check_randomization_budget`; the env checks again with its own record level and sail).
    """
    rand = _randomization(s.extra.get("randomization"), s)
    if rand:
        tel = (s.extra.get("env") or {}).get("telemetry_delay") is True
        check_randomization_budget(s, rand, record="spectrum" if tel else None)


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


def _env_options(s: Scenario, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Validate the ``env`` section merged with keyword options."""
    raw = s.extra.get("env") or {}
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"section 'env' must be a mapping, got {type(raw).__name__}")
    for src in (raw, kwargs):
        unknown = sorted(str(k) for k in set(src) - set(ENV_DEFAULTS))
        if unknown:
            raise ScenarioError(
                f"unknown env option(s) {short_repr(unknown)}; known: {', '.join(ENV_DEFAULTS)}"
            )
    o = {**ENV_DEFAULTS, **raw, **kwargs}
    t_f = s.launch.t_final_s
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


def _randomization(
    raw: Any, s: Scenario, where: str = "randomization"
) -> dict[str, tuple[str, float, float]]:
    """Validate a randomization mapping: key -> ("rel", 1 - x, 1 + x), ("abs", lo, hi) or ("log", lo, hi).

    A number x is a relative half-width, a pair [lo, hi] an absolute uniform range, and
    ``{log_uniform: [lo, hi]}`` an absolute log-uniform range (0 < lo).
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
    if "absorptance" in out and not _has_absorptance(s):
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


def _has_absorptance(s: Scenario) -> bool:
    th = s.extra.get("thermal")
    if "thermal" in s.extra and (th or {}).get("model", "band") == "band":
        return True
    return s.sail.mirror in ("constant", "band")


# ---------------------------------------------------------------- the randomisation box and the solver budget


def drawn_overrides(
    s: Scenario,
    ground_reflectance_factor: float | None = None,
    q0_m: float | None = None,
    payload_ratio: float | None = None,
) -> dict[str, float]:
    """Scenario overrides of drawn values, clipped as the env applies them (fill factor <= 1, q0 >= 1 mm)."""
    over: dict[str, float] = {}
    if ground_reflectance_factor is not None and s.ground_mirror.mirror != "none":
        over["ground_mirror.fill_factor"] = min(1.0, s.ground_mirror.fill_factor * ground_reflectance_factor)
    if q0_m is not None:
        over["launch.q0_m"] = max(1e-3, q0_m)
    if payload_ratio is not None:
        over["sail.payload_ratio"] = max(0.0, payload_ratio)
    return over


def _draw_bounds(spec: tuple[str, float, float], nominal: float) -> tuple[float, float]:
    kind, lo, hi = spec
    return (nominal * lo, nominal * hi) if kind == "rel" else (lo, hi)


def check_randomization_budget(
    s: Scenario,
    rand: Mapping[str, tuple[str, float, float]],
    where: str = "randomization",
    record: str | None = None,
    sail_reflectance: float | None = None,
) -> None:
    """Refuse a randomisation whose box of draws reaches past the solver budget (one-line ScenarioError).

    The budget estimate (:func:`mdep_env.physics.budget.estimate_work`, ~1 ms) is evaluated at
    every corner of the box spanned by the drawn M_DE reflectance factor, q0 and payload ratio
    (at most 8 corners), with the sail's reflectance at its highest draw. The estimate rises with
    the fill factor and the payload and falls with q0, so the worst draw is a corner; the
    absorptance does not enter it.

    Parameters
    ----------
    s : the nominal scenario (the draws are made around it).
    rand : the validated randomisation (:func:`_randomization`).
    where : what to call the randomisation in the message (``randomization``, ``options.randomization``).
    record : the simulator's record level in the env (``"spectrum"`` with telemetry delay).
    sail_reflectance : the nominal sail mirror's highest reflectance when the env gives the simulator
        a sail of its own (a thermal model's); None: the scenario's sail.
    """
    from mdep_env.physics.budget import estimate_work

    axes: list[tuple[str, str, tuple[float, float]]] = []  # (randomization key, override keyword, bounds)
    if "reflectance" in rand and s.ground_mirror.mirror != "none":
        axes.append(("reflectance", "ground_reflectance_factor", _draw_bounds(rand["reflectance"], 1.0)))
    if "q0" in rand:
        axes.append(("q0", "q0_m", _draw_bounds(rand["q0"], s.launch.q0_m)))
    if "payload_ratio" in rand:
        axes.append(("payload_ratio", "payload_ratio", _draw_bounds(rand["payload_ratio"], s.sail.payload_ratio)))
    r_sail = sail_reflectance
    sail_flat = None if sail_reflectance is None else False  # a sail of its own: no tail lumping assumed
    if "reflectance" in rand:
        if r_sail is None:
            r_sail = s.sail.reflectance if s.sail.mirror in ("constant", "band") else 1.0
        r_sail = min(1.0, r_sail * _draw_bounds(rand["reflectance"], 1.0)[1])
    if not axes and "reflectance" not in rand:
        return  # nothing drawn changes the cost: the nominal scenario's own check decides

    def corner_scenario(values: tuple[float, ...]) -> Scenario:
        over = drawn_overrides(s, **{kw: v for (_, kw, _), v in zip(axes, values, strict=True)})
        try:
            return s.replace(over) if over else s
        except ScenarioError as exc:
            raise ScenarioError(f"{where}: the draw {_describe(over)} is not a valid scenario: {exc}") from None

    worst = None  # (excess ratio, values, estimate)
    for values in itertools.product(*(b for _, _, b in axes)):
        e = estimate_work(corner_scenario(values), record, r_sail, sail_flat)
        if not (e.work <= s.solver.max_work and e.memory_MB <= s.solver.max_memory_MB):  # NaN is refused too
            ratio = max(e.work / s.solver.max_work, e.memory_MB / s.solver.max_memory_MB)
            ratio = ratio if ratio == ratio else math.inf
            if worst is None or ratio > worst[0]:
                worst = (ratio, values, e)
    if worst is None:
        return
    _, values, e = worst
    over = drawn_overrides(s, **{kw: v for (_, kw, _), v in zip(axes, values, strict=True)})
    # the fields to narrow: those whose other end of the range lowers the estimate
    culprits = []
    for i, (key, _, bounds) in enumerate(axes):
        other = list(values)
        other[i] = bounds[1] if values[i] == bounds[0] else bounds[0]
        if estimate_work(corner_scenario(tuple(other)), record, r_sail, sail_flat).work < 0.99 * e.work:
            culprits.append(f"{where}.{key}")
    if not culprits:
        culprits = [f"{where}.{key}" for key, _, _ in axes] or [f"{where}.reflectance"]
    over_work = not e.work <= s.solver.max_work
    knob = "solver.max_work" if over_work else "solver.max_memory_MB"
    limit = s.solver.max_work if over_work else s.solver.max_memory_MB
    drawn = _describe(over)
    if "reflectance" in rand:
        drawn = drawn[:-1] + ("; " if over else "") + f"sail reflectance up to {r_sail:.6g})"
    names = " and ".join(culprits)
    raise ScenarioError(
        f"{names} {'reaches' if len(culprits) == 1 else 'reach'} past the solver budget: at the draw {drawn} "
        f"the estimated work is {e.work:.3g} (about {e.seconds:.3g} s: {e.round_trips:.3g} round trips, up to "
        f"{e.live_components_max:.3g} live components) and the memory {e.memory_MB:.3g} MB, past {knob} = {limit:g}; "
        f"narrow the range of {', '.join(culprits)} or raise {knob}"
    )


def _describe(over: Mapping[str, float]) -> str:
    return "(" + ", ".join(f"{k} = {v:.6g}" for k, v in over.items()) + ")"
