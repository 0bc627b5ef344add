"""Warm starts: PPO initialised from a distilled student of a teacher, fine-tuned with a decaying imitation term.

Kickstarting (Schmitt et al. 2018) and behaviour-cloning pretraining are how RL is made to improve on
a teacher instead of rediscovering it. A config's top-level ``warm_start`` section (read by
:func:`warm_start_settings`, applied by :func:`apply` in :func:`agents.train.train`) names a student
run folder of :mod:`agents.distill` (a DAgger student of e.g. the MPC, on the same input as the PPO
config: the same ``env_wrapper`` input and network) and the schedule:

* the PPO policy gets the student's weights (the actor, and the value branch as a start), and its
  action log-std is set to ``log_std`` (one number, or one per action entry; the student's, e^-3,
  would leave PPO almost no exploration, and e^-2 on the cut-off, which the student holds 4 % above
  the Doppler threshold, destroyed most stochastic launches of the first pilot, docs/learning.md);
* ``VecNormalize``'s observation statistics start from the student's (the inputs it was fitted on);
* the value function is pretrained for ``value_epochs`` epochs on the teacher's launches of the
  student's DAgger data (``dataset.npz``, DAgger iteration 0; ``value_data: all`` adds the later
  teacher-student mixtures, whose few launches that the student overheated return down to -120 and
  dominate the squared error), regressed on the discounted Monte-Carlo returns of the env's reward with
  the config's ``gamma`` (a warm-started config trains on the env's reward unnormalised,
  ``norm_reward=False``, so those returns are its targets);
* after every PPO update, ``imitation_epochs`` passes over the rollout's observations minimise
  ``coef(t) |mu_theta(s) - mu_student(s)|^2`` (the student as the teacher's stand-in: the MPC cannot be
  queried on PPO's states cheaply), with ``coef(t) = imitation_coef max(0, 1 - t / imitation_decay_steps)``
  (:meth:`WarmStart.coef_at`), ``t`` the env steps so far.

The student's model is loaded without unpickling (:func:`agents.artifacts.load_model`), and its input
size and network must match the PPO config's (a one-line ConfigError otherwise).
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "WarmStart",
    "apply",
    "attach_reference",
    "discounted_returns",
    "reattach",
    "warm_start_settings",
]


@dataclass(frozen=True)
class WarmStart:
    """The ``warm_start`` section of a training config (see the module docstring)."""

    student: str
    log_std: float | list[float] = -2.0
    value_epochs: int = 20
    imitation_coef: float = 1.0
    imitation_decay_steps: int = 200_000
    imitation_epochs: int = 1
    value_data: str = "teacher"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def coef_at(self, timesteps: int) -> float:
        """The imitation term's weight after ``timesteps`` env steps: ``imitation_coef`` decaying linearly to 0
        at ``imitation_decay_steps``. A method, so that the algorithm (:class:`agents.ppo_lagrangian.PPOLagrangian`,
        which applies the term) reads the schedule from the object attached to it without importing this
        module, which loads run folders and sits above it."""
        return self.imitation_coef * max(0.0, 1.0 - timesteps / self.imitation_decay_steps)


def warm_start_settings(section: Any, src: str = "config") -> WarmStart | None:
    """The checked :class:`WarmStart` of a config's ``warm_start`` mapping (None without one)."""
    from agents.train_config import ConfigError

    if section is None:
        return None
    if not isinstance(section, dict):
        raise ConfigError(f"{src}: warm_start must be a mapping")
    known = set(WarmStart.__dataclass_fields__)
    bad = set(section) - known
    if bad:
        raise ConfigError(f"{src}: unknown warm_start keys {sorted(bad)}; known {sorted(known)}")
    if not isinstance(section.get("student"), str):
        raise ConfigError(f"{src}: warm_start.student must be the path of a run folder of agents.distill")
    w = WarmStart(**section)
    if w.value_data not in ("teacher", "all"):
        raise ConfigError(f"{src}: warm_start.value_data = {w.value_data!r} is invalid; allowed 'teacher', 'all'")
    stds = w.log_std if isinstance(w.log_std, list) else [w.log_std]
    if not stds or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not -10.0 <= v <= 2.0 for v in stds):
        raise ConfigError(
            f"{src}: warm_start.log_std = {w.log_std!r} is invalid; allowed a number in [-10, 2] or a list of them"
        )
    checks = (
        ("value_epochs", lambda v: float(v).is_integer() and 0 <= v <= 10_000, "an integer in [0, 10000]"),
        ("imitation_coef", lambda v: v >= 0.0, "a number >= 0"),
        ("imitation_decay_steps", lambda v: float(v).is_integer() and v >= 1, "an integer >= 1"),
        ("imitation_epochs", lambda v: float(v).is_integer() and 0 <= v <= 100, "an integer in [0, 100]"),
    )
    for key, ok, what in checks:
        v = getattr(w, key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or not ok(v):
            raise ConfigError(f"{src}: warm_start.{key} = {v!r} is invalid; allowed {what}")
    return w


def discounted_returns(rewards: np.ndarray, episode: np.ndarray, gamma: float) -> np.ndarray:
    """``G_t = r_t + gamma G_{t+1}`` within each launch (``episode`` labels consecutive decisions)."""
    g = np.zeros(len(rewards))
    acc = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        if t == len(rewards) - 1 or episode[t + 1] != episode[t]:
            acc = 0.0
        acc = rewards[t] + gamma * acc
        g[t] = acc
    return g


def _load_student(folder: Path):
    from agents.artifacts import NormalizationStats, load_model
    from agents.policy import model_hyperparameters, run_hyperparameters

    hp = run_hyperparameters(folder / "config.yaml")
    model = load_model(folder / "model.zip", "ppo", hp=model_hyperparameters(hp, "ppo", str(folder)), device="cpu")
    return model, NormalizationStats.load(folder / "vecnormalize.npz")


def _teacher_launches(folder: Path) -> int:
    """Launches of DAgger iteration 0 (the teacher alone): the first ones of the dataset (meta.json's iterations)."""
    import json

    its = json.loads((folder / "meta.json").read_text()).get("iterations") or []
    if not its or its[0].get("beta") != 1.0:
        raise ValueError(f"{folder}/meta.json: no DAgger iteration 0 with beta 1 (the teacher's launches)")
    return int(its[0]["episodes"])


def _pretrain_value(model, x: np.ndarray, returns: np.ndarray, epochs: int, rng) -> float:
    """Adam on the squared error of the value head against ``returns``; the last epoch's mean loss."""
    import torch as th

    pol = model.policy
    params = [*pol.mlp_extractor.value_net.parameters(), *pol.value_net.parameters()]
    opt = th.optim.Adam(params, lr=1e-3)
    xt = th.as_tensor(x, dtype=th.float32)
    yt = th.as_tensor(returns, dtype=th.float32)
    loss_mean = float("nan")
    for _ in range(epochs):
        perm = rng.permutation(len(xt))
        total = 0.0
        for i in range(0, len(xt), 256):
            idx = th.as_tensor(perm[i : i + 256])
            v = pol.predict_values(xt[idx]).flatten()
            loss = th.nn.functional.mse_loss(v, yt[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        loss_mean = total / len(xt)
    return loss_mean


def apply(model, venv_norm, w: WarmStart, src: str = "config") -> dict[str, Any]:
    """Initialise ``model`` (and ``venv_norm``'s observation statistics) from the student; attach the reference.

    Returns a summary for meta.json (the student, the value pretraining loss, the dataset size).
    """
    import torch as th

    from agents.train_config import ConfigError

    folder = Path(w.student)
    for f in ("model.zip", "vecnormalize.npz", "config.yaml", "dataset.npz", "meta.json"):
        if not (folder / f).is_file():
            raise ConfigError(f"{src}: warm_start.student = {w.student!r}: no {f} (a run folder of agents.distill)")
    student, stats = _load_student(folder)
    if student.observation_space.shape != model.observation_space.shape:
        raise ConfigError(
            f"{src}: warm_start.student takes inputs of shape {student.observation_space.shape}, this config "
            f"{model.observation_space.shape}: distil the student on the same env_wrapper"
        )
    try:
        model.policy.load_state_dict(student.policy.state_dict())
    except RuntimeError as exc:
        raise ConfigError(f"{src}: warm_start.student's network differs from policy_kwargs: {str(exc)[:200]}") from None
    n_act = int(model.policy.log_std.numel())
    stds = w.log_std if isinstance(w.log_std, list) else [w.log_std] * n_act
    if len(stds) != n_act:
        raise ConfigError(f"{src}: warm_start.log_std has {len(stds)} entries; the action has {n_act}")
    with th.no_grad():
        model.policy.log_std.copy_(th.as_tensor([float(v) for v in stds], dtype=model.policy.log_std.dtype))
    if venv_norm is not None:
        venv_norm.obs_rms.mean = np.asarray(stats.obs_mean, dtype=np.float64).copy()
        venv_norm.obs_rms.var = np.asarray(stats.obs_var, dtype=np.float64).copy()
        venv_norm.obs_rms.count = float(stats.obs_count)
    data = np.load(folder / "dataset.npz")
    if "rewards" not in data:
        raise ConfigError(f"{src}: warm_start.student's dataset.npz has no rewards (distilled before warm starts): redo it")
    returns = discounted_returns(data["rewards"], data["episode"], float(model.gamma))
    x = stats.normalize_obs(np.asarray(data["inputs"], dtype=np.float64))
    if w.value_data == "teacher":
        keep = data["episode"] < _teacher_launches(folder)
        x, returns = x[keep], returns[keep]
    loss = _pretrain_value(model, x, returns, int(w.value_epochs), np.random.default_rng(int(model.seed or 0)))
    attach_reference(model, student, w)
    return {"student": str(folder), "value_pretrain_mse": loss, "value_pretrain_decisions": int(len(x)), **w.to_dict()}


def reattach(model, w: WarmStart) -> None:
    """On resume: the reference policy again (the model zip does not hold it); the weights are the run's."""
    attach_reference(model, _load_student(Path(w.student))[0], w)


def attach_reference(model, student, w: WarmStart) -> None:
    """Give ``model`` the frozen student policy and the schedule of the imitation term (also on resume)."""
    ref = copy.deepcopy(student.policy)
    ref.set_training_mode(False)
    for p in ref.parameters():
        p.requires_grad_(False)
    model.imitation_reference = ref
    model.warm_start = w
