"""A trained run folder (PPO, SAC, RecurrentPPO) or a shipped policy folder as an env-side policy (:class:`Policy`).

Nothing is unpickled: the normalisation statistics are ``vecnormalize.npz`` (plain arrays), the
config is read with the bounded YAML loader (``mdep_env.yaml_input``) and its ``policy_kwargs``
with :mod:`agents.literals`, and the model zip is loaded by :func:`agents.artifacts.load_model`,
which replaces every pickled entry of SB3's zip by a rebuilt one. Still, **a model zip is an SB3 pickle container: SB3's own
``PPO.load`` executes code from it; use model zips from trusted sources only.** A shipped policy
folder (agents/policies/*) carries ``SHA256SUMS``, verified before anything is loaded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents.controllers.ground import OBS_BETA, Policy
from agents.controllers.learned import (  # the loader's home; these names stay importable here
    SHIPPED_POLICIES_DIR,
    load_run,
    model_hyperparameters,
    run_hyperparameters,
)
from agents.controllers.thermostat import FeedbackHeuristic
from agents.wrappers import residual_controls, structured_to_controls

__all__ = ["DEFAULT_POLICY_DIR", "SHIPPED_POLICIES_DIR", "PPOPolicy", "model_hyperparameters", "run_hyperparameters"]

DEFAULT_POLICY_DIR = SHIPPED_POLICIES_DIR / "default"
# wrappers whose action mapping PPOPolicy reproduces on a plain env (at most one of them)
KNOWN_WRAPPERS = ("StructuredActionWrapper", "ResidualFeedbackWrapper")
# wrappers that leave the action alone: a training-only reward, and the inputs SB3Actor replays
# (the frame stack, the delay-aware buffer: agents.controllers.learned.input_history)
PASS_THROUGH_WRAPPERS = ("SafetyMarginReward", "FrameStackObservation", "DelayAwareObservation")


class PPOPolicy(Policy):
    """Load ``model.zip`` (or ``model``), ``vecnormalize.npz`` and ``config.yaml`` of a run folder.

    The algorithm (PPO, SAC or RecurrentPPO) is the folder's (:func:`agents.controllers.learned.run_algo`).
    ``predict(obs, info)`` stacks frames as the training's ``FrameStackObservation`` did,
    normalises the observation with the saved statistics, asks the model for its (wrapper)
    action (a RecurrentPPO model with its LSTM state, reset by :meth:`reset`), and maps it to
    the env's action the way the training
    wrapper did (:class:`agents.wrappers.StructuredActionWrapper` or
    :class:`agents.wrappers.ResidualFeedbackWrapper`, read from config.yaml), so the policy
    runs on a plain ``gymnasium.make("MDEP-v0")``.

    **Privileged** when the run is a residual on the feedback heuristic (``privileged`` is then True):
    :class:`agents.controllers.thermostat.FeedbackHeuristic` reads the true state from ``info`` (``T_peak_step_K``,
    ``beta``, ``light_time_s``, ``t_s``), which no ground station has. The shipped MDEP-v0 default
    (agents/policies/default) is such a run; the structured and raw-action runs read only the observation.

    The folder is loaded by :func:`agents.controllers.learned.load_run`, the loader
    :class:`~agents.controllers.learned.LearnedPolicy` uses too: a folder with ``SHA256SUMS`` is
    verified first (a shipped folder must have one, covering the model and statistics); a mismatch
    raises :class:`agents.artifacts.ChecksumError`. A folder whose statistics exist only as SB3's
    ``vecnormalize.pkl`` is refused (:class:`agents.artifacts.UnsafeFileError`, with the conversion command).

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
        run = load_run(run_dir, model, device)
        self.run_dir, self.algo, self.model, self.vecnorm = run.folder, run.algo, run.model, run.vecnorm
        self.actor = run.actor
        self.name = name or f"ppo:{self.run_dir.name}"
        self.wrapper, self.wrapper_kwargs = self._action_wrapper(run.hyperparameters)
        self._heuristic = None
        self.privileged = self.wrapper == "ResidualFeedbackWrapper"
        if self.wrapper == "ResidualFeedbackWrapper":
            self._heuristic = FeedbackHeuristic(**dict((self.wrapper_kwargs or {}).get("heuristic") or {}))

    def _action_wrapper(self, hp: dict) -> tuple[str | None, dict]:
        """(the action wrapper's class name or None, its kwargs) of the run's ``env_wrapper``."""
        wrapper, wrapper_kwargs = None, {}
        w = hp.get("env_wrapper")
        for item in ([w] if isinstance(w, (str, dict)) else w) or []:
            name, kw = next(iter(item.items())) if isinstance(item, dict) else (item, {})
            short = str(name).rsplit(".", 1)[-1]
            if short in PASS_THROUGH_WRAPPERS:
                continue
            if short not in KNOWN_WRAPPERS or wrapper is not None:
                raise ValueError(
                    f"{self.run_dir / 'config.yaml'}: env_wrapper {w!r}: PPOPolicy reproduces one of "
                    f"{', '.join(KNOWN_WRAPPERS)} (besides {', '.join(PASS_THROUGH_WRAPPERS)}) only"
                )
            wrapper, wrapper_kwargs = short, kw
        return wrapper, dict(wrapper_kwargs or {})

    def reset(self, env=None):
        super().reset(env)
        self.actor.reset()
        if self._heuristic is not None:
            self._heuristic.reset(self.setup)

    def raw_action(self, obs, deterministic: bool = True) -> np.ndarray:
        """The model's action for this decision (advances the frame stack and the LSTM state)."""
        return self.actor.act(np.asarray(obs, dtype=np.float32), deterministic)

    def predict(self, obs, info=None, deterministic: bool = True) -> np.ndarray:
        a = self.raw_action(obs, deterministic)
        if self.wrapper == "StructuredActionWrapper":
            beta = float(obs[OBS_BETA]) * float(self.setup.beta_ref)
            return self.to_action(structured_to_controls(a, beta))
        if self.wrapper == "ResidualFeedbackWrapper":
            base = self._heuristic.controls(obs, info)
            ctl = residual_controls(a, base)
            self._heuristic.commit(ctl["power_fraction"])
            return self.to_action(ctl)
        return np.clip(a, -1.0, 1.0).astype(np.float32)
