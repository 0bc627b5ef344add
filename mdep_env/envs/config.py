"""The env's side of the ``env`` and ``randomization`` sections: the env's loader and the randomisation box.

The sections' types and ranges are checked below the physics (:mod:`mdep_env.scenario.env_section`,
for every scenario); what needs the physics - whether every draw of the randomisation box fits the
solver budget - is checked here, by :func:`load_env_scenario` and the env. Every error is a
:class:`~mdep_env.scenario.ScenarioError` that names the field and the allowed values.
"""

from __future__ import annotations

import copyreg
import itertools
import math
from collections.abc import Mapping
from typing import Any

from mdep_env.scenario import Scenario, ScenarioError, Section, load_scenario
from mdep_env.scenario.env_section import (
    ACTION_NAMES,
    ENV_DEFAULTS,
    RANDOMIZATION_KEYS,
    env_options,
    has_absorptance,
    randomization,
)

__all__ = [
    "ACTION_NAMES",
    "ENV_DEFAULTS",
    "RANDOMIZATION_KEYS",
    "check_randomization_budget",
    "check_scenario_randomization",
    "drawn_overrides",
    "load_env_scenario",
]

_CONTROL_FIELD = {
    "power_fraction": "launch.power_fraction",
    "cutoff_ratio": "ground_mirror.cutoff_ratio",
    "focus_ratio": "launch.focus_ratio",
}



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
    """Load a scenario for the env: every section validated, the randomisation box against the solver budget.

    :func:`mdep_env.scenario.load_scenario` checks the ``env``, ``randomization`` and ``thermal``
    sections' types and ranges; this loader (the env's, and the commands that run a scenario)
    adds the check that needs the physics: :func:`check_scenario_randomization`.
    """
    return load_scenario(scenario, overrides, check=check_scenario_randomization)


def check_scenario_randomization(s: Scenario) -> None:
    """Refuse a scenario whose ``randomization`` section draws past the solver budget (one-line ScenarioError).

    The env checks again with its own record level and sail (:meth:`MDEPEnv._check_box`).
    """
    rand = _randomization(s.extra.get("randomization"), s)
    if rand:
        tel = (s.extra.get("env") or {}).get("telemetry_delay") is True
        check_randomization_budget(s, rand, record="spectrum" if tel else None)


def _env_options(s: Scenario, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Validate the ``env`` section merged with keyword options."""
    return env_options(s.extra.get("env"), kwargs, s.launch.t_final_s)


def _randomization(
    raw: Any, s: Scenario, where: str = "randomization"
) -> dict[str, tuple[str, float, float]]:
    """Validate a randomization mapping for scenario ``s`` (see :func:`mdep_env.scenario.env_section.randomization`)."""
    return randomization(raw, has_absorptance(s.extra, s.sail.mirror), where)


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
    # imported on use, not to dodge a cycle (there is none): numba loads only when a box is checked,
    # so `mdep simulate` refuses a bad input before it pays for the compiler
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
