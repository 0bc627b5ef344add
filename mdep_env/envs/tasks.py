"""The benchmark's control tasks: registered Gymnasium ids, each with what the ground may know.

A task is data: the scenario, its overrides and randomisation, the env options, and the
**ground view** - the quantities a ground-station controller may use when it acts. The
evaluation (:mod:`agents.benchmark`) hands a non-privileged controller only these; the true
sail state stays in ``info`` for logging. A controller that reads ``info`` is privileged.

Ground-side quantities (:data:`GROUND_QUANTITIES`):

| name               | what it is                                                             |
|--------------------|------------------------------------------------------------------------|
| `observation`      | the env's observation vector (with telemetry delay where the task has it) |
| `ground_clock`     | the ground time t of the present decision (s); also observation entry 3 |
| `commands_sent`    | every command the controller itself sent, with its ground time          |
| `nominal_scenario` | the task's nominal scenario (the design values, not the episode's draw) |
| `prior`            | the task's declared prior over the episode's unknowns (:attr:`Task.prior`)  |

Tasks (registered by :mod:`mdep_env.envs.registration`):

| id | scenario, overrides | telemetry | status |
|----|---------------------|-----------|--------|
| `MDEP-v0` | `mdep_default` (q0 = 3.5e7 m, light time 0.12 s) | present state | nearly solved |
| `MDEP-Delayed-v0` | q0 = 2.69e9 m (light time 9 s at launch), launch power 0.3 | delayed by q/c | new |
| `MDEP-Identify-v0` | as Delayed, the laser dark before t = 0 | delayed by q/c | new |

Randomised per episode:

| id | draws |
|----|-------|
| `MDEP-v0` | nothing (one deterministic episode) |
| `MDEP-Delayed-v0` | in-band absorptance A, log-uniform 1e-6 .. 1e-5 |
| `MDEP-Identify-v0` | A as Delayed; payload ratio U(0, 1); sail R and M_DE fill factor x U(0.95, 1.05); |
|                    | q0 x U(0.8, 1.2) |

Why these (docs/benchmark.md has the measurements): on MDEP-v0 every sensible controller is
within 1-2 % of the optimum. With a long light time the ground sees the sail's temperature a
round trip after it commanded the light that caused it, and with an unknown absorptance it
cannot know in advance how hot a power makes the sail (the in-band absorptance of a dielectric
stack is uncertain by an order of magnitude: the band model's "low" 1e-6 and "nominal" 1e-5).
``MDEP-Identify-v0`` removes the launch light (no information for a full round trip) and draws
the mass and the mirrors too, which change both the thrust and the heating.

**The declared prior** (:attr:`Task.prior`, a tuple of :class:`Unknown`) is the randomisation
restated as what the ground may know before launch: each unknown's name, distribution and range,
and how it enters the launch. A ground controller that identifies the sail
(:mod:`agents.controllers.estimator`) knows this and nothing else about the draw.
``tests/envs/test_tasks.py`` checks it against the randomisation section, so the two cannot drift.

| unknown | enters the launch as |
|---|---|
| `absorptance_in_band` | the sail's in-band absorptance A (band model), drawn as is |
| `payload_ratio` | eta: the sail's mass is m_S (1 + eta) |
| `sail_reflectance_factor` | f_S: every sail reflectance x f_S, clipped to R <= 1 - A |
| `ground_reflectance_factor` | f_G: the M_DE fill factor b = min(1, b_nominal f_G) |
| `q0_factor` | f_q: the launch distance q0 = q0_nominal f_q |
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["GROUND_QUANTITIES", "TASKS", "Task", "Unknown", "task"]

GROUND_QUANTITIES: tuple[str, ...] = ("observation", "ground_clock", "commands_sent", "nominal_scenario", "prior")
"""Every quantity a ground view may list (see the module docstring)."""

DISTRIBUTIONS: tuple[str, ...] = ("uniform", "log_uniform")


@dataclass(frozen=True)
class Unknown:
    """One unknown of an episode as the ground knows it before launch: a name, a distribution and its range.

    Attributes
    ----------
    name : str
        One of ``absorptance_in_band``, ``payload_ratio``, ``sail_reflectance_factor``,
        ``ground_reflectance_factor``, ``q0_factor`` (module docstring: how each enters the launch).
    distribution : str
        ``uniform`` on [low, high], or ``log_uniform`` (ln x uniform on [ln low, ln high]).
    low, high : float
        The range (absolute values; factors are dimensionless, the absorptance a fraction).
    """

    name: str
    distribution: str
    low: float
    high: float

    def __post_init__(self) -> None:
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(f"Unknown.distribution = {self.distribution!r}; allowed {', '.join(DISTRIBUTIONS)}")
        if not self.low <= self.high or (self.distribution == "log_uniform" and self.low <= 0.0):
            raise ValueError(f"Unknown {self.name}: [{self.low}, {self.high}] is not a valid {self.distribution} range")


@dataclass(frozen=True)
class Task:
    """One benchmark task.

    Attributes
    ----------
    env_id : str
        The Gymnasium id.
    scenario : str
        Scenario name under ``configs/scenarios``.
    overrides : dict
        Dotted scenario overrides (JSON values).
    options : dict
        ``MDEPEnv`` keyword options (the ``env`` section), e.g. ``telemetry_delay``.
    randomization : dict or None
        The randomisation section (None: the scenario's own).
    ground_view : tuple of str
        What a non-privileged controller may use (names of :data:`GROUND_QUANTITIES`).
    randomized : bool
        Whether episodes differ with the seed (False: one deterministic episode).
    prior : tuple of Unknown
        The declared prior over the episode's unknowns (empty: nothing drawn), ground knowledge.
    summary : str
        One line for tables.
    """

    env_id: str
    scenario: str
    overrides: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    randomization: dict[str, Any] | None = None
    ground_view: tuple[str, ...] = GROUND_QUANTITIES
    randomized: bool = False
    summary: str = ""
    prior: tuple[Unknown, ...] = ()

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``MDEPEnv`` (JSON-serialisable, as ``EnvSpec.to_json`` expects)."""
        kw: dict[str, Any] = {"scenario": self.scenario}
        if self.overrides:
            # not ``overrides``: Gymnasium's make would let a user's ``overrides`` replace them (MDEPEnv merges)
            kw["task_overrides"] = dict(self.overrides)
        if self.randomization is not None:
            kw["randomization"] = dict(self.randomization)
        kw.update(self.options)
        return kw

    @property
    def telemetry_delay(self) -> bool:
        """Whether the observation shows the sail as the ground sees it (delayed by the light time)."""
        return bool(self.options.get("telemetry_delay", False))


# the long-light-time launch of the feasibility study (issue 11): q0 = 5e-4 light-seconds x c ... 9 s
_FAR = {"launch.q0_m": 2.69e9, "launch.power_fraction": 0.3}
_A_LOG = {"log_uniform": [1.0e-6, 1.0e-5]}
_A_PRIOR = Unknown("absorptance_in_band", "log_uniform", 1.0e-6, 1.0e-5)

TASKS: dict[str, Task] = {
    t.env_id: t
    for t in (
        Task(
            "MDEP-v0",
            "mdep_default",
            summary="the seed's launch with a thermal limit; present-state observation, nothing randomised",
        ),
        Task(
            "MDEP-Delayed-v0",
            "mdep_default",
            overrides=dict(_FAR),
            options={"telemetry_delay": True},
            randomization={"absorptance": dict(_A_LOG)},
            randomized=True,
            summary="light time 9-25 s, telemetry delayed by q/c, absorptance log-uniform 1e-6..1e-5",
            prior=(_A_PRIOR,),
        ),
        Task(
            "MDEP-Identify-v0",
            "mdep_default",
            overrides={**_FAR, "launch.power_fraction": 0.0},
            options={"telemetry_delay": True},
            randomization={
                "absorptance": dict(_A_LOG),
                "payload_ratio": [0.0, 1.0],
                "reflectance": 0.05,
                "q0": 0.2,
            },
            randomized=True,
            summary="as Delayed, laser dark at start; A, payload, reflectances and q0 drawn",
            prior=(
                _A_PRIOR,
                Unknown("payload_ratio", "uniform", 0.0, 1.0),
                Unknown("sail_reflectance_factor", "uniform", 0.95, 1.05),
                Unknown("ground_reflectance_factor", "uniform", 0.95, 1.05),
                Unknown("q0_factor", "uniform", 0.8, 1.2),
            ),
        ),
    )
}
"""The benchmark tasks by id."""


def task(env_id: str) -> Task:
    """The task of an id (``KeyError`` naming the known ids)."""
    if env_id not in TASKS:
        raise KeyError(f"unknown task {env_id!r}; known: {', '.join(TASKS)}")
    return TASKS[env_id]
