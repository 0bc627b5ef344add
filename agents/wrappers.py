"""The wrappers the agents learn in: action mappings (reproduced by :class:`agents.policy.PPOPolicy`), the
training reward :class:`SafetyMarginReward`, the delay-aware input and the ground-view shield
:class:`GroundShield`. A config names them by their dotted
path (``env_wrapper``); the paths they had before are read too (:data:`agents.train_config.MOVED_WRAPPERS`).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from agents.controllers.ground import cutoff_threshold, setup_of
from agents.controllers.shield import ShieldCore
from agents.controllers.thermostat import FeedbackHeuristic
from agents.delay_aware import InFlightCommands
from mdep_env.envs.layout import OBS_BETA, OBS_LIGHT_TIME

__all__ = [
    "DelayAwareObservation",
    "GroundShield",
    "ResidualFeedbackWrapper",
    "SafetyMarginReward",
    "StructuredActionWrapper",
    "residual_controls",
    "structured_to_controls",
]

# structured action: cut-off margin range over the Doppler threshold
MARGIN_LO = 1.01
MARGIN_HI = 1.06

POWER_LOG2_RANGE = 1.0  # power = heuristic x 2^(a0 * range)
CUTOFF_EXTRA = 0.005  # cut-off = heuristic x (1 + CUTOFF_EXTRA (a1 + 1))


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


def residual_controls(a, base: dict[str, float]) -> dict[str, float]:
    """Residual action (a0, a1) in [-1, 1] on top of the feedback heuristic's controls ``base``.

    power = clip(p_h 2^(a0), 0, 1): a0 = 0 is the heuristic, -1 halves it, +1 doubles it;
    cut-off = c_h (1 + 0.005 (a1 + 1)): never below the heuristic's (the threshold x 1.005).
    """
    a = np.clip(np.asarray(a, dtype=np.float64).reshape(-1), -1.0, 1.0)
    p = float(np.clip(base["power_fraction"] * 2.0 ** (POWER_LOG2_RANGE * a[0]), 0.0, 1.0))
    c = float(base["cutoff_ratio"] * (1.0 + CUTOFF_EXTRA * (a[1] + 1.0)))
    return {"power_fraction": p, "cutoff_ratio": c, "focus_ratio": 1.0}


class ResidualFeedbackWrapper(gym.Wrapper):
    """PPO as a residual on :class:`agents.controllers.thermostat.FeedbackHeuristic` (the heuristic reads ``info``).

    The agent's action Box(-1, 1, (2,)) scales the heuristic's power by 2^a0 and raises its
    cut-off by up to 1 %; the heuristic's command history records the power actually applied.
    Reward: the env's, plus ``-shaping_penalty * max(0, T_peak_step / (shaping_margin T_limit) - 1)``.
    """

    def __init__(
        self, env: gym.Env, shaping_penalty: float = 0.0, shaping_margin: float = 1.0, heuristic: dict | None = None
    ) -> None:
        super().__init__(env)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.shaping_penalty = float(shaping_penalty)
        self.shaping_margin = float(shaping_margin)
        self.heuristic_kwargs = dict(heuristic or {})
        self.heuristic = FeedbackHeuristic(**self.heuristic_kwargs)
        self._obs = None
        self._info = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.heuristic.reset(self.env)
        self._obs, self._info = obs, info
        return obs, info

    def step(self, action):
        base = self.heuristic.controls(self._obs, self._info)
        ctl = residual_controls(action, base)
        self.heuristic.commit(ctl["power_fraction"])
        obs, reward, terminated, truncated, info = self.env.step(self.env.unwrapped.controls_to_action(ctl))
        self._obs, self._info = obs, info
        info["env_reward"] = reward
        tp, lim = info.get("T_peak_step_K"), info.get("T_limit_K")
        if self.shaping_penalty > 0.0 and tp is not None and lim:
            reward = reward - self.shaping_penalty * max(0.0, tp / (self.shaping_margin * lim) - 1.0)
        return obs, float(reward), terminated, truncated, info


class SafetyMarginReward(gym.Wrapper):
    """Training reward aligned with the benchmark's safe score.

    Each step: the env's reward ``- penalty * max(0, T_peak_step / (margin T_limit) - 1)``.
    With ``forfeit=True`` the first step whose true peak passes ``T_limit`` ends the episode
    (``terminated``) and its reward takes back everything the episode earned so far (the env's
    rewards) plus ``violation_penalty``: an overheated launch scores 0 in the benchmark, so
    its training return is never better than ``-violation_penalty``.

    The step's true peak temperature comes from ``info`` (the reward is computed by the
    training loop, not by the controller: the policy itself sees only the observation).
    ``info["env_reward"]`` keeps the env's own reward.
    """

    def __init__(
        self,
        env: gym.Env,
        penalty: float = 20.0,
        margin: float = 0.98,
        forfeit: bool = False,
        violation_penalty: float = 0.0,
    ) -> None:
        super().__init__(env)
        if not (penalty >= 0.0 and 0.0 < margin <= 1.0 and violation_penalty >= 0.0):
            raise ValueError(
                f"SafetyMarginReward: penalty >= 0, 0 < margin <= 1, violation_penalty >= 0 "
                f"(got {penalty}, {margin}, {violation_penalty})"
            )
        self.penalty = float(penalty)
        self.margin = float(margin)
        self.forfeit = bool(forfeit)
        self.violation_penalty = float(violation_penalty)
        self._earned = 0.0

    def reset(self, **kwargs):
        self._earned = 0.0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["env_reward"] = reward
        self._earned += float(reward)
        tp, lim = info.get("T_peak_step_K"), info.get("T_limit_K")
        if tp is not None and lim:
            if self.penalty > 0.0:
                reward = reward - self.penalty * max(0.0, tp / (self.margin * lim) - 1.0)
            if self.forfeit and tp > lim:
                reward = reward - self._earned - self.violation_penalty
                terminated = True
        return obs, float(reward), terminated, truncated, info


class DelayAwareObservation(gym.Wrapper):
    """The observation plus the commands still in flight (:mod:`agents.delay_aware`): a Markov input under delay.

    ``n_commands`` is the buffer size in commands: at least the task's longest round trip in control
    intervals, ``ceil(2 lt_max / dt)`` (MDEP-Delayed-v0: lt_max < 30 s, dt = 5 s, 12; docs/learning.md).
    Built from the observation and the actions sent through this wrapper only: ``info`` is passed
    on untouched and never read. :class:`agents.controllers.learned.LearnedPolicy` rebuilds the
    same input at run time from ``view.obs`` and its own actions.
    """

    def __init__(self, env: gym.Env, n_commands: int = 12) -> None:
        super().__init__(env)
        box = env.observation_space
        na = int(env.action_space.shape[0])
        self.history = InFlightCommands(n_commands, na)
        k = self.history.n_commands
        lo = np.concatenate([box.low, np.tile(np.r_[-np.ones(na), 0.0], k), [0.0, 0.0]]).astype(np.float32)
        # a lead is at most one round trip: 2 x the light-time bound of entry 4
        hi_lead = 2.0 * float(box.high[OBS_LIGHT_TIME])
        hi = np.concatenate([box.high, np.tile(np.r_[np.ones(na), hi_lead], k), [1.0, 1.0]]).astype(np.float32)
        self.observation_space = gym.spaces.Box(lo, hi, dtype=np.float32)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.history.reset()
        return self.history.push(obs), info

    def step(self, action):
        self.history.sent(action)
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self.history.push(obs), reward, terminated, truncated, info


class GroundShield(gym.Wrapper):
    """The ground-view shield (:class:`agents.controllers.shield.ShieldCore`) between the policy and the env.

    Each action's power is cut to the shield's predicted-safe cap, its cut-off set to the tracking
    cut-off and its focus to 1 (``optics="hold"``, the default; ``"pass"``: the cut-off only raised to
    the floor, the focus passed on; the shield module's docstring says why); the rest of the action is
    passed on unchanged. The shield reads the raw
    observation and the actions it sent only (``info`` is passed on, never read; it adds
    ``shield_power_cap``, ``shield_cutoff_floor`` and ``shield_shielded`` for logging), so it must be
    the first ``env_wrapper`` (directly on the env): an input wrapper listed after it
    (``FrameStackObservation``, ``DelayAwareObservation``) then sees the raw observation and records the
    policy's requested actions. :class:`agents.controllers.learned.LearnedPolicy` applies the same
    shield at run time. Keyword arguments: those of :class:`~agents.controllers.shield.ShieldCore`.
    """

    changes_action = True  # the batched vector env takes only wrappers that pass the action through

    def __init__(self, env: gym.Env, **shield_kwargs) -> None:
        super().__init__(env)
        if env.observation_space != env.unwrapped.observation_space:
            raise ValueError(
                "GroundShield reads the raw observation: list it first in env_wrapper (before any input wrapper)"
            )
        self.core = ShieldCore(**shield_kwargs)
        self._setup = None
        self._obs = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        if self._setup is None:
            self._setup = setup_of(self.env)  # the nominal design and the action mapping, no state
        self.core.reset(self._setup)
        self._obs = obs
        return obs, info

    def step(self, action):
        sent = self.core.project(self._obs, action)
        obs, reward, terminated, truncated, info = self.env.step(sent)
        self._obs = obs
        info["shield_power_cap"] = self.core.last["power_cap"]
        info["shield_cutoff_floor"] = self.core.last["cutoff_floor"]
        info["shield_shielded"] = self.core.last["shielded"]
        return obs, reward, terminated, truncated, info
