"""What a ground-station controller may know, and the episode runner that enforces it.

A non-privileged controller never receives the env, the simulator or ``info``. At launch it
gets a :class:`GroundSetup` (the task's nominal design values and the action mapping); at each
decision a :class:`GroundView`: the observation (delayed by the light time where the task has
telemetry delay), the ground clock, and the commands it already sent. The physical telemetry
in the view (``beta_seen`` ...) is decoded from the observation alone, with the nominal
normalisations the env uses. The true state stays in ``info``, which the runner logs into an
:class:`agents.common.EpisodeRecord` and hands only to controllers marked ``privileged``.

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

from agents.common import EpisodeRecord, finish_record
from mdep_env.envs.tasks import TASKS

__all__ = ["GroundPolicy", "GroundSetup", "GroundView", "run_ground_episode", "setup_of"]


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
    gm = s.ground_mirror
    b = 0.0 if gm.mirror == "none" else gm.fill_factor * (gm.reflectance if gm.mirror == "constant" else 1.0)
    return GroundSetup(
        env_id=env_id,
        scenario=s,
        telemetry_delay=bool(e.options["telemetry_delay"]),
        t_final_s=float(s.launch.t_final_s),
        control_interval_s=float(e.options["control_interval_s"]),
        n_steps=int(e.n_steps),
        beta_ref=float(e.beta_ref),
        T_limit_K=lim,
        p_max_W=float(s.laser.power_W) / max(1.0 - b, 1e-3),
        power_W=float(s.laser.power_W),
        action_names=tuple(e.action_names),
        to_action=e.controls_to_action,
        to_controls=e.action_to_controls,
        prior=TASKS[env_id].prior if env_id in TASKS else (),
    )


def decode(obs: np.ndarray, setup: GroundSetup, t_s: float, step: int, commands) -> GroundView:
    """The ground view of an observation (the env's normalisations, inverted with nominal values)."""
    o = np.asarray(obs, dtype=np.float64)
    lt = float(o[4]) * 0.1 * setup.t_final_s
    lim = setup.T_limit_K
    return GroundView(
        obs=np.asarray(obs),
        t_s=float(t_s),
        step=int(step),
        commands=commands,
        beta_seen=float(o[1]) * setup.beta_ref,
        light_time_seen_s=lt,
        T_seen_K=float(o[5]) * lim if lim else math.nan,
        T_peak_seen_K=float(o[6]) * lim if lim else math.nan,
        power_seen_W=float(o[7]) * setup.p_max_W,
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


def run_ground_episode(
    env: gym.Env, policy: GroundPolicy, seed: int, env_id: str = "", setup: GroundSetup | None = None
) -> EpisodeRecord:
    """Run one episode from ``reset(seed=seed)``: the policy sees only the ground view (privileged
    policies also get ``info``); the record holds the true state from ``info``."""
    obs, info = env.reset(seed=seed)
    setup = setup or setup_of(env, env_id)
    policy.reset(setup)
    priv = bool(getattr(policy, "privileged", False))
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
