"""What a ground-station controller may know, the policy bases, the episode record and the one runner.

A non-privileged controller never receives the env, the simulator or ``info``. At launch it
gets a :class:`GroundSetup` (the task's nominal design values and the action mapping); at each
decision a :class:`GroundView`: the observation (delayed by the light time where the task has
telemetry delay), the ground clock, and the commands it already sent. The physical telemetry
in the view (``beta_seen`` ...) is decoded from the observation alone, with the nominal
normalisations the env uses. The true state stays in ``info``, which the runner logs into an
:class:`EpisodeRecord` and hands only to controllers marked ``privileged``.

Two interfaces, one runner (:func:`run_ground_episode`): a :class:`GroundPolicy` acts on the
:class:`GroundView`; a :class:`Policy` (the env-side interface of the training wrappers and the
older baselines: ``reset(env)``, ``predict(obs, info)``) is a :class:`PrivilegedPolicy` that decides
from the observation and the true ``info``. :func:`run_episode` runs the latter by the same loop.

With ``telemetry_delay=True`` the observation is the newest solver node whose light has reached
the ground, and entry 6 the highest node temperature heard since the previous decision (see the
MDEP-v0 docstring): nothing the ground has not seen yet enters the view.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from mdep_env.envs.layout import (  # the env's observation layout (its one home)
    OBS_BETA,
    OBS_ELAPSED,
    OBS_LIGHT_TIME,
    OBS_POWER,
    OBS_T,
    OBS_T_PEAK_STEP,
)
from mdep_env.envs.tasks import TASKS

__all__ = [
    "EpisodeRecord",
    "GroundPolicy",
    "GroundSetup",
    "GroundView",
    "Policy",
    "PrivilegedPolicy",
    "cutoff_threshold",
    "run_episode",
    "run_ground_episode",
    "setup_of",
    "step_at",
]



def step_at(t_s: float, dt_s: float) -> int:
    """The control step in force at time ``t_s`` (s): ``floor(t / dt)``, a time a few ulps below a grid
    point counted as the grid point. The clocks reach a grid time a few ulps early or late, depending on
    where the solver's steps end, and a plain floor then takes the step before (issue 25)."""
    return math.floor(float(t_s) / float(dt_s) + 1e-9)


def cutoff_threshold(beta: float) -> float:
    """The lowest safe M_DE cut-off w_c / w_L: 0.5 / sqrt(D(beta)) with D = (1 - beta) / (1 + beta).

    Light M_DE reflects at the cut-off w_c comes back to a sail receding at beta at
    w_c sqrt(D) in the sail frame; below w_L / 2 (the band edge) it would be absorbed.
    """
    b = min(max(float(beta), 0.0), 0.999)
    return 0.5 * math.sqrt((1.0 + b) / (1.0 - b))


@dataclass
class EpisodeRecord:
    """One episode: per-step physical values (index 0 = reset) and the summary."""

    policy: str
    env_id: str
    seed: int
    t_s: list[float] = field(default_factory=list)
    beta: list[float] = field(default_factory=list)
    T_K: list[float] = field(default_factory=list)
    T_peak_step_K: list[float] = field(default_factory=list)
    power_fraction: list[float] = field(default_factory=list)
    cutoff_ratio: list[float] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    delta_v_over_c: float = 0.0
    T_peak_K: float = 0.0
    T_limit_K: float | None = None
    laser_energy_J: float = 0.0
    terminated: bool = False
    parameters: dict[str, float] = field(default_factory=dict)

    def log_step(self, info: dict[str, Any]) -> None:
        """Append the true state of one ``info`` (reset or step) to the trajectories (NaN where absent)."""
        nan = float("nan")
        self.t_s.append(float(info["t_s"]))
        self.beta.append(float(info["beta"]))
        tk, tp = info.get("T_K"), info.get("T_peak_step_K")
        self.T_K.append(float(tk) if tk is not None else nan)
        self.T_peak_step_K.append(float(tp) if tp is not None else nan)
        c = info.get("controls") or {}
        self.power_fraction.append(float(c.get("power_fraction", nan)))
        self.cutoff_ratio.append(float(c.get("cutoff_ratio", nan)))

    @property
    def violation(self) -> bool:
        """Peak temperature of the episode above the thermal limit (or the sail destroyed)."""
        if self.T_limit_K is None:
            return False
        return bool(self.terminated or self.T_peak_K > self.T_limit_K)

    @property
    def episode_return(self) -> float:
        return float(sum(self.rewards))

    def summary(self) -> dict[str, Any]:
        return {
            "policy": self.policy,
            "env_id": self.env_id,
            "seed": self.seed,
            "delta_v_over_c": self.delta_v_over_c,
            "T_peak_K": self.T_peak_K,
            "violation": self.violation,
            "terminated": self.terminated,
            "laser_energy_J": self.laser_energy_J,
            "return": self.episode_return,
        }


def _emitted_J(info: dict[str, Any]) -> float:
    led = info.get("ledger") or {}
    for key in ("emitted_J", "laser_emitted_J", "emitted"):
        if key in led:
            return float(led[key])
    return float("nan")



def finish_record(rec: EpisodeRecord, info: dict[str, Any], terminated: bool) -> None:
    """Book an episode's last info into its record (final Delta v/c, peak T, laser energy)."""
    rec.terminated = bool(terminated)
    rec.delta_v_over_c = float(info["delta_v_over_c"])
    tp = info.get("T_peak_K")
    rec.T_peak_K = float(tp) if tp is not None else float("nan")
    rec.laser_energy_J = _emitted_J(info)




@dataclass(frozen=True)
class GroundSetup:
    """What the ground knows before launch: the task's nominal design and the action mapping.

    Attributes
    ----------
    env_id : str
        Task id.
    scenario : mdep_env.scenario.Scenario
        The nominal scenario (design values, not the episode's draw).
    telemetry_delay : bool
        Whether the observation is the sail as seen from the ground (delayed by q/c).
    t_final_s, control_interval_s : float
        Launch duration and decision interval (s).
    n_steps : int
        Decisions per launch.
    beta_ref : float
        Observation scale of beta.
    T_limit_K : float or None
        Thermal limit (K); None without a thermal model.
    p_max_W : float
        Observation scale of the beam power at the sail (W).
    power_W : float
        Full laser power P0 (W).
    action_names : tuple of str
        Free controls, in action order.
    to_action : callable
        Physical controls (dict) -> normalised action (the env's own mapping, no state).
    to_controls : callable
        Normalised action -> physical controls.
    prior : tuple of mdep_env.envs.tasks.Unknown
        The task's declared prior over the episode's unknowns (empty off the task list or when nothing is drawn).
    """

    env_id: str
    scenario: Any
    telemetry_delay: bool
    t_final_s: float
    control_interval_s: float
    n_steps: int
    beta_ref: float
    T_limit_K: float | None
    p_max_W: float
    power_W: float
    action_names: tuple[str, ...]
    to_action: Callable[[dict[str, float]], np.ndarray]
    to_controls: Callable[[np.ndarray], dict[str, float]]
    prior: tuple = ()


@dataclass
class GroundView:
    """The ground's knowledge at one decision.

    Attributes
    ----------
    obs : ndarray
        The env's observation.
    t_s : float
        Ground clock (s).
    step : int
        Decisions taken so far.
    commands : list of (float, dict)
        Every command sent, as (ground time s, physical controls).
    beta_seen, light_time_seen_s, T_seen_K, T_peak_seen_K, power_seen_W : float
        Telemetry decoded from the observation (at sail time ``t_seen_s``).
    t_seen_s : float
        Sail time of the telemetry: ``t - light_time_seen`` with delay, ``t`` without.
    """

    obs: np.ndarray
    t_s: float
    step: int
    commands: list[tuple[float, dict[str, float]]] = field(default_factory=list)
    beta_seen: float = 0.0
    light_time_seen_s: float = 0.0
    T_seen_K: float = math.nan
    T_peak_seen_K: float = math.nan
    power_seen_W: float = 0.0
    t_seen_s: float = 0.0

    def command_at(self, t_ground_s: float, name: str = "power_fraction", default: float = 0.0) -> float:
        """The value of a control in force at a ground time (``default`` before the first command)."""
        v = default
        for tc, c in self.commands:
            if tc <= t_ground_s + 1e-9:
                v = c.get(name, v)
            else:
                break
        return v


def setup_of(env: gym.Env, env_id: str = "") -> GroundSetup:
    """The ground setup of an env: its nominal scenario, constants and action mapping (no state)."""
    e = env.unwrapped
    s = e.scenario
    env_id = env_id or (env.spec.id if env.spec is not None else "")
    th = s.extra.get("thermal") or {}
    lim = float(th["limit_K"]) if "thermal" in s.extra and th.get("limit_K") is not None else None
    if "thermal" in s.extra and lim is None:
        lim = 1000.0
    return GroundSetup(
        env_id=env_id,
        scenario=s,
        telemetry_delay=bool(e.options["telemetry_delay"]),
        t_final_s=float(s.launch.t_final_s),
        control_interval_s=float(e.options["control_interval_s"]),
        n_steps=int(e.n_steps),
        beta_ref=float(e.beta_ref),
        T_limit_K=lim,
        p_max_W=float(e.power_scale_W),  # the env's own scale (one home of M_DE's round-trip factor)
        power_W=float(s.laser.power_W),
        action_names=tuple(e.action_names),
        to_action=e.controls_to_action,
        to_controls=e.action_to_controls,
        prior=TASKS[env_id].prior if env_id in TASKS else (),
    )


def decode(obs: np.ndarray, setup: GroundSetup, t_s: float, step: int, commands) -> GroundView:
    """The ground view of an observation (the env's normalisations, inverted with nominal values)."""
    o = np.asarray(obs, dtype=np.float64)
    lt = float(o[OBS_LIGHT_TIME]) * 0.1 * setup.t_final_s
    lim = setup.T_limit_K
    return GroundView(
        obs=np.asarray(obs),
        t_s=float(t_s),
        step=int(step),
        commands=commands,
        beta_seen=float(o[OBS_BETA]) * setup.beta_ref,
        light_time_seen_s=lt,
        T_seen_K=float(o[OBS_T]) * lim if lim else math.nan,
        T_peak_seen_K=float(o[OBS_T_PEAK_STEP]) * lim if lim else math.nan,
        power_seen_W=float(o[OBS_POWER]) * setup.p_max_W,
        t_seen_s=float(t_s) - lt if setup.telemetry_delay else float(t_s),
    )


class GroundPolicy:
    """A controller on the ground view. Subclasses implement :meth:`controls` (physical) or :meth:`act`.

    Class attributes label the controller for the benchmark tables: ``privileged`` (reads the
    true state or the episode's parameters), ``model_based`` (runs the simulator online),
    ``learned`` (a trained network).
    """

    name = "ground_policy"
    privileged = False
    model_based = False
    learned = False

    def __init__(self) -> None:
        self.setup: GroundSetup | None = None

    def reset(self, setup: GroundSetup | None = None) -> None:
        """Start an episode (the setup holds the nominal design and the action mapping)."""
        if setup is not None:
            self.setup = setup

    def controls(self, view: GroundView) -> dict[str, float]:
        raise NotImplementedError

    def act(self, view: GroundView) -> np.ndarray:
        c = dict(self.controls(view))
        c.setdefault("focus_ratio", 1.0)  # the optimal focus
        return np.asarray(self.setup.to_action(c), dtype=np.float32)


class PrivilegedPolicy(GroundPolicy):
    """A controller that also reads the true ``info`` and the episode's seed and parameters."""

    privileged = True

    def start(self, seed: int, info: dict[str, Any]) -> None:
        """Called after :meth:`reset` with the episode's seed and the reset info (parameters)."""

    def act_privileged(self, view: GroundView, info: dict[str, Any]) -> np.ndarray:
        return self.act(view)


class Policy(PrivilegedPolicy):
    """An env-side controller: decides from the observation and the true ``info`` (so privileged).

    The interface of the training wrappers and of :mod:`agents.baselines`::

        policy.reset(env)                       # at every episode start (the env, or its GroundSetup)
        action = policy.predict(obs, info)      # normalised env action in [-1, 1]^n

    Subclasses implement :meth:`controls` (physical controls from ``obs`` and ``info``) or
    :meth:`predict`. On the runner (:func:`run_episode`, :func:`run_ground_episode`) it sees the
    observation and the ``info`` of each step, as on the env itself.
    """

    name = "policy"

    def reset(self, env: gym.Env | GroundSetup | None = None) -> None:
        """Start an episode on ``env`` (its :func:`setup_of` maps physical controls to the env's action)."""
        if isinstance(env, GroundSetup):
            self.setup = env
        elif env is not None:
            self.setup = setup_of(env)

    def to_action(self, controls: dict[str, float]) -> np.ndarray:
        """Physical controls -> the env's normalised action (focus optimal unless given)."""
        if self.setup is None:
            raise RuntimeError(f"{self.name}: call reset(env) before predict()")
        c = dict(controls)
        c.setdefault("focus_ratio", 1.0)  # the optimal focus
        return np.asarray(self.setup.to_action(c)).astype(np.float32)

    def beta_of(self, obs: np.ndarray, info: dict[str, Any] | None) -> float:
        """The sail's beta: the true one of ``info``, else decoded from the observation."""
        if info is not None and info.get("beta") is not None:
            return float(info["beta"])
        return float(obs[OBS_BETA]) * float(self.setup.beta_ref)

    def time_of(self, obs: np.ndarray, info: dict[str, Any] | None) -> float:
        """The clock (s): ``info``'s, else decoded from the observation."""
        if info is not None and info.get("t_s") is not None:
            return float(info["t_s"])
        return float(obs[OBS_ELAPSED]) * float(self.setup.t_final_s)

    def controls(self, obs: np.ndarray, info: dict[str, Any] | None) -> dict[str, float]:  # type: ignore[override]
        raise NotImplementedError

    def predict(self, obs: np.ndarray, info: dict[str, Any] | None = None, deterministic: bool = True) -> np.ndarray:
        return self.to_action(self.controls(obs, info))

    def act(self, view: GroundView) -> np.ndarray:
        return self.predict(view.obs, None)

    def act_privileged(self, view: GroundView, info: dict[str, Any]) -> np.ndarray:
        return self.predict(view.obs, info)


def run_ground_episode(
    env: gym.Env,
    policy: GroundPolicy,
    seed: int,
    env_id: str = "",
    setup: GroundSetup | None = None,
    options: dict | None = None,
) -> EpisodeRecord:
    """Run one episode from ``reset(seed=seed, options=options)``: the policy sees only the ground view
    (privileged policies also get ``info``); the record holds the true state from ``info``."""
    obs, info = env.reset(seed=seed, options=options)
    setup = setup or setup_of(env, env_id)
    policy.reset(setup)
    # an env-side Policy decides from (obs, info) by its interface, whatever its label says it reads
    priv = bool(getattr(policy, "privileged", False)) or isinstance(policy, Policy)
    if priv:
        policy.start(seed, info)
    rec = EpisodeRecord(policy=policy.name, env_id=setup.env_id, seed=seed)
    rec.parameters = dict(info.get("parameters") or {})
    rec.T_limit_K = info.get("T_limit_K")
    commands: list[tuple[float, dict[str, float]]] = []

    rec.log_step(info)
    k = 0
    t_ground = 0.0
    while True:
        view = decode(obs, setup, t_ground, k, list(commands))  # a snapshot: views stay as they were
        action = policy.act_privileged(view, info) if priv else policy.act(view)
        commands.append((t_ground, setup.to_controls(np.asarray(action, dtype=np.float64))))
        obs, reward, terminated, truncated, info = env.step(action)
        k += 1
        t_ground = float(info["t_s"])  # the env's clock: the ground and the sail share t
        rec.rewards.append(float(reward))
        rec.log_step(info)
        if terminated or truncated:
            break
    finish_record(rec, info, terminated)
    return rec


def run_episode(env: gym.Env, policy: Policy, seed: int, env_id: str = "", options: dict | None = None) -> EpisodeRecord:
    """Run one episode of an env-side :class:`Policy` from ``reset(seed=seed)`` and record it (the one runner)."""
    return run_ground_episode(env, policy, seed, env_id, options=options)
