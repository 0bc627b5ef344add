"""Learned policies on the env's raw action space, and the one loader of a run folder.

The policies act on ``Box(-1, 1, (n,))`` as the env defines it: no heuristic inside, no Doppler
mapping, no simulator at run time. The only training-time addition is a reward term that
keeps a margin below the thermal limit (:class:`agents.wrappers.SafetyMarginReward`); it does not
touch the action or the observation, so the policy runs on a plain ``gymnasium.make(task_id)``.

:func:`load_run` is the one loader of a run folder of :mod:`agents.train` or a shipped policy folder
(agents/policies/*): checksums first, then the config, the model zip (never unpickled,
:func:`agents.artifacts.load_model`) and the normalisation statistics. :class:`LearnedPolicy` (the
ground view) and :class:`agents.policy.PPOPolicy` (the env-side interface, with the training's
action wrappers) both act through it.
"""

from __future__ import annotations

import json
import os
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.algorithms import ALGORITHMS, algo_kwargs, algorithm
from agents.artifacts import CHECKSUM_FILE, NormalizationStats, UnsafeFileError, load_model, verify_checksums
from agents.controllers.ground import GroundPolicy, GroundView
from agents.controllers.shield import ShieldCore, shield_of
from agents.delay_aware import InFlightCommands, delay_aware_of
from agents.literals import parse_kwargs
from mdep_env.yaml_input import load_yaml_file

__all__ = [
    "SHIPPED_POLICIES_DIR",
    "FrameHistory",
    "LearnedPolicy",
    "LoadedRun",
    "SB3Actor",
    "frame_stack_of",
    "input_history",
    "load_run",
    "model_hyperparameters",
    "run_algo",
    "run_hyperparameters",
]

SHIPPED_POLICIES_DIR = Path(__file__).resolve().parent.parent / "policies"
"""The shipped policy folders (agents/policies/*): each must carry ``SHA256SUMS``."""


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


def is_shipped(folder: Path) -> bool:
    """Whether ``folder`` is under agents/policies/, as named or once resolved (a symlinked folder counts)."""
    named = Path(os.path.abspath(folder)).parent.resolve()
    return SHIPPED_POLICIES_DIR in (named, folder.resolve().parent)


def run_hyperparameters(cfg: Path) -> dict:
    """A run folder's config.yaml: the env id's hyper-parameters, ``policy_kwargs`` parsed as a literal."""
    data = load_yaml_file(cfg) or {}  # bounded: a run folder may come from anywhere
    key = next((k for k in data if k != "agents"), None)
    hp = dict(data.get(key) or {}) if key else {}
    if "policy_kwargs" in hp:
        hp["policy_kwargs"] = parse_kwargs(hp["policy_kwargs"], f"{cfg}: {key}.policy_kwargs")
    return hp


def model_hyperparameters(hp: dict, algo: str, src: str = "config.yaml") -> dict:
    """What :func:`agents.artifacts.load_model` rebuilds a model zip from: the policy name and the
    algorithm's keyword arguments of a run's config (``lin_<x>`` schedules as functions)."""
    return {"policy": hp.get("policy", ALGORITHMS[algo].policies[0]), **algo_kwargs(hp, algo, src)}


@dataclass
class LoadedRun:
    """A run folder as loaded by :func:`load_run`."""

    folder: Path
    algo: str
    """``ppo``, ``sac``, ``recurrent_ppo`` or ``ppo_lagrangian`` (:func:`run_algo`)."""
    model: Any
    """The SB3 model."""
    vecnorm: NormalizationStats | None
    """The observation statistics the model was trained with (None without normalisation)."""
    config: dict[str, Any]
    """The whole config.yaml ({} without one)."""
    hyperparameters: dict[str, Any]
    """The env id's section of config.yaml (:func:`run_hyperparameters`)."""
    actor: SB3Actor
    """The model acting on raw observations as in training (frame stack or delay-aware input, statistics)."""


def load_run(run_dir: str | Path, model: str = "model.zip", device: str = "cpu") -> LoadedRun:
    """Load ``model`` (``model.zip`` or ``best_model.zip``), its statistics and config.yaml from a run folder.

    A folder with ``SHA256SUMS`` is verified first (a shipped folder must have one, covering the
    model, the config and the statistics); a mismatch raises :class:`agents.artifacts.ChecksumError`.
    The statistics are ``vecnormalize.npz`` (``best_vecnormalize.npz`` beside ``best_model.zip``);
    a folder that has them only as SB3's ``vecnormalize.pkl`` is refused
    (:class:`agents.artifacts.UnsafeFileError`, with the conversion command), and so are statistics
    of another observation shape than the model's.
    """
    folder = Path(run_dir)
    stats = "best_vecnormalize.npz" if model == "best_model.zip" else "vecnormalize.npz"
    if (folder / CHECKSUM_FILE).exists() or is_shipped(folder):
        required = (model, "config.yaml", *((stats,) if (folder / stats).exists() else ()))
        verify_checksums(folder, required=required)
    cfg_path = folder / "config.yaml"
    config = (load_yaml_file(cfg_path) or {}) if cfg_path.exists() else {}
    hp = run_hyperparameters(cfg_path) if cfg_path.exists() else {}
    algo = run_algo(folder, config)
    sb3 = load_model(folder / model, algo, hp=model_hyperparameters(hp, algo, str(folder)), device=device)
    npz = folder / stats
    vecnorm = None
    if npz.exists():
        vecnorm = NormalizationStats.load(npz)
        if vecnorm.obs_mean.shape != sb3.observation_space.shape:
            raise UnsafeFileError(
                f"{npz}: statistics for observations of shape {vecnorm.obs_mean.shape}; "
                f"the model takes {sb3.observation_space.shape}"
            )
    elif npz.with_suffix(".pkl").exists():
        pkl = npz.with_suffix(".pkl")
        raise UnsafeFileError(
            f"{pkl} is a pickle (loading it can run code) and is not read; if you trust it, convert it once: "
            f"python -m agents.artifacts convert {pkl} {npz}"
        )
    elif hp.get("normalize"):
        raise FileNotFoundError(f"{npz} does not exist (config.yaml trains with normalize)")
    history = input_history(config, int(sb3.action_space.shape[0]))
    actor = SB3Actor(sb3, ALGORITHMS[algo].recurrent, vecnorm, history)
    return LoadedRun(folder, algo, sb3, vecnorm, config, hp, actor)


class LearnedPolicy(GroundPolicy):
    """A run folder of :mod:`agents.train` (model.zip, vecnormalize.npz, config.yaml) as a controller.

    It reads only ``view.obs`` (frames stacked as in training when the config stacks them)
    and returns the raw env action; a run trained behind :class:`agents.wrappers.GroundShield`
    sends it through the same shield (:class:`agents.controllers.shield.ShieldCore`), and is named
    ``shielded ...``. PPO, SAC or RecurrentPPO (:func:`run_algo`), loaded by
    :func:`load_run` (checksums first, nothing unpickled); a RecurrentPPO policy carries its LSTM
    state through the episode (:class:`SB3Actor`).
    """

    learned = True

    def __init__(self, run_dir: str | Path, model: str = "model.zip", name: str | None = None) -> None:
        super().__init__()
        run = load_run(run_dir, model)
        self.run_dir, self.algo, self.model, self.vecnorm = run.folder, run.algo, run.model, run.vecnorm
        self.actor = run.actor
        self.name = name or f"{self.algo}:{self.run_dir.name}"
        self.stack, _ = frame_stack_of(run.config)
        kw = shield_of(run.config)
        # a policy trained behind agents.wrappers.GroundShield sends only what the shield lets through
        self.shield = ShieldCore(**kw) if kw is not None else None
        if self.shield is not None:
            self.name = name or f"shielded {self.name}"

    def reset(self, env=None) -> None:
        super().reset(env)
        self.actor.reset()
        if self.shield is not None and self.setup is not None:
            self.shield.reset(self.setup)

    def act(self, view: GroundView) -> np.ndarray:
        a = np.clip(self.actor.act(view.obs, deterministic=True).astype(np.float32), -1.0, 1.0)
        return a if self.shield is None else self.shield.project(view.obs, a)
