"""A learned policy distilled from a teacher controller by DAgger, shipped as a plain SB3 PPO run folder.

    python -m agents.distill --config configs/distill/delayed.yaml --seed 0 --out runs_distill/NAME_s0

The student is an SB3 ``PPO`` model with the policy architecture of ``configs/ppo`` whose policy
mean is regressed (mean squared error on the raw action) onto a teacher's actions. At run time it
is exactly what :class:`agents.controllers.learned.LearnedPolicy` loads: ``model.zip``,
``vecnormalize.npz`` (observation statistics) and ``config.yaml`` (its ``env_wrapper`` names the
``FrameStackObservation`` or the ``agents.wrappers.DelayAwareObservation`` the student's input is built
with), so the benchmark and ``agents.selection`` evaluate it without a new code path. It sees only the
observation (and, with the delay-aware input, the commands executed): no ``info``, no simulator, no
heuristic inside.

DAgger (Ross, Gordon & Bagnell 2011): iteration 0 rolls out the teacher; iteration ``i`` rolls
out the mixture that executes the teacher's action with probability ``beta_i = beta_decay^i`` at
each decision and the current student's otherwise. Every visited decision is labelled with the
teacher's action *on that trajectory*: the teachers here are ground-view controllers whose
internal state (the MPC's simulator, its absorptance estimate) is driven by the commands the
ground actually sent (``GroundView.commands``), so the teacher can be queried on the student's
trajectory. The data are aggregated and the student refitted after each iteration.

The teacher may be privileged (``exact_model_mpc`` replays the very episode: "learning by
cheating", Chen et al. 2019); only the teacher gets the seed and ``info``, and the run is labelled
with the teacher's name. Training episodes use seeds from ``distill.episode_seeds``, which must lie
outside the tuning (0-7), selection (1000-1099) and held-out (10000 up) seeds
(:func:`check_seed_range`).

Run folder: ``model.zip``, ``vecnormalize.npz``, ``config.yaml`` (the env section, then
``agents`` and ``distill``), ``meta.json`` (``algo: ppo``; ``timesteps`` = labelled decisions;
the teacher, the episode seeds, per-iteration rollout figures and the compute: teacher CPU s,
training CPU s, wall s) and ``dataset.npz`` (the aggregated inputs and labels, and each decision's env
reward and launch index: the value targets of a warm start, :mod:`agents.warm_start`).
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.controllers import mpc, robust_mpc, thermostat
from agents.controllers.ground import GroundPolicy, GroundView, run_ground_episode, setup_of
from agents.controllers.learned import FrameHistory, frame_stack_of, input_history
from agents.controllers.tuning import load_tuned
from agents.delay_aware import InFlightCommands
from agents.seeds import HELD_OUT_SEED_0, SELECTION_SEEDS
from agents.train_config import ConfigError, load_config, read_config_mapping, wrapper_spec
from mdep_env.cli_errors import ArgumentParser, UsageError, bounded_int, run_command
from mdep_env.safe_io import atomic_path, write_text_atomic

__all__ = ["DistillSettings", "TEACHERS", "check_seed_range", "distill", "load_distill_config", "main"]

RESERVED_SEEDS: tuple[tuple[str, int, int | None], ...] = (
    ("tuning", 0, 7),
    ("selection", SELECTION_SEEDS.start, SELECTION_SEEDS.stop - 1),
    ("held-out evaluation", HELD_OUT_SEED_0, None),
)
"""Seed ranges (inclusive; None: no upper end) that training episodes must never use."""

TEACHERS = ("mpc", "robust_mpc", "exact_model_mpc", "blind_safe_exact_mpc", "thermostat", "predictive_thermostat")
VAR_FLOOR = 1e-4  # observation variance floor: an entry constant in the data (std 0) must not blow up at run time


def check_seed_range(lo: int, hi: int) -> list[int]:
    """The training episode seeds ``lo..hi``; a :class:`ConfigError` if they touch a reserved range."""
    if not (isinstance(lo, int) and isinstance(hi, int)) or isinstance(lo, bool) or isinstance(hi, bool) or lo > hi:
        raise ConfigError(f"distill.episode_seeds = [{lo}, {hi}] must be two integers lo <= hi")
    for name, a, b in RESERVED_SEEDS:
        if hi >= a and (b is None or lo <= b):
            allowed = "8-999 or 1100-9999"
            span = f"{a}-{b}" if b is not None else f"{a} up"
            raise ConfigError(
                f"distill.episode_seeds = [{lo}, {hi}] overlaps the {name} seeds ({span}); allowed within {allowed}"
            )
    return list(range(lo, hi + 1))


@dataclass
class DistillSettings:
    """The ``distill`` section of a config.

    Attributes
    ----------
    teacher : str
        One of :data:`TEACHERS`; its tuned settings of ``agents/tuning_cache/<task>.json``, then ``teacher_kwargs``.
    teacher_kwargs : dict
        Overrides of the teacher's settings (e.g. a lower MPC set point ``target`` as a safety margin).
    iterations : int
        DAgger iterations (iteration 0 is the teacher alone).
    episodes_per_iteration : int
        Launches rolled out per iteration (each ``n_steps`` labelled decisions).
    beta_decay : float
        ``beta_i = beta_decay^i``: the probability of executing the teacher's action in iteration i.
    episode_seeds : [int, int]
        Inclusive seed range of the training launches (drawn without replacement, per training seed).
    epochs, batch_size, learning_rate : int, int, float
        Adam on the mean squared error of the policy mean, after every iteration, over all data so far.
    over_weight : float
        Weight of a squared power error where the student's power is above the teacher's (1: plain
        mean squared error). Above 1 the power fitted is an expectile below the teacher's mean
        (asymmetric least squares, Newey & Powell 1987): where the student's input cannot tell
        decisions apart, it errs towards the cooler command.
    """

    teacher: str = "mpc"
    teacher_kwargs: dict[str, Any] = field(default_factory=dict)
    iterations: int = 4
    episodes_per_iteration: int = 24
    beta_decay: float = 0.5
    episode_seeds: list[int] = field(default_factory=lambda: [100, 999])
    epochs: int = 40
    batch_size: int = 256
    learning_rate: float = 1e-3
    over_weight: float = 1.0

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None, src: str = "config") -> DistillSettings:
        d = dict(d or {})
        known = set(cls.__dataclass_fields__)
        bad = set(d) - known
        if bad:
            raise ConfigError(f"{src}: unknown distill keys {sorted(bad)}; known {sorted(known)}")
        s = cls(**d)
        if s.teacher not in TEACHERS:
            raise ConfigError(f"{src}: distill.teacher = {s.teacher!r} is invalid; allowed {', '.join(TEACHERS)}")
        if not isinstance(s.teacher_kwargs, dict):
            raise ConfigError(f"{src}: distill.teacher_kwargs must be a mapping")
        for key, lo, hi in (("iterations", 1, 100), ("episodes_per_iteration", 1, 10_000), ("epochs", 1, 10_000)):
            v = getattr(s, key)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise ConfigError(f"{src}: distill.{key} = {v!r} must be an integer in [{lo}, {hi}]")
        if isinstance(s.batch_size, bool) or not isinstance(s.batch_size, int) or not 1 <= s.batch_size <= 1_000_000:
            raise ConfigError(f"{src}: distill.batch_size = {s.batch_size!r} must be an integer in [1, 1000000]")
        for key, lo, hi in (("beta_decay", 0.0, 1.0), ("learning_rate", 1e-7, 1.0), ("over_weight", 1.0, 1000.0)):
            v = getattr(s, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
                raise ConfigError(f"{src}: distill.{key} = {v!r} must be a number in [{lo}, {hi}]")
        seeds = s.episode_seeds
        if not (isinstance(seeds, list) and len(seeds) == 2):
            raise ConfigError(f"{src}: distill.episode_seeds = {seeds!r} must be [lo, hi]")
        n = len(check_seed_range(*seeds))
        if s.iterations * s.episodes_per_iteration > n:
            raise ConfigError(
                f"{src}: distill: iterations x episodes_per_iteration = {s.iterations * s.episodes_per_iteration} "
                f"launches, more than the {n} seeds of episode_seeds"
            )
        return s


def load_distill_config(path: str | Path | dict[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], DistillSettings]:
    """(env id, the env section, agents settings, distill settings) of a distillation config."""
    data, src = read_config_mapping(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{src}: must be a mapping of an env id, agents and distill")
    settings = DistillSettings.from_dict(data.pop("distill", None), src)
    env_id, hp, agent = load_config(data)
    stack, _ = frame_stack_of({env_id: hp})
    names = [n.rsplit(".", 1)[-1] for n, _ in wrapper_spec(hp)]
    if len(names) > 1 or any(n not in ("FrameStackObservation", "DelayAwareObservation") for n in names):
        raise ConfigError(
            f"{src}: {env_id}.env_wrapper: a student takes one of gymnasium.wrappers.FrameStackObservation "
            "and agents.wrappers.DelayAwareObservation"
        )
    if stack < 1:
        raise ConfigError(f"{src}: {env_id}.env_wrapper: FrameStackObservation.stack_size must be >= 1")
    return env_id, hp, agent, settings


def make_teacher(env_id: str, s: DistillSettings) -> GroundPolicy:
    """The teacher: a tuned baseline of the task with ``teacher_kwargs`` on top (the robust MPC: its shipped
    settings, the task's design revision included, :func:`agents.controllers.robust_mpc.tuned_settings`)."""
    kw = dict(s.teacher_kwargs)
    if s.teacher == "robust_mpc":
        best = robust_mpc.tuned_settings(env_id)
        try:
            return robust_mpc.RobustMPC(**{**best, **kw})
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"distill.teacher_kwargs {kw}: {exc}") from None
    if s.teacher in ("mpc", "exact_model_mpc", "blind_safe_exact_mpc"):
        tuned = load_tuned(env_id).get("mpc") or mpc.tune(env_id)
        best = {k: v for k, v in tuned["best"].items() if k != "safe_delta_v_mean"}
        classes = {"mpc": mpc.MPC, "exact_model_mpc": mpc.ExactModelMPC, "blind_safe_exact_mpc": mpc.BlindSafeExactMPC}
        cls = classes[s.teacher]
        try:
            return cls(**{**best, **kw})
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"distill.teacher_kwargs {kw}: {exc}") from None
    pol = thermostat.tuned(env_id, s.teacher)
    for k, v in kw.items():
        if not hasattr(pol, k):
            raise ConfigError(f"distill.teacher_kwargs: {s.teacher} has no setting {k!r}")
        setattr(pol, k, v)
    return pol


class Student:
    """The SB3 PPO model as a deterministic function of the (stacked, normalised) observation."""

    def __init__(self, model, stats=None) -> None:
        self.model, self.stats = model, stats

    def act(self, stacked: np.ndarray) -> np.ndarray:
        o = stacked if self.stats is None else self.stats.normalize_obs(stacked[None])[0]
        a, _ = self.model.predict(o, deterministic=True)  # as LearnedPolicy.act
        return np.clip(np.asarray(a, dtype=np.float32).reshape(-1), -1.0, 1.0)


class DAggerMixture(GroundPolicy):
    """The teacher queried at every decision; the teacher's or the student's action executed.

    The student's input is built from ``view.obs`` and the commands executed (:class:`FrameHistory`
    or :class:`agents.delay_aware.InFlightCommands`, as at run time); ``info`` and the seed go to a
    privileged teacher only. ``inputs`` and ``labels`` collect (input, teacher action) for every decision.
    """

    def __init__(
        self, teacher: GroundPolicy, student: Student | None, beta: float, frames: FrameHistory | InFlightCommands, rng
    ) -> None:
        super().__init__()
        self.teacher, self.student, self.beta, self.frames, self.rng = teacher, student, float(beta), frames, rng
        self.name = f"dagger({teacher.name})"
        self.privileged = bool(getattr(teacher, "privileged", False))
        self.inputs: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        self.teacher_cpu_s = 0.0
        self.student_steps = 0

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self.teacher.reset(setup)
        self.frames.reset()

    def start(self, seed: int, info: dict[str, Any]) -> None:
        self.teacher.start(seed, info)

    def _step(self, view: GroundView, info: dict[str, Any] | None) -> np.ndarray:
        x = self.frames.push(view.obs)  # the student's input: the observation only
        t0 = time.process_time()
        a_t = self.teacher.act_privileged(view, info) if self.privileged else self.teacher.act(view)
        self.teacher_cpu_s += time.process_time() - t0
        a_t = np.asarray(a_t, dtype=np.float32).reshape(-1)
        self.inputs.append(x)
        self.labels.append(a_t)
        if self.student is None or self.rng.random() < self.beta:
            a = a_t
        else:
            self.student_steps += 1
            a = self.student.act(x)
        self.frames.sent(a)
        return a

    def act(self, view: GroundView) -> np.ndarray:
        return self._step(view, None)

    def act_privileged(self, view: GroundView, info: dict[str, Any]) -> np.ndarray:
        return self._step(view, info)


def observation_stats(x: np.ndarray):
    """VecNormalize-format statistics of the data's observations (variance floored at :data:`VAR_FLOOR`)."""
    from agents.artifacts import NormalizationStats

    x = np.asarray(x, dtype=np.float64)
    return NormalizationStats(
        obs_mean=x.mean(axis=0),
        obs_var=np.maximum(x.var(axis=0), VAR_FLOOR),
        obs_count=float(len(x)),
        ret_mean=np.zeros(()),
        ret_var=np.ones(()),
        ret_count=1e-4,
        clip_obs=10.0,
        clip_reward=10.0,
        gamma=0.99,
        epsilon=1e-8,
        norm_obs=True,
        norm_reward=False,
    )


def weighted_squared_error(mean, target, over_weight: float = 1.0):
    """Mean squared error of the actions, the power entry (0) weighted ``over_weight`` where it is too high."""
    import torch

    err2 = (mean - target) ** 2
    if over_weight != 1.0:
        w = torch.ones_like(err2)
        w[:, 0] = torch.where(mean[:, 0] > target[:, 0], over_weight, 1.0)
        err2 = err2 * w
    return torch.mean(err2)


def fit(model, x: np.ndarray, y: np.ndarray, stats, s: DistillSettings, rng) -> float:
    """Adam on the (power-asymmetric) squared error between the policy mean and the teacher's actions;
    the last epoch's mean loss."""
    import torch

    pol = model.policy
    params = [*pol.mlp_extractor.policy_net.parameters(), *pol.action_net.parameters()]
    if getattr(pol, "share_features_extractor", True):
        params += list(pol.features_extractor.parameters())
    opt = torch.optim.Adam(params, lr=s.learning_rate)
    xt = torch.as_tensor(stats.normalize_obs(x), dtype=torch.float32)
    yt = torch.as_tensor(y, dtype=torch.float32)
    n = len(xt)
    pol.set_training_mode(True)
    loss_mean = float("nan")
    for _ in range(s.epochs):
        perm = rng.permutation(n)
        total = 0.0
        for i in range(0, n, s.batch_size):
            idx = torch.as_tensor(perm[i : i + s.batch_size])
            feats = pol.extract_features(xt[idx], pol.pi_features_extractor)
            mean = pol.action_net(pol.mlp_extractor.forward_actor(feats))
            loss = weighted_squared_error(mean, yt[idx], s.over_weight)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        loss_mean = total / n
    pol.set_training_mode(False)
    return loss_mean


def _build_model(env_id: str, hp: dict[str, Any], seed: int):
    from stable_baselines3 import PPO

    from agents.train import make_env
    from agents.train_config import ppo_kwargs

    venv = make_env(env_id, 1, seed, hp, "dummy")
    kw = {k: v for k, v in ppo_kwargs(hp).items() if k == "policy_kwargs"}
    model = PPO(hp.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu", verbose=0, **kw)
    return model, venv


def _save_student(run: Path, model, stats, dataset: dict[str, np.ndarray], used: dict[str, Any]) -> None:
    """model.zip, vecnormalize.npz, dataset.npz (the labelled decisions) and config.yaml, each written atomically."""
    import yaml

    with atomic_path(run / "model.zip") as tmp:
        model.save(tmp)
    stats.save(run / "vecnormalize.npz")
    with atomic_path(run / "dataset.npz") as tmp:
        np.savez_compressed(tmp, **dataset)
    write_text_atomic(run / "config.yaml", yaml.safe_dump(used, sort_keys=False))


def distill(
    config: str | Path | dict[str, Any],
    out: str | Path,
    seed: int = 0,
    force: bool = False,
    verbose: bool = True,
    env_wrappers: list | None = None,
) -> Path:
    """Train one student (see the module docstring); return its run folder.

    ``env_wrappers`` (tests) wraps the rollout env (e.g. to poison ``info``); the student never sees it.
    """
    import gymnasium as gym
    import torch

    import mdep_env  # noqa: F401
    from agents.run_folder import write_json_atomic

    env_id, hp, agent, s = load_distill_config(config)
    if int(seed) < 0:
        raise ConfigError(f"seed = {seed} must be an integer >= 0")
    run = Path(out)
    if (run / "meta.json").exists() and not force:
        raise ConfigError(f"run folder {run} holds a run (meta.json); use --force to overwrite it, or another --out")
    run.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    seeds = rng.permutation(check_seed_range(*s.episode_seeds))[: s.iterations * s.episodes_per_iteration].tolist()
    model, venv = _build_model(env_id, hp, seed)
    n_actions = int(model.action_space.shape[0])
    env = gym.make(env_id)
    for w in env_wrappers or []:
        env = w(env)
    setup = setup_of(env, env_id)
    teacher = make_teacher(env_id, s)
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    rewards: list[np.ndarray] = []  # the env's reward of each decision, and its launch: value targets of a warm start
    episode_of: list[np.ndarray] = []
    student: Student | None = None
    stats = None
    t_wall, t_cpu = time.time(), time.process_time()
    teacher_cpu = fit_cpu = 0.0
    iters = []
    for it in range(s.iterations):
        beta = s.beta_decay**it
        mix = DAggerMixture(teacher, student, beta, input_history({env_id: hp}, n_actions), rng)
        ep_seeds = seeds[it * s.episodes_per_iteration : (it + 1) * s.episodes_per_iteration]
        dv, viol = [], 0
        for es in ep_seeds:
            rec = run_ground_episode(env, mix, int(es), env_id, setup)
            rewards.append(np.asarray(rec.rewards, dtype=np.float64))
            episode_of.append(np.full(len(rec.rewards), len(episode_of), dtype=np.int64))
            dv.append(0.0 if rec.violation else float(rec.delta_v_over_c))
            viol += bool(rec.violation)
        xs.append(np.stack(mix.inputs))
        ys.append(np.stack(mix.labels))
        teacher_cpu += mix.teacher_cpu_s
        x, y = np.concatenate(xs), np.concatenate(ys)
        stats = observation_stats(x)
        c0 = time.process_time()
        loss = fit(model, x, y, stats, s, rng)
        fit_cpu += time.process_time() - c0
        student = Student(model, stats)
        row = {
            "iteration": it,
            "beta": beta,
            "episodes": len(ep_seeds),
            "decisions": int(len(mix.inputs)),
            "student_decisions": mix.student_steps,
            "rollout_safe_delta_v_mean": float(np.mean(dv)),
            "rollout_violations": viol,
            "dataset": int(len(x)),
            "train_mse": loss,
            "teacher_cpu_s": mix.teacher_cpu_s,
            "wall_s": time.time() - t_wall,
        }
        iters.append(row)
        if verbose:
            print(json.dumps(row), flush=True)
    env.close()
    venv.close()

    dataset = {
        "inputs": np.concatenate(xs),
        "labels": np.concatenate(ys),
        "rewards": np.concatenate(rewards),
        "episode": np.concatenate(episode_of),
    }
    hp = {**copy.deepcopy(hp), "n_timesteps": int(sum(r["decisions"] for r in iters))}  # labelled decisions
    _save_student(run, model, stats, dataset, {env_id: hp, "agents": dict(agent), "distill": asdict(s)})
    wall = time.time() - t_wall
    meta = {
        "env_id": env_id,
        "algo": "ppo",
        "kind": "distilled",
        "status": "finished",
        "seed": int(seed),
        "teacher": s.teacher,
        "teacher_kwargs": s.teacher_kwargs,
        "teacher_privileged": bool(getattr(teacher, "privileged", False)),
        "episode_seed_range": list(s.episode_seeds),
        "episode_seeds": [int(v) for v in seeds],
        "timesteps": int(sum(r["decisions"] for r in iters)),
        "episodes": int(sum(r["episodes"] for r in iters)),
        "wall_time_s": wall,
        "cpu_s": time.process_time() - t_cpu,
        "teacher_cpu_s": teacher_cpu,
        "fit_cpu_s": fit_cpu,
        "iterations": iters,
        "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    write_json_atomic(run / "meta.json", meta)
    if verbose:
        print(f"run folder: {run} ({meta['episodes']} launches, {meta['timesteps']} decisions, {wall:.0f} s)")
    return run


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog="python -m agents.distill", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", required=True, help="a distillation config, e.g. configs/distill/delayed.yaml")
    ap.add_argument("--seed", type=bounded_int(0, 2**31 - 1), default=0, help="training seed (network, episode draw)")
    ap.add_argument("--out", required=True, help="run folder")
    ap.add_argument("--force", action="store_true", help="overwrite a run folder that holds a run")
    a = ap.parse_args(argv)
    try:
        distill(a.config, a.out, a.seed, a.force)
    except ConfigError as exc:
        raise UsageError(str(exc)) from None
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(main, "python -m agents.distill"))
