"""Train PPO, SAC or RecurrentPPO on an MDEP env from an rl-zoo3-style YAML file.

    python -m agents.train --config configs/ppo/default.yaml [--out runs/NAME] [--seed 0]
                           [--n-timesteps N] [--resume runs/NAME/model.zip] [--force]
                           [--tensorboard] [--verbose {0,1,2}] [--progress {auto,bar,lines,none}]

The config format (rl-zoo3's, plus an ``agents`` key) is described in :mod:`agents.train_config`
and docs/training.md; the algorithm is ``agents.algo`` (``ppo``, ``sac``, ``recurrent_ppo``) or
the config's folder (``configs/sac/...``), see :mod:`agents.algorithms`. The run folder gets
``model.zip`` (the last model), ``vecnormalize.npz`` (its normalisation statistics),
``best_model.zip`` and ``best_vecnormalize.npz`` (EvalCallback's best, on the selection launches
from 1,000 + seed: never held-out ones), ``config.yaml`` (the
config used), ``meta.json`` (status, timesteps, wall time, the segments of a resumed run),
``progress.csv`` (SB3's logger), ``monitor/vec.monitor.csv`` (training episodes),
``evaluations.npz``, ``checkpoints/`` (by env steps and by wall time), ``tb/`` (with
``--tensorboard``), ``learning_curve.png`` and, for SAC, ``replay_buffer.npz``.

SIGINT or SIGTERM stops the run at the next env step and saves the model, statistics and
meta.json (``status: interrupted``); ``--resume RUN/model.zip`` continues it in the same folder,
appending to progress.csv, the monitor file and evaluations.npz. A folder in use is locked
(``.lock``); a folder that holds a run is not overwritten without ``--force``.

Model zips and checkpoints are SB3 files that contain pickled objects: SB3's own ``PPO.load``
(``SAC.load``, ``RecurrentPPO.load``) can execute code from them, so they must come from a
trusted source. agents.train resumes from them without unpickling those objects
(:func:`agents.artifacts.load_model`).
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents import warm_start
from agents.algorithms import ALGORITHMS, Algorithm, check_policy_kwargs
from agents.artifacts import (
    ChecksumError,
    NormalizationStats,
    UnsafeFileError,
    load_model,
    load_replay_buffer,
    save_replay_buffer,
)
from agents.literals import LiteralError
from agents.run_folder import (
    RUN_ARTIFACTS,
    RunFolderError,
    RunLock,
    checkpoint_stats,
    checkpoint_steps,
    clear_previous_run,
    copy_history,
    latest_model,
    make_vec_monitor,
    plot_learning_curve,
    previous_run,
    progress_csv_format,
    read_evaluations,
    remove_new_artifacts,
    run_of_checkpoint,
    ship,
    write_json_atomic,
)
from agents.seeds import SELECTION_SEED_0
from agents.train_config import (
    AGENT_DEFAULTS,
    ConfigError,
    algo_kwargs,
    env_kwargs,
    load_config,
    make_wrapper,
    normalize_kwargs,
    ppo_kwargs,
    read_config_mapping,
    wrapper_spec,
)
from mdep_env.safe_io import UnsafeInputError, atomic_path, check_writable_folder, write_text_atomic

__all__ = [
    "AGENT_DEFAULTS",
    "ConfigError",
    "algo_kwargs",
    "load_config",
    "load_warm_start",
    "main",
    "make_env",
    "make_wrapper",
    "normalize_kwargs",
    "plot_learning_curve",
    "ppo_kwargs",
    "ship",
    "train",
    "wrapper_spec",
]

# errors that are the user's (a one-line message and exit code 2 at the command line)
USER_ERRORS = (
    ConfigError, LiteralError, RunFolderError, UnsafeFileError, UnsafeInputError, ChecksumError, FileNotFoundError
)
EXIT_CODES = {"SIGINT": 130, "SIGTERM": 143}  # the shell's 128 + signal number
PROGRESS_MODES = ("auto", "bar", "lines", "none")
REPLAY_FILE = "replay_buffer.npz"


def load_warm_start(path: str | Path | dict[str, Any], algo: str):
    """The checked ``warm_start`` section of a config (:class:`agents.warm_start.WarmStart`), or None.

    A warm start needs ``agents.algo: ppo_lagrangian`` (its imitation term lives there; with
    ``lagrangian_lr: 0`` the multiplier stays 0 and the update is PPO's).
    """
    data, src = read_config_mapping(path)
    w = warm_start.warm_start_settings(data.get("warm_start") if isinstance(data, dict) else None, src)
    if w is not None and algo != "ppo_lagrangian":
        raise ConfigError(f"{src}: warm_start needs agents.algo = ppo_lagrangian (got {algo!r})")
    return w


def make_env(
    env_id: str,
    n_envs: int,
    seed: int,
    hp: dict[str, Any],
    vec_env: str = "dummy",
    monitor_file: str | Path | None = None,
    wrapper_overrides: dict[str, Any] | None = None,
    append_monitor: bool = False,
):
    """The SB3 VecEnv of a config, wrapped in a VecMonitor (writing ``monitor_file`` if given)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    spec = wrapper_spec(hp)
    if wrapper_overrides is not None:
        spec = [(n, {**kw, **wrapper_overrides}) for n, kw in spec]
    kwargs = env_kwargs(hp)
    if vec_env == "auto":
        from agents.vec_env import batchable

        vec_env = "batched" if batchable(env_id, kwargs, make_wrapper(spec)) else "dummy"
    if vec_env in ("mdep", "batched"):
        from agents.vec_env import MDEPBatchedVecEnv, MDEPSB3VecEnv

        wrap = make_wrapper(spec)
        cls = MDEPBatchedVecEnv if vec_env == "batched" else MDEPSB3VecEnv
        venv = cls(env_id, n_envs, env_kwargs=kwargs, wrappers=[wrap] if wrap else [])
        venv.seed(seed)
    elif vec_env in ("dummy", "subproc"):
        venv = make_vec_env(
            f"mdep_env:{env_id}",
            n_envs=n_envs,
            seed=seed,
            env_kwargs=kwargs,
            wrapper_class=_WorkerIgnoresSigint(make_wrapper(spec)) if vec_env == "subproc" else make_wrapper(spec),
            vec_env_cls=SubprocVecEnv if vec_env == "subproc" else DummyVecEnv,
        )
    else:
        raise ConfigError(f"agents.vec_env = {vec_env!r} is invalid; allowed 'auto', 'batched', 'dummy', 'subproc', 'mdep'")
    if monitor_file is None:
        import warnings

        from stable_baselines3.common.vec_env import VecMonitor

        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="The environment is already wrapped with a `Monitor`")
            return VecMonitor(venv)
    return make_vec_monitor(venv, Path(monitor_file), append_monitor)


class _WorkerIgnoresSigint:
    """SubprocVecEnv's env wrapper hook: in a worker process, ignore SIGINT, then apply ``wrap``.

    Ctrl-C signals the whole process group; SB3's workers would exit on it and the main process
    could not finish the step it stops at. The main process handles the signal (a clean stop) and
    closes the workers.
    """

    def __init__(self, wrap) -> None:
        self.wrap = wrap

    def __call__(self, env):
        import multiprocessing
        import signal

        if multiprocessing.parent_process() is not None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        return self.wrap(env) if self.wrap is not None else env


def _seed_eval_history(ev_cb, history: dict[str, np.ndarray] | None, n_episodes: int, path: Path) -> None:
    """Start EvalCallback's lists from an earlier evaluations.npz, so that its rewrite keeps them."""
    if history is None or len(history["timesteps"]) == 0:
        return
    results = history["results"]
    if results.ndim != 2 or results.shape[1] != n_episodes:
        raise ConfigError(
            f"{path} holds evaluations of {results.shape[-1]} episodes; agents.n_eval_episodes is {n_episodes}: "
            "keep the run's value when resuming"
        )
    ev_cb.evaluations_timesteps = [int(t) for t in history["timesteps"]]
    ev_cb.evaluations_results = [list(map(float, r)) for r in results]
    ev_cb.evaluations_length = [list(map(int, r)) for r in history["ep_lengths"]]
    ev_cb.best_mean_reward = float(results.mean(axis=1).max())


def _make_logger(run_dir: Path, verbose: int, tensorboard: bool, append: bool):
    from stable_baselines3.common.logger import DEBUG, INFO, HumanOutputFormat, Logger

    formats = [progress_csv_format(run_dir / "progress.csv", append)]
    if verbose >= 1:
        formats.append(HumanOutputFormat(sys.stdout))
    if tensorboard:
        try:
            from stable_baselines3.common.logger import TensorBoardOutputFormat
            from torch.utils.tensorboard import SummaryWriter  # noqa: F401
        except ImportError:
            raise ConfigError("--tensorboard needs the tensorboard package: pip install 'mdep-env[tensorboard]'") from None
        formats.append(TensorBoardOutputFormat(str(run_dir / "tb")))
    logger = Logger(folder=str(run_dir), output_formats=formats)
    logger.set_level(DEBUG if verbose >= 2 else INFO)
    return logger


def _progress_mode(progress: str, progress_bar: bool) -> str:
    if progress not in PROGRESS_MODES:
        raise ConfigError(f"progress = {progress!r} is invalid; allowed {', '.join(PROGRESS_MODES)}")
    if not progress_bar:
        return "none"
    if progress == "auto":
        return "bar" if sys.stdout.isatty() else "lines"
    return progress


def train(
    config: str | Path | dict[str, Any],
    out: str | Path | None = None,
    env_id: str | None = None,
    seed: int | None = None,
    n_timesteps: int | None = None,
    resume: str | Path | None = None,
    tensorboard: bool = False,
    progress_bar: bool = True,
    verbose: int = 1,
    max_minutes: float | None = None,
    vec_env: str | None = None,
    *,
    force: bool = False,
    progress: str = "auto",
    progress_every_steps: int | None = None,
    progress_every_s: float | None = 30.0,
    checkpoint_minutes: float | None = None,
    report: Callable[[dict[str, Any]], Any] | None = None,
    report_every_steps: int | None = None,
    callbacks: list | None = None,
    handle_signals: bool = True,
) -> Path:
    """Train (or continue) one PPO, SAC or RecurrentPPO run; return its run folder (``meta.json`` there records the results).

    Parameters
    ----------
    config
        An rl-zoo3-style YAML file, or the dict it parses to (Ray Tune trials pass modified dicts).
    out
        The run folder (default: the resumed checkpoint's run folder, else ``runs/<config>-<time>``).
        It is locked while training; if it holds a run, ``force`` is needed to overwrite it.
    resume
        A model zip (``RUN/model.zip``, ``RUN/checkpoints/rl_model_<n>_steps.zip``) to continue. Its
        normalisation statistics are the ``.npz`` beside it. Into another folder than the checkpoint's
        run, the source run's histories are copied first, so the new folder holds the whole history.
    n_timesteps
        Total env steps (also on resume: the run stops at this total).
    verbose
        0: CSV log only; 1: SB3's logger table on stdout after every update; 2: also debug records.
    progress
        ``auto`` (a bar on a terminal, plain lines otherwise), ``bar``, ``lines`` or ``none``
        (``progress_bar=False`` is ``none``). Lines every ``progress_every_steps`` env steps and/or
        ``progress_every_s`` seconds.
    checkpoint_minutes
        Wall time between checkpoints (overrides ``agents.checkpoint_minutes``); step checkpoints
        every ``agents.checkpoint_freq`` env steps as well.
    report
        ``report(dict) -> bool | None``, called after every evaluation and every ``report_every_steps``
        env steps (keys in :class:`agents.callbacks.ReportHook`); returning ``False`` stops the run
        (``status: stopped``). For Ray Tune: ``lambda r: tune.report(r)``.
    callbacks
        Extra SB3 callbacks.
    handle_signals
        Turn SIGINT/SIGTERM into a clean stop (only possible in the main thread).

    Returns
    -------
    Path
        The run folder. ``meta.json["status"]`` is ``finished``, ``interrupted`` (with ``signal``),
        ``stopped`` (by ``report``), ``time_limit`` (``max_minutes``) or ``failed`` (an exception,
        re-raised after saving).
    """
    import mdep_env  # noqa: F401  (registers the ids)

    # 1. settings: the config, with the call's overrides, checked before anything is written
    st = _settings(config, env_id, seed, n_timesteps, vec_env, checkpoint_minutes, max_minutes, progress, progress_bar)
    # 2. resume: the checkpoint, its statistics and its run's evaluations, read before anything is written
    if st.agent["resumed_from"] is not None and resume is None:
        raise ConfigError(
            f"{config}: agents.resumed_from = {st.agent['resumed_from']!r}: the config of a resumed run; "
            "continue it with --resume, or set the key to null to train it afresh"
        )
    res = _resume_point(resume, st)
    run_dir = _run_folder(out, res, config)
    check_writable_folder(run_dir)
    lock = RunLock(run_dir).acquire()
    run = _Run(run_dir)
    # what a setup that fails must leave as it found (everything, until --force removed the old run)
    existed = {name for name in RUN_ARTIFACTS if (run_dir / name).exists()}
    learning = False
    try:
        existed = _take_folder(run_dir, res, force)
        # 3. build: the envs, the model (new or resumed), the warm start, the logger and config.yaml
        _build(run, st, res, config, verbose, tensorboard)
        # 4. callbacks: signals, checkpoints, evaluation, reports, progress, the wall-clock limit
        cbs = _callbacks(run, st, res, report, report_every_steps, progress_every_steps, progress_every_s, max_minutes)
        cbs.extend(callbacks or [])
        _write_start_meta(run, st, res)
        learning = True
        # 5. learn, then 6. save (model, statistics, meta.json) whatever stopped the learning
        _learn(run, st, res, cbs, handle_signals)
        plot_learning_curve(
            run_dir, f"{st.spec.class_name} on {st.env_id}: {run.model.num_timesteps} steps, {run.wall / 60:.1f} min"
        )
        if verbose and run.status != "interrupted":
            print(f"run folder: {run_dir}  ({run.status}: {run.steps} steps in {run.wall:.1f} s, "
                  f"{run.steps / max(run.wall, 1e-9):.0f} steps/s)")
        return run_dir
    except BaseException:
        if not learning:
            remove_new_artifacts(run_dir, existed)  # a setup that failed leaves no half-seeded folder
        raise
    finally:
        for e in (run.venv, run.eval_env):
            if e is not None:
                e.close()
        lock.release()


@dataclass
class _Settings:
    """What one training uses: the config's sections with the call's overrides, checked."""

    config: str | Path | dict[str, Any]
    env_id: str
    hp: dict[str, Any]
    agent: dict[str, Any]
    spec: Algorithm
    kw: dict[str, Any]  # the algorithm's keyword arguments
    policy: str
    normalize: dict[str, Any] | None  # VecNormalize's keyword arguments (None: no normalisation)
    warm: warm_start.WarmStart | None
    mode: str  # progress display
    seed: int
    total: int  # env steps, the resumed ones included
    n_envs: int


@dataclass
class _Resume:
    """The checkpoint a run continues from."""

    ckpt: Path
    stats_path: Path | None
    history: dict[str, np.ndarray] | None  # the run's evaluations.npz
    old_meta: dict[str, Any] = field(default_factory=dict)


@dataclass
class _Run:
    """A training's state as its steps build it (closed by :func:`train` whatever happens)."""

    run_dir: Path
    venv: Any = None
    eval_env: Any = None
    model: Any = None
    done: int = 0  # env steps before this run
    replayed: int | None = None
    warm_meta: dict[str, Any] | None = None
    stopper: Any = None
    saver: Any = None
    ev_cb: Any = None
    hook: Any = None
    limit: Any = None
    meta: dict[str, Any] = field(default_factory=dict)
    segment: dict[str, Any] = field(default_factory=dict)
    status: str = "failed"
    wall: float = 0.0
    steps: int = 0


def _settings(
    config: str | Path | dict[str, Any],
    env_id: str | None,
    seed: int | None,
    n_timesteps: int | None,
    vec_env: str | None,
    checkpoint_minutes: float | None,
    max_minutes: float | None,
    progress: str,
    progress_bar: bool,
) -> _Settings:
    """Load and check the config, apply the call's overrides (each checked: one line naming it)."""
    env_id, hp, agent = load_config(config, env_id)
    if vec_env is not None:
        agent["vec_env"] = vec_env
    if seed is not None:
        if int(seed) < 0:
            raise ConfigError(f"seed = {seed} must be an integer >= 0")
        agent["seed"] = int(seed)
    if n_timesteps is not None:
        if int(n_timesteps) < 1:
            raise ConfigError(f"n_timesteps = {n_timesteps} must be an integer >= 1")
        hp["n_timesteps"] = int(n_timesteps)
    if checkpoint_minutes is not None:
        if not checkpoint_minutes > 0:
            raise ConfigError(f"checkpoint_minutes = {checkpoint_minutes} must be > 0")
        agent["checkpoint_minutes"] = float(checkpoint_minutes)
    if max_minutes is not None and not max_minutes > 0:
        raise ConfigError(f"max_minutes = {max_minutes} must be > 0")
    mode = _progress_mode(progress, progress_bar)
    nk = normalize_kwargs(hp)
    spec = ALGORITHMS[agent["algo"]]
    warm = load_warm_start(config, spec.name)
    kw = algo_kwargs(hp, spec.name)
    policy = hp.get("policy", spec.policies[0])
    try:
        where = f"{'config' if isinstance(config, dict) else config}: {env_id}.policy_kwargs"
        check_policy_kwargs(spec, policy, kw.get("policy_kwargs") or {}, where)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    _check_seed_ranges(int(agent["seed"]), int(hp["n_envs"]))
    return _Settings(config, env_id, hp, agent, spec, kw, policy, nk, warm, mode, int(agent["seed"]),
                     int(hp["n_timesteps"]), int(hp["n_envs"]))


def _check_seed_ranges(seed: int, n_envs: int) -> None:
    """The run's launches stay in the project's training range: env ``i`` trains on ``seed + i`` (below
    1,000) and the evaluation env on ``SELECTION_SEED_0 + seed`` (1,000 up); neither reaches the
    held-out launches (10,000 up), nor do the training launches overlap the selection ones."""
    if seed + n_envs > SELECTION_SEED_0:
        raise ConfigError(
            f"seed = {seed} with n_envs = {n_envs} trains on launches {seed}-{seed + n_envs - 1}; allowed "
            f"seed <= {SELECTION_SEED_0 - n_envs} (training launches below {SELECTION_SEED_0}, the selection "
            f"and held-out ones above)"
        )


def _resume_point(resume: str | Path | None, st: _Settings) -> _Resume | None:
    """The checkpoint to continue from, its statistics and its run's evaluations (a truncated history fails here)."""
    if resume is None:
        return None
    ckpt = Path(resume)
    if not ckpt.is_file():
        raise FileNotFoundError(f"--resume {ckpt}: no such checkpoint file")
    done = checkpoint_steps(ckpt)
    if done is not None and done >= st.total:
        raise ConfigError(
            f"--resume {ckpt}: the checkpoint is at {done} env steps, already at or past the total of {st.total} "
            "(--n-timesteps counts the resumed steps too): ask for more"
        )
    stats_path = checkpoint_stats(ckpt) if st.normalize is not None else None
    history = read_evaluations(run_of_checkpoint(ckpt) / "evaluations.npz")
    return _Resume(ckpt, stats_path, history)


def _run_folder(out: str | Path | None, res: _Resume | None, config: str | Path | dict[str, Any]) -> Path:
    """``out``; else the resumed checkpoint's run folder; else ``runs/<config>-<time>``."""
    if out is not None:
        return Path(out)
    if res is not None:
        return run_of_checkpoint(res.ckpt)
    stem = Path(config).stem if not isinstance(config, dict) else "run"
    return Path("runs") / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}"


def _take_folder(run_dir: Path, res: _Resume | None, force: bool) -> set[str]:
    """Clear a previous run (with ``force``) or refuse; copy a resumed run's history in. Returns what existed."""
    prev = previous_run(run_dir)
    same_run = res is not None and run_of_checkpoint(res.ckpt).resolve() == run_dir.resolve()
    if prev is not None and not same_run:
        if not force:
            hint = f"--resume {latest_model(run_dir)} to continue it, " if res is None else ""
            raise RunFolderError(
                f"run folder {run_dir} holds a run ({prev}, meta.json); "
                f"use {hint}--force to overwrite it, or another --out"
            )
        clear_previous_run(run_dir)
    existed = {name for name in RUN_ARTIFACTS if (run_dir / name).exists()}
    if res is not None and not same_run:
        copy_history(run_of_checkpoint(res.ckpt), run_dir)
    if res is not None:
        res.old_meta = _read_meta(run_of_checkpoint(res.ckpt))
    (run_dir / "monitor").mkdir(exist_ok=True)
    return existed


def _build(
    run: _Run, st: _Settings, res: _Resume | None, config: str | Path | dict[str, Any], verbose: int, tensorboard: bool
) -> None:
    """The training and evaluation envs, the model (new or resumed), the warm start, the logger, config.yaml."""
    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    set_random_seed(st.seed)
    append = res is not None
    run.venv = make_env(
        st.env_id, st.n_envs, st.seed, st.hp, st.agent["vec_env"], monitor_file=run.run_dir / "monitor" / "vec",
        append_monitor=append,
    )
    eval_id = st.agent["eval_env"] or st.env_id
    # SB3 syncs VecNormalize statistics layer by layer: the eval env has the same layers (VecMonitor).
    # Seeded in the selection range (1,000 up): training-time evaluations never see held-out launches.
    run.eval_env = make_env(eval_id, 1, SELECTION_SEED_0 + st.seed, st.hp, "dummy")
    nk = st.normalize
    if nk is not None:
        if res is not None:
            run.venv = NormalizationStats.load(res.stats_path).wrap(run.venv, training=True)
        else:
            run.venv = VecNormalize(run.venv, **nk)
        run.eval_env = VecNormalize(
            run.eval_env,
            training=False,
            norm_obs=nk.get("norm_obs", True),
            norm_reward=False,
            clip_obs=nk.get("clip_obs", 10.0),
        )
    verbose = int(verbose)
    spec, device = st.spec, st.agent["device"]
    if res is not None:
        run.model = load_model(res.ckpt, spec.name, env=run.venv, hp={"policy": st.policy, **st.kw}, device=device)
        run.done = int(run.model.num_timesteps)
        if spec.off_policy:
            run.replayed = _resume_replay_buffer(run.model, res.ckpt)
    else:
        run.model = spec.cls()(st.policy, run.venv, seed=st.seed, device=device, verbose=min(verbose, 1), **st.kw)
    if st.warm is not None:
        if res is None:
            run.warm_meta = warm_start.apply(run.model, run.venv if nk is not None else None, st.warm, str(config))
        else:
            warm_start.reattach(run.model, st.warm)
    run.model.set_logger(_make_logger(run.run_dir, verbose, tensorboard, append))

    used = {st.env_id: copy.deepcopy(st.hp), "agents": dict(st.agent)}
    used["agents"]["resumed_from"] = str(res.ckpt) if res else None
    if st.warm is not None:
        used["warm_start"] = st.warm.to_dict()
    write_text_atomic(run.run_dir / "config.yaml", yaml.safe_dump(used, sort_keys=False))


def _callbacks(
    run: _Run,
    st: _Settings,
    res: _Resume | None,
    report: Callable[[dict[str, Any]], Any] | None,
    report_every_steps: int | None,
    progress_every_steps: int | None,
    progress_every_s: float | None,
    max_minutes: float | None,
) -> list:
    """The SB3 callbacks of a run: signals, checkpoints, evaluation (best model), reports, progress, time limit."""
    from agents.callbacks import (
        AtomicEvalCallback,
        CheckpointSaver,
        ProgressLines,
        ReportHook,
        SaveStatsOnBest,
        SignalStop,
        WallClockLimit,
    )

    agent, total, run_dir = st.agent, st.total, run.run_dir
    norm = run.venv if st.normalize is not None else None
    run.stopper = SignalStop()
    minutes = agent["checkpoint_minutes"]
    run.saver = CheckpointSaver(run_dir / "checkpoints", norm, agent["checkpoint_freq"], 60.0 * minutes if minutes else None)
    if int(agent["eval_freq"]) > total - run.done:
        print(f"agents.train: warning: agents.eval_freq = {int(agent['eval_freq'])} env steps exceeds this run's "
              f"training budget of {total - run.done} steps: no evaluation will run (no evaluations.npz, no "
              f"best_model.zip); allowed eval_freq <= {total - run.done} for one", file=sys.stderr, flush=True)
    run.ev_cb = AtomicEvalCallback(
        run.eval_env,
        n_eval_episodes=int(agent["n_eval_episodes"]),
        eval_freq=max(1, int(agent["eval_freq"]) // st.n_envs),
        log_path=str(run_dir),
        best_model_save_path=str(run_dir),
        callback_on_new_best=SaveStatsOnBest(run.venv, run_dir / "best_vecnormalize.npz") if norm is not None else None,
        deterministic=True,
        verbose=0,
    )
    if res is not None:
        _seed_eval_history(run.ev_cb, res.history, int(agent["n_eval_episodes"]), run_dir)
    cbs = [run.stopper, run.saver, run.ev_cb]
    run.hook = ReportHook(report, total, run.ev_cb, report_every_steps) if report is not None else None
    if run.hook is not None:
        cbs.append(run.hook)
    if st.mode == "lines":
        cbs.append(ProgressLines(total, progress_every_steps, progress_every_s))
    run.limit = WallClockLimit(60.0 * float(max_minutes)) if max_minutes else None
    if run.limit is not None:
        cbs.append(run.limit)
    return cbs


def _write_start_meta(run: _Run, st: _Settings, res: _Resume | None) -> None:
    """meta.json at the start: the run's settings, ``status: running`` and this segment."""
    import torch

    ckpt = res.ckpt if res else None
    run.segment = {
        "started": time.strftime("%Y-%m-%d %H:%M:%S"),
        "timesteps_start": run.done,
        "resumed_from": str(ckpt) if ckpt else None,
    }
    if st.spec.off_policy and ckpt is not None:
        run.segment["replay_buffer_transitions_restored"] = run.replayed or 0
    eval_id = st.agent["eval_env"] or st.env_id
    run.meta = _meta(st.env_id, eval_id, st.hp, st.agent, st.n_envs, st.seed, torch.get_num_threads())
    run.meta.update(
        status="running",
        pid=os.getpid(),
        timesteps=run.done,
        resumed_from=str(ckpt) if ckpt else None,
        segments=[*(res.old_meta if res else {}).get("segments", []), run.segment],
    )
    if run.warm_meta is not None:
        run.meta["warm_start"] = run.warm_meta
    write_json_atomic(run.run_dir / "meta.json", run.meta)


def _learn(run: _Run, st: _Settings, res: _Resume | None, cbs: list, handle_signals: bool) -> None:
    """``model.learn`` to the total; whatever stops it, save the run and record how it ended in meta.json."""
    error, save_error = None, None
    stopper, model = run.stopper, run.model
    t0 = time.time()
    if handle_signals:
        stopper.install()
    try:
        model.learn(
            max(0, st.total - run.done),
            callback=cbs,
            progress_bar=st.mode == "bar",
            reset_num_timesteps=res is None,
            tb_log_name=st.spec.name,
        )
        run.status = "finished"
    except KeyboardInterrupt:  # a second signal, or Ctrl-C with handle_signals=False
        run.status = "interrupted"
        stopper.received = stopper.received or 2
    except BaseException as exc:
        error = f"{type(exc).__name__}: {exc}"
        raise
    finally:
        stopper.defer()
        run.wall = time.time() - t0
        if stopper.received is not None:
            run.status = "interrupted"
        elif run.hook is not None and run.hook.stopped:
            run.status = "stopped"
        elif run.limit is not None and run.limit.reached:
            run.status = "time_limit"
        try:
            _save_run(model, run.venv if st.normalize is not None else None, run.run_dir)
        except Exception as exc:  # noqa: BLE001 - recorded in meta.json, then raised below
            save_error, run.status = exc, "failed"
            error = error or f"saving the run: {type(exc).__name__}: {exc}"
        _write_end_meta(run, st, error)
        model.logger.close()
        stopper.restore()
    if save_error is not None:
        raise save_error


def _write_end_meta(run: _Run, st: _Settings, error: str | None) -> None:
    """meta.json at the end: status, steps, wall time, evaluations, checkpoints; the segment closed."""
    model, ev_cb, wall = run.model, run.ev_cb, run.wall
    run.steps = int(model.num_timesteps) - run.done
    run.segment.update(
        ended=time.strftime("%Y-%m-%d %H:%M:%S"),
        timesteps_end=int(model.num_timesteps),
        wall_time_s=wall,
        status=run.status,
    )
    run.meta.update(
        status=run.status,
        signal=run.stopper.signal_name,
        error=error,
        timesteps=int(model.num_timesteps),
        timesteps_this_run=run.steps,
        total_timesteps=st.total,
        wall_time_s=wall,
        steps_per_s=run.steps / wall if wall > 0 else None,
        finished=time.strftime("%Y-%m-%d %H:%M:%S"),
        eval_timesteps=[int(t) for t in ev_cb.evaluations_timesteps],
        eval_return_mean=[float(np.mean(r)) for r in ev_cb.evaluations_results],
        best_eval_return_mean=float(ev_cb.best_mean_reward) if ev_cb.evaluations_results else None,
        checkpoints=[str(p) for p in run.saver.saved],
    )
    run.meta.pop("pid", None)
    write_json_atomic(run.run_dir / "meta.json", run.meta)


def _save_run(model, venv_norm, run_dir: Path) -> None:
    """model.zip, vecnormalize.npz and (off-policy) replay_buffer.npz, each replaced atomically."""
    with atomic_path(run_dir / "model.zip") as tmp:
        model.save(tmp)
    if venv_norm is not None:
        NormalizationStats.from_vecnormalize(venv_norm).save(run_dir / "vecnormalize.npz")
    if getattr(model, "replay_buffer", None) is not None:
        save_replay_buffer(model.replay_buffer, run_dir / REPLAY_FILE)


def _resume_replay_buffer(model, ckpt: Path) -> int | None:
    """Refill an off-policy model's replay buffer from the replay_buffer.npz beside ``ckpt`` (None if absent).

    Only ``model.zip`` has one (the step checkpoints do not, to keep them small): resumed from a
    checkpoint, SAC starts from an empty buffer, and meta.json's segment says so.
    """
    path = ckpt.with_name(REPLAY_FILE)
    if ckpt.name != "model.zip" or not path.exists():
        return None
    try:
        return load_replay_buffer(model.replay_buffer, path)
    except ValueError as exc:
        raise ConfigError(f"--resume {ckpt}: {exc}") from None


def _read_meta(run_dir: Path) -> dict[str, Any]:
    import json

    p = run_dir / "meta.json"
    try:
        return json.loads(p.read_text()) if p.exists() else {}
    except (json.JSONDecodeError, OSError):
        return {}


def _meta(env_id, eval_id, hp, agent, n_envs, seed, threads) -> dict[str, Any]:
    return {
        "algo": agent["algo"],
        "env_id": env_id,
        "eval_env_id": eval_id,
        "n_envs": n_envs,
        "vec_env": agent["vec_env"],
        "seed": seed,
        "cpu_count": os.cpu_count(),
        "torch_threads": threads,
        "wrapper": wrapper_spec(hp),
    }


def build_parser() -> argparse.ArgumentParser:
    from mdep_env.cli_errors import ArgumentParser, bounded_float, bounded_int

    ap = ArgumentParser(prog="python -m agents.train", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", required=True, help="rl-zoo3-style YAML, e.g. configs/ppo/default.yaml")
    ap.add_argument("--env", default=None, help="top-level key (env id) to use; default: the first MDEP id")
    ap.add_argument("--out", default=None, help="run folder (default: the resumed run's, else runs/<config>-<time>)")
    ap.add_argument("--seed", type=bounded_int(0, 2**32 - 1), default=None)
    ap.add_argument("--n-timesteps", type=bounded_int(1, 10**12), default=None, help="total env steps (also on resume)")
    ap.add_argument("--resume", default=None, help="a model zip to continue from (RUN/model.zip or a checkpoint)")
    ap.add_argument("--force", action="store_true", help="overwrite a run folder that holds a run")
    ap.add_argument("--tensorboard", action="store_true", help="TensorBoard logs in <run>/tb (needs tensorboard)")
    ap.add_argument("--verbose", type=int, choices=(0, 1, 2), default=1, help="0 CSV only, 1 SB3 table on stdout, 2 debug")
    ap.add_argument("--progress", choices=PROGRESS_MODES, default="auto", help="auto: a bar on a terminal, lines otherwise")
    ap.add_argument("--no-progress", action="store_true", help="same as --progress none")
    positive = bounded_float(0.0, 1e7, lo_open=True)
    ap.add_argument("--progress-every-steps", type=bounded_int(1, 10**12), default=None, help="progress line every N steps")
    ap.add_argument("--progress-every-s", type=positive, default=30.0, help="progress line every S seconds")
    ap.add_argument("--checkpoint-minutes", type=positive, default=None, help="wall time between checkpoints, minutes")
    ap.add_argument("--max-minutes", type=positive, default=None, help="stop cleanly after this wall time, minutes")
    ap.add_argument("--ship", default=None, help="after training, copy model + statistics + config to this folder")
    ap.add_argument(
        "--vec-env",
        choices=("auto", "batched", "dummy", "subproc", "mdep"),
        default=None,
        help="override agents.vec_env: the batched env (auto: where the wrappers allow), one process env by env, "
        "SB3 SubprocVecEnv, or MDEPVectorEnv",
    )
    return ap


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        run = train(
            a.config,
            a.out,
            a.env,
            a.seed,
            a.n_timesteps,
            a.resume,
            a.tensorboard,
            not a.no_progress,
            verbose=a.verbose,
            max_minutes=a.max_minutes,
            vec_env=a.vec_env,
            force=a.force,
            progress=a.progress,
            progress_every_steps=a.progress_every_steps,
            progress_every_s=a.progress_every_s,
            checkpoint_minutes=a.checkpoint_minutes,
        )
    except USER_ERRORS as exc:
        print(f"agents.train: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("agents.train: interrupted before training started; nothing was saved", file=sys.stderr)
        return 130
    meta = _read_meta(run)
    if meta.get("status") == "interrupted":
        print(
            f"agents.train: interrupted by {meta.get('signal')} at {meta.get('timesteps')}/{meta.get('total_timesteps')} "
            f"steps; saved {run / 'model.zip'}, statistics and meta.json; continue with --resume {run / 'model.zip'}",
            file=sys.stderr,
        )
        return EXIT_CODES.get(meta.get("signal"), 130)
    if a.ship:
        ship(run, a.ship)
    return 0


if __name__ == "__main__":
    from mdep_env.cli_errors import run_command

    sys.exit(run_command(main, "python -m agents.train"))
