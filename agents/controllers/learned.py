"""Learned policies on the env's raw action space: the training-time reward wrapper and the loader.

The policies act on ``Box(-1, 1, (n,))`` as the env defines it: no heuristic inside, no Doppler
mapping, no simulator at run time. The only training-time addition is a reward term that
keeps a margin below the thermal limit (:class:`SafetyMarginReward`); it does not touch the
action or the observation, so the policy runs on a plain ``gymnasium.make(task_id)``.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.controllers.ground import GroundPolicy, GroundView
from agents.delay_aware import InFlightCommands, delay_aware_of
from mdep_env.yaml_input import load_yaml_file

__all__ = [
    "FrameHistory",
    "LearnedPolicy",
    "SB3Actor",
    "SafetyMarginReward",
    "frame_stack_of",
    "input_history",
    "run_algo",
]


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


def frame_stack_of(config: dict[str, Any]) -> tuple[int, str]:
    """The ``FrameStackObservation`` of a run's config: (stack size, padding type); (1, "reset") without one."""
    key = next((k for k in config if k != "agents"), None)
    w = (config.get(key) or {}).get("env_wrapper") if key else None
    for item in w or []:
        if isinstance(item, dict):
            ((name, kw),) = item.items()
            if name.rsplit(".", 1)[-1] == "FrameStackObservation":
                kw = kw or {}
                return int(kw.get("stack_size", 1)), str(kw.get("padding_type", "reset"))
    return 1, "reset"


class FrameHistory:
    """The stacked observation ``gymnasium.wrappers.FrameStackObservation`` would give, built at run time.

    The wrapper pads the frames before the first with copies of the reset observation
    (``padding_type="reset"``, its default) or with zeros (``"zero"``); other paddings are refused.
    """

    PADDINGS = ("reset", "zero")

    def __init__(self, stack_size: int, padding_type: str = "reset") -> None:
        if stack_size < 1 or padding_type not in self.PADDINGS:
            raise ValueError(
                f"frame stack: stack_size >= 1 and padding_type in {self.PADDINGS} (got {stack_size}, {padding_type!r})"
            )
        self.stack_size, self.padding_type = int(stack_size), padding_type
        self._frames: deque = deque(maxlen=self.stack_size)

    def reset(self) -> None:
        self._frames.clear()

    def push(self, obs: np.ndarray) -> np.ndarray:
        """Add this decision's observation; the stack (oldest first), or ``obs`` itself without stacking."""
        o = np.asarray(obs, dtype=np.float32)
        if self.stack_size == 1:
            return o
        if not self._frames:
            pad = o if self.padding_type == "reset" else np.zeros_like(o)
            for _ in range(self.stack_size - 1):
                self._frames.append(pad.copy())
        self._frames.append(o)
        return np.stack(self._frames)

    def sent(self, action: np.ndarray) -> None:
        """The command sent (a frame stack keeps none; :class:`agents.delay_aware.InFlightCommands` does)."""


def input_history(config: dict[str, Any], n_actions: int) -> FrameHistory | InFlightCommands:
    """What builds a run's network input from the observations: its frame stack, or its delay-aware buffer."""
    n = delay_aware_of(config)
    if n is not None:
        return InFlightCommands(n, n_actions)
    return FrameHistory(*frame_stack_of(config))


def run_algo(run_dir: str | Path, cfg: dict[str, Any] | None = None) -> str:
    """The algorithm of a run folder: ``meta.json["algo"]`` and config.yaml's ``agents.algo``.

    Both are written by :mod:`agents.train`; a folder with neither (runs before SAC and
    RecurrentPPO existed) is PPO. Two that disagree, or a name :mod:`agents.algorithms` does not
    know, is refused (ValueError).
    """
    import json

    from agents.algorithms import algorithm

    run_dir = Path(run_dir)
    names = {}
    if (run_dir / "meta.json").exists():
        meta = json.loads((run_dir / "meta.json").read_text())
        if meta.get("algo") is not None:
            names["meta.json"] = algorithm(meta["algo"], f"{run_dir / 'meta.json'}: algo").name
    agents = (cfg or {}).get("agents") or {}
    if isinstance(agents, dict) and agents.get("algo") is not None:
        names["config.yaml"] = algorithm(agents["algo"], f"{run_dir / 'config.yaml'}: agents.algo").name
    if len(set(names.values())) > 1:
        raise ValueError(f"{run_dir}: meta.json says algo {names['meta.json']!r}, config.yaml {names['config.yaml']!r}")
    return next(iter(names.values()), "ppo")


def use_one_torch_thread() -> None:
    """Run torch on one thread in this process, for policies that act on one observation at a time.

    A batch of one gains nothing from intra-op threads, and when the other cores are busy their
    spin-waits multiply the cost of a decision: a RecurrentPPO decision took 23 ms of CPU on two
    threads and 0.75 ms on one next to a training on the other core; even on an idle machine two
    threads cost 2.3 x the CPU of one (``benchmarks/bench_act_threads.py``). The
    evaluating commands (agents.benchmark, agents.evaluate, agents.selection) call it, as
    agents.train and agents.distill set one thread for training. It changes a process-wide torch
    setting, so library code does not call it on its own: call it in a loop of your own.
    """
    import torch

    torch.set_num_threads(1)


class SB3Actor:
    """A loaded SB3 model acting on one env's raw observations, as it did in training.

    Per decision: stack the frames as ``FrameStackObservation`` did (:class:`FrameHistory`),
    normalise with the run's statistics, and ask the model. A recurrent model (RecurrentPPO)
    carries its LSTM state from one decision to the next and starts it afresh at the first
    decision of an episode (``episode_start``), as SB3's ``evaluate_policy`` drives it.
    """

    def __init__(self, model, recurrent: bool, vecnorm=None, frames: FrameHistory | InFlightCommands | None = None) -> None:
        self.model, self.recurrent, self.vecnorm = model, bool(recurrent), vecnorm
        self.frames = frames or FrameHistory(1)
        self.reset()

    def reset(self) -> None:
        self.frames.reset()
        self._state = None
        self._start = True

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The model's action (float64, as the model gives it) for this decision's observation."""
        o = self.frames.push(obs)
        if self.vecnorm is not None:
            o = self.vecnorm.normalize_obs(o[None])[0]
        if self.recurrent:
            a, self._state = self.model.predict(
                o, state=self._state, episode_start=np.array([self._start]), deterministic=deterministic
            )
        else:
            a, _ = self.model.predict(o, deterministic=deterministic)
        self._start = False
        a = np.asarray(a, dtype=np.float64).reshape(-1)
        self.frames.sent(a)
        return a


class LearnedPolicy(GroundPolicy):
    """A run folder of :mod:`agents.train` (model.zip, vecnormalize.npz, config.yaml) as a controller.

    It reads only ``view.obs`` (frames stacked as in training when the config stacks them)
    and returns the raw env action. PPO, SAC or RecurrentPPO (:func:`run_algo`), loaded without
    unpickling (:func:`agents.artifacts.load_model`); a RecurrentPPO policy carries its LSTM
    state through the episode (:class:`SB3Actor`). The folder's ``SHA256SUMS`` is checked when
    it has one.
    """

    learned = True

    def __init__(self, run_dir: str | Path, model: str = "model.zip", name: str | None = None) -> None:
        super().__init__()
        from agents.algorithms import ALGORITHMS
        from agents.artifacts import CHECKSUM_FILE, NormalizationStats, UnsafeFileError, load_model, verify_checksums
        from agents.policy import model_hyperparameters, run_hyperparameters

        self.run_dir = Path(run_dir)
        if (self.run_dir / CHECKSUM_FILE).exists():
            verify_checksums(self.run_dir, required=(model, "config.yaml"))
        cfg = {}
        hp = {}
        if (self.run_dir / "config.yaml").exists():
            cfg = load_yaml_file(self.run_dir / "config.yaml") or {}
            hp = run_hyperparameters(self.run_dir / "config.yaml")
        self.algo = run_algo(self.run_dir, cfg)
        spec = ALGORITHMS[self.algo]
        mhp = model_hyperparameters(hp, self.algo, str(self.run_dir / "config.yaml"))
        self.model = load_model(self.run_dir / model, self.algo, hp=mhp, device="cpu")
        self.name = name or f"{self.algo}:{self.run_dir.name}"
        vecnorm = None
        npz = self.run_dir / "vecnormalize.npz"
        if npz.exists():
            vecnorm = NormalizationStats.load(npz)
        elif npz.with_suffix(".pkl").exists():
            raise UnsafeFileError(
                f"{npz.with_suffix('.pkl')} is a pickle and is not read; if you trust it, convert it once: "
                f"python -m agents.artifacts convert {npz.with_suffix('.pkl')} {npz}"
            )
        self.vecnorm = vecnorm
        self.stack, _ = frame_stack_of(cfg)
        history = input_history(cfg, int(self.model.action_space.shape[0]))
        self.actor = SB3Actor(self.model, spec.recurrent, vecnorm, history)

    def reset(self, env=None) -> None:
        super().reset(env)
        self.actor.reset()

    def act(self, view: GroundView) -> np.ndarray:
        a = self.actor.act(view.obs, deterministic=True)
        return np.clip(a.astype(np.float32), -1.0, 1.0)
