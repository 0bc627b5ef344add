"""The policy interface, the structured action wrapper used for PPO, and the episode runner.

Policy interface (baselines and trained policies alike)::

    policy.reset(env)                       # at every episode start; env: the (wrapped) MDEP env
    action = policy.predict(obs, info)      # normalised env action in [-1, 1]^n

``predict(obs, info=None, deterministic=True)`` returns the action of the env's own
action space (``env.action_space``), so any policy runs on a plain ``gymnasium.make(...)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = [
    "Policy",
    "StructuredActionWrapper",
    "EpisodeRecord",
    "cutoff_threshold",
    "run_episode",
    "structured_to_controls",
]

# observation layout of MDEPEnv (docs/env.md)
OBS_BETA = 1
OBS_ELAPSED = 3
OBS_LIGHT_TIME = 4
OBS_T = 5
OBS_T_PEAK_STEP = 6

# structured action: cut-off margin range over the Doppler threshold
MARGIN_LO = 1.01
MARGIN_HI = 1.06


def cutoff_threshold(beta: float) -> float:
    """The lowest safe M_DE cut-off w_c / w_L: 0.5 / sqrt(D(beta)) with D = (1 - beta) / (1 + beta).

    Light M_DE reflects at the cut-off w_c comes back to a sail receding at beta at
    w_c sqrt(D) in the sail frame; below w_L / 2 (the band edge) it would be absorbed.
    """
    b = min(max(float(beta), 0.0), 0.999)
    return 0.5 * math.sqrt((1.0 + b) / (1.0 - b))


def _unwrapped(env):
    return env.unwrapped if env is not None else None


class Policy:
    """Base class: a launch controller. Subclasses implement :meth:`controls` (physical) or :meth:`predict`."""

    name = "policy"

    def __init__(self) -> None:
        self._env = None

    def reset(self, env: gym.Env | None = None) -> None:
        """Start an episode on ``env`` (used to map physical controls to the env's normalised action)."""
        if env is not None:
            self._env = _unwrapped(env)

    # physical controls -> env action
    def to_action(self, controls: dict[str, float]) -> np.ndarray:
        env = self._env
        if env is None:
            raise RuntimeError(f"{self.name}: call reset(env) before predict()")
        c = dict(controls)
        if "focus_ratio" not in c:
            c["focus_ratio"] = 1.0  # optimal focus
        return env.controls_to_action(c).astype(np.float32)

    def controls(self, obs: np.ndarray, info: dict[str, Any] | None) -> dict[str, float]:
        raise NotImplementedError

    def predict(self, obs: np.ndarray, info: dict[str, Any] | None = None, deterministic: bool = True) -> np.ndarray:
        return self.to_action(self.controls(obs, info))


def structured_to_controls(a: np.ndarray, beta: float) -> dict[str, float]:
    """Map the 2-d structured action (power, cut-off margin) in [-1, 1] to physical controls.

    power fraction = (a0 + 1) / 2; cut-off = margin * cutoff_threshold(beta) with
    margin = MARGIN_LO + (a1 + 1) / 2 (MARGIN_HI - MARGIN_LO); focus optimal.
    """
    a = np.clip(np.asarray(a, dtype=np.float64).reshape(-1), -1.0, 1.0)
    p = 0.5 * (a[0] + 1.0)
    m = MARGIN_LO + 0.5 * (a[1] + 1.0) * (MARGIN_HI - MARGIN_LO)
    return {"power_fraction": float(p), "cutoff_ratio": float(m * cutoff_threshold(beta)), "focus_ratio": 1.0}


class StructuredActionWrapper(gym.Wrapper):
    """The action space PPO learns in: Box(-1, 1, (2,)) = (power fraction, cut-off margin).

    The cut-off is commanded as a margin (1.01 to 1.06) over the Doppler threshold
    0.5 / sqrt(D(beta)) at the sail's present beta, decoded from the observation
    (``obs[1] * beta_ref``); the focus is held at the optimum. This is prior knowledge
    put in the action parametrisation: a cut-off below the threshold lets the recycled
    light come back below the sail's band and destroys it within a step.

    Reward for training: the env's reward (velocity gain minus the env's thermal
    penalty) plus a shaping term ``-shaping_penalty * max(0, T_peak_step / (shaping_margin T_limit) - 1)``,
    which makes the policy keep a safety margin below the limit. ``info["env_reward"]``
    keeps the env's own reward.
    """

    def __init__(self, env: gym.Env, shaping_penalty: float = 0.0, shaping_margin: float = 1.0) -> None:
        super().__init__(env)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.shaping_penalty = float(shaping_penalty)
        self.shaping_margin = float(shaping_margin)
        self._beta_ref = float(env.unwrapped.beta_ref)
        self._obs = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action):
        beta = float(self._obs[OBS_BETA]) * self._beta_ref
        ctl = structured_to_controls(action, beta)
        obs, reward, terminated, truncated, info = self.env.step(self.env.unwrapped.controls_to_action(ctl))
        self._obs = obs
        info["env_reward"] = reward
        tp, lim = info.get("T_peak_step_K"), info.get("T_limit_K")
        if self.shaping_penalty > 0.0 and tp is not None and lim:
            reward = reward - self.shaping_penalty * max(0.0, tp / (self.shaping_margin * lim) - 1.0)
        return obs, float(reward), terminated, truncated, info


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

def run_episode(env: gym.Env, policy, seed: int, env_id: str = "", options: dict | None = None) -> EpisodeRecord:
    """Run one episode of ``policy`` on ``env`` from ``reset(seed=seed)`` and record it."""
    obs, info = env.reset(seed=seed, options=options)
    policy.reset(env)
    rec = EpisodeRecord(policy=getattr(policy, "name", type(policy).__name__), env_id=env_id, seed=seed)
    rec.parameters = dict(info.get("parameters") or {})
    rec.T_limit_K = info.get("T_limit_K")

    rec.log_step(info)
    while True:
        action = policy.predict(obs, info, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        rec.rewards.append(float(reward))
        rec.log_step(info)
        if terminated or truncated:
            break
    finish_record(rec, info, terminated)
    return rec
