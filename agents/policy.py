"""A trained run folder (PPO, SAC, RecurrentPPO) or a shipped policy folder as a :class:`agents.common.Policy`.

Nothing is unpickled: the normalisation statistics are ``vecnormalize.npz`` (plain arrays), the
config is read with the bounded YAML loader (``mdep_env.yaml_input``) and its ``policy_kwargs``
with :mod:`agents.literals`, and the model zip is loaded by :func:`agents.artifacts.load_model`,
which replaces every pickled entry of SB3's zip by a rebuilt one. Still, **a model zip is an SB3 pickle container: SB3's own
``PPO.load`` executes code from it; use model zips from trusted sources only.** A shipped policy
folder (agents/policies/*) carries ``SHA256SUMS``, verified before anything is loaded.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from agents.algorithms import ALGORITHMS
from agents.artifacts import CHECKSUM_FILE, NormalizationStats, UnsafeFileError, load_model, verify_checksums
from agents.common import OBS_BETA, Policy, structured_to_controls
from agents.controllers.learned import SB3Actor, input_history, run_algo
from agents.literals import parse_kwargs
from mdep_env.yaml_input import load_yaml_file

__all__ = ["DEFAULT_POLICY_DIR", "SHIPPED_POLICIES_DIR", "PPOPolicy"]

SHIPPED_POLICIES_DIR = Path(__file__).resolve().parent / "policies"
DEFAULT_POLICY_DIR = SHIPPED_POLICIES_DIR / "default"
# wrappers whose action mapping PPOPolicy reproduces on a plain env (at most one of them)
KNOWN_WRAPPERS = ("StructuredActionWrapper", "ResidualFeedbackWrapper")
# wrappers that leave the action alone: a training-only reward, and the inputs SB3Actor replays
# (the frame stack, the delay-aware buffer: agents.controllers.learned.input_history)
PASS_THROUGH_WRAPPERS = ("SafetyMarginReward", "FrameStackObservation", "DelayAwareObservation")


def _is_shipped(folder: Path) -> bool:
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
    from agents.train_config import algo_kwargs

    return {"policy": hp.get("policy", ALGORITHMS[algo].policies[0]), **algo_kwargs(hp, algo, src)}


class PPOPolicy(Policy):
    """Load ``model.zip`` (or ``model``), ``vecnormalize.npz`` and ``config.yaml`` of a run folder.

    The algorithm (PPO, SAC or RecurrentPPO) is the folder's (:func:`agents.controllers.learned.run_algo`).
    ``predict(obs, info)`` stacks frames as the training's ``FrameStackObservation`` did,
    normalises the observation with the saved statistics, asks the model for its (wrapper)
    action (a RecurrentPPO model with its LSTM state, reset by :meth:`reset`), and maps it to
    the env's action the way the training
    wrapper did (:class:`agents.common.StructuredActionWrapper` or
    :class:`agents.wrappers.ResidualFeedbackWrapper`, read from config.yaml), so the policy
    runs on a plain ``gymnasium.make("MDEP-v0")``.

    **Privileged** when the run is a residual on the feedback heuristic (``privileged`` is then True):
    :class:`agents.baselines.FeedbackHeuristic` reads the true state from ``info`` (``T_peak_step_K``,
    ``beta``, ``light_time_s``, ``t_s``), which no ground station has. The shipped MDEP-v0 default
    (agents/policies/default) is such a run; the structured and raw-action runs read only the observation.

    A folder with ``SHA256SUMS`` is verified first (a shipped folder must have one, covering the
    model and statistics); a mismatch raises :class:`agents.artifacts.ChecksumError`. A folder
    whose statistics exist only as SB3's ``vecnormalize.pkl`` is refused
    (:class:`agents.artifacts.UnsafeFileError`, with the conversion command).

    Warning
    -------
    ``model.zip`` is an SB3 file with pickled entries; this loader does not unpickle them, but SB3's
    ``PPO.load`` would. Load model zips from trusted sources only.
    """

    def __init__(
        self,
        run_dir: str | Path = DEFAULT_POLICY_DIR,
        model: str = "model.zip",
        name: str | None = None,
        device: str = "cpu",
    ) -> None:
        super().__init__()
        self.run_dir = Path(run_dir)
        self.name = name or f"ppo:{self.run_dir.name}"
        stats = "best_vecnormalize.npz" if model == "best_model.zip" else "vecnormalize.npz"
        if (self.run_dir / CHECKSUM_FILE).exists() or _is_shipped(self.run_dir):
            required = (model, "config.yaml", *((stats,) if (self.run_dir / stats).exists() else ()))
            verify_checksums(self.run_dir, required=required)
        hp, self.wrapper, self.wrapper_kwargs, cfg = self._read_config()
        self.algo = run_algo(self.run_dir, cfg)
        self.model = load_model(
            self.run_dir / model, self.algo, hp=model_hyperparameters(hp, self.algo, str(self.run_dir)), device=device
        )
        self.vecnorm: NormalizationStats | None = None
        npz = self.run_dir / stats
        if npz.exists():
            self.vecnorm = NormalizationStats.load(npz)
            if self.vecnorm.obs_mean.shape != self.model.observation_space.shape:
                raise UnsafeFileError(
                    f"{npz}: statistics for observations of shape {self.vecnorm.obs_mean.shape}; "
                    f"the model takes {self.model.observation_space.shape}"
                )
        elif npz.with_suffix(".pkl").exists():
            pkl = npz.with_suffix(".pkl")
            raise UnsafeFileError(
                f"{pkl} is a pickle (loading it can run code) and is not read; if you trust it, convert it once: "
                f"python -m agents.artifacts convert {pkl} {npz}"
            )
        elif hp.get("normalize"):
            raise FileNotFoundError(f"{npz} does not exist (config.yaml trains with normalize)")
        history = input_history(cfg, int(self.model.action_space.shape[0]))
        self.actor = SB3Actor(self.model, ALGORITHMS[self.algo].recurrent, self.vecnorm, history)
        self._heuristic = None
        self.privileged = self.wrapper == "ResidualFeedbackWrapper"
        if self.wrapper == "ResidualFeedbackWrapper":
            from agents.baselines import FeedbackHeuristic

            self._heuristic = FeedbackHeuristic(**dict((self.wrapper_kwargs or {}).get("heuristic") or {}))

    def _read_config(self) -> tuple[dict, str | None, dict, dict]:
        """(hyper-parameters, action wrapper name or None, its kwargs, the whole config.yaml)."""
        cfg = self.run_dir / "config.yaml"
        if not cfg.exists():
            return {}, None, {}, {}
        data = load_yaml_file(cfg) or {}
        hp = run_hyperparameters(cfg)
        wrapper, wrapper_kwargs = None, {}
        w = hp.get("env_wrapper")
        for item in ([w] if isinstance(w, (str, dict)) else w) or []:
            name, kw = next(iter(item.items())) if isinstance(item, dict) else (item, {})
            short = str(name).rsplit(".", 1)[-1]
            if short in PASS_THROUGH_WRAPPERS:
                continue
            if short not in KNOWN_WRAPPERS or wrapper is not None:
                raise ValueError(
                    f"{cfg}: env_wrapper {w!r}: PPOPolicy reproduces one of {', '.join(KNOWN_WRAPPERS)} "
                    f"(besides {', '.join(PASS_THROUGH_WRAPPERS)}) only"
                )
            wrapper, wrapper_kwargs = short, kw
        return hp, wrapper, dict(wrapper_kwargs or {}), data

    def reset(self, env=None):
        super().reset(env)
        self.actor.reset()
        if self._heuristic is not None:
            self._heuristic.reset(env if env is not None else self._env)

    def raw_action(self, obs, deterministic: bool = True) -> np.ndarray:
        """The model's action for this decision (advances the frame stack and the LSTM state)."""
        return self.actor.act(np.asarray(obs, dtype=np.float32), deterministic)

    def predict(self, obs, info=None, deterministic: bool = True) -> np.ndarray:
        a = self.raw_action(obs, deterministic)
        if self.wrapper == "StructuredActionWrapper":
            beta = float(obs[OBS_BETA]) * float(self._env.beta_ref)
            return self.to_action(structured_to_controls(a, beta))
        if self.wrapper == "ResidualFeedbackWrapper":
            from agents.wrappers import residual_controls

            base = self._heuristic.controls(obs, info)
            ctl = residual_controls(a, base)
            self._heuristic.commit(ctl["power_fraction"])
            return self.to_action(ctl)
        return np.clip(a, -1.0, 1.0).astype(np.float32)
