"""Train PPO on an MDEP env from an rl-zoo3-style YAML file.

    python -m agents.train --config configs/ppo/default.yaml [--out runs/NAME] [--seed 0]
                           [--n-timesteps N] [--resume runs/NAME/checkpoints/rl_model_200000_steps.zip]
                           [--tensorboard] [--no-progress]

The YAML file has one top-level key per env id, as in rl-zoo3 (``MDEP-v0``,
``MDEP-Randomized-v0``...), holding ``n_envs``, ``n_timesteps``, ``policy``, PPO keyword
arguments, ``normalize`` (bool or a ``"dict(...)"`` string), ``policy_kwargs`` (a
``"dict(...)"`` string), ``env_kwargs`` and ``env_wrapper`` (rl-zoo3's syntax: a dotted
class name, or a list of ``{dotted name: kwargs}``). A second top-level key ``agents``,
which rl-zoo3 ignores, holds this script's settings (seed, vec_env, eval and checkpoint
frequencies in env steps, eval env id, n_eval_episodes). The first key that is a registered
MDEP id is the training env (``--env`` picks another).

The run folder gets ``model.zip`` (the last model), ``best_model.zip`` (EvalCallback) with
``best_vecnormalize.pkl`` (its statistics), ``vecnormalize.pkl``, ``config.yaml`` (the config used,
with the resolved settings), ``meta.json`` (timesteps, wall time, steps/s), ``monitor/`` (episode returns),
``evaluations.npz``, ``checkpoints/`` and ``learning_curve.png``.
"""

from __future__ import annotations

import argparse
import copy
import importlib
import json
import os
import re
import shutil
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ZOO_KEYS = {
    "n_envs",
    "n_timesteps",
    "policy",
    "normalize",
    "policy_kwargs",
    "env_kwargs",
    "env_wrapper",
    "frame_stack",
    "callback",
    "vec_env_wrapper",
}
AGENT_DEFAULTS: dict[str, Any] = {
    "seed": 0,
    "vec_env": "dummy",  # "dummy" (one process), "subproc" (n_envs worker processes) or "mdep" (MDEPVectorEnv)
    "eval_env": None,  # None: the training env id
    "eval_freq": 20000,  # env steps (divided by n_envs for the callback)
    "n_eval_episodes": 10,
    "checkpoint_freq": 100000,  # env steps
    "device": "cpu",
}


def _eval_dict(text: Any) -> Any:
    """rl-zoo3 writes dicts as strings: "dict(net_arch=[64, 64])"."""
    if not isinstance(text, str):
        return text
    import torch.nn as nn  # noqa: F401  (activation_fn=nn.Tanh in policy_kwargs)

    return eval(text, {"dict": dict, "nn": nn, "__builtins__": {}})  # noqa: S307 - config files are trusted


def _import(dotted: str):
    mod, _, name = dotted.rpartition(".")
    return getattr(importlib.import_module(mod), name)


def load_config(path: str | Path, env_id: str | None = None) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """Return (env id, zoo hyper-parameters, agent settings) of a YAML file."""
    import mdep_env.envs.registration as reg

    with open(path) as fh:
        data = yaml.safe_load(fh) or {}
    if env_id is None:
        ids = [k for k in data if k in reg.ENV_IDS]
        if not ids:
            raise ValueError(f"{path}: no top-level key is an MDEP env id ({', '.join(reg.ENV_IDS)})")
        env_id = ids[0]
    if env_id not in data:
        raise ValueError(f"{path}: no top-level key {env_id!r}")
    hp = dict(data[env_id])
    agent = {**AGENT_DEFAULTS, **(data.get("agents") or {})}
    unknown = set(agent) - set(AGENT_DEFAULTS)
    if unknown:
        raise ValueError(f"{path}: unknown 'agents' keys {sorted(unknown)}; known {sorted(AGENT_DEFAULTS)}")
    return env_id, hp, agent


def wrapper_spec(hp: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """rl-zoo3 env_wrapper -> [(dotted class name, kwargs)]."""
    w = hp.get("env_wrapper")
    if w is None:
        return []
    if isinstance(w, str):
        return [(w, {})]
    out = []
    for item in w:
        if isinstance(item, str):
            out.append((item, {}))
        else:
            ((name, kw),) = item.items()
            out.append((name, dict(kw or {})))
    return out


def make_wrapper(spec: list[tuple[str, dict[str, Any]]]):
    """The wrappers of a spec as one picklable callable (None for none)."""
    if not spec:
        return None
    from agents.vec_env import WrapperChain

    return WrapperChain([(_import(n), kw) for n, kw in spec])


def make_env(
    env_id: str,
    n_envs: int,
    seed: int,
    hp: dict[str, Any],
    vec_env: str = "dummy",
    monitor_dir: str | None = None,
    wrapper_overrides: dict[str, Any] | None = None,
):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    spec = wrapper_spec(hp)
    if wrapper_overrides is not None:
        spec = [(n, {**kw, **wrapper_overrides}) for n, kw in spec]
    env_kwargs = _eval_dict(hp.get("env_kwargs")) or {}
    if vec_env == "mdep":
        from stable_baselines3.common.vec_env import VecMonitor

        from agents.vec_env import MDEPSB3VecEnv

        wrap = make_wrapper(spec)
        venv = MDEPSB3VecEnv(env_id, n_envs, env_kwargs=env_kwargs, wrappers=[wrap] if wrap else [])
        venv.seed(seed)
        filename = str(Path(monitor_dir) / "vec") if monitor_dir is not None else None
        return VecMonitor(venv, filename=filename)
    if vec_env not in ("dummy", "subproc"):
        raise ValueError(f"agents.vec_env = {vec_env!r} is invalid; allowed 'dummy', 'subproc', 'mdep'")
    return make_vec_env(
        f"mdep_env:{env_id}",
        n_envs=n_envs,
        seed=seed,
        env_kwargs=env_kwargs,
        monitor_dir=monitor_dir,
        wrapper_class=make_wrapper(spec),
        vec_env_cls=SubprocVecEnv if vec_env == "subproc" else DummyVecEnv,
    )


def ppo_kwargs(hp: dict[str, Any]) -> dict[str, Any]:
    kw = {k: v for k, v in hp.items() if k not in ZOO_KEYS}
    for key in ("learning_rate", "clip_range"):
        v = kw.get(key)
        if isinstance(v, str) and v.startswith("lin_"):  # rl-zoo3's linear schedule
            x0 = float(v[4:])
            kw[key] = lambda p, x0=x0: p * x0
    if "policy_kwargs" in hp:
        kw["policy_kwargs"] = _eval_dict(hp["policy_kwargs"])
    return kw


def normalize_kwargs(hp: dict[str, Any]) -> dict[str, Any] | None:
    n = hp.get("normalize", False)
    if n is True:
        return {}
    if not n:
        return None
    return dict(_eval_dict(n))


def plot_learning_curve(run_dir: Path, title: str = "") -> Path | None:
    """learning_curve.png: training episode returns (monitor) and the EvalCallback means."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs, ys = [], []
    for f in sorted((run_dir / "monitor").glob("*.monitor.csv")):
        rows = np.genfromtxt(f, delimiter=",", skip_header=2, ndmin=2)
        if rows.size == 0:
            continue
        # r, l, t: order the episodes by wall time, cumulate lengths per env
        xs.append(np.cumsum(rows[:, 1]) * len(list((run_dir / "monitor").glob("*.monitor.csv"))))
        ys.append(rows[:, 0])
    fig, ax = plt.subplots(figsize=(7, 4))
    if xs:
        x = np.concatenate(xs)
        y = np.concatenate(ys)
        order = np.argsort(x)
        x, y = x[order], y[order]
        w = max(1, len(y) // 100)
        ym = np.convolve(y, np.ones(w) / w, mode="valid")
        ax.plot(x, y, ".", ms=1, alpha=0.2, color="C0")
        ax.plot(x[w - 1 :], ym, color="C0", label=f"training episodes (env return, mean of {w})")
    ev = run_dir / "evaluations.npz"
    if ev.exists():
        d = np.load(ev)
        r = d["results"]
        ax.errorbar(
            d["timesteps"],
            r.mean(axis=1),
            yerr=r.std(axis=1),
            color="C1",
            marker="o",
            ms=3,
            label="EvalCallback (shaped return)",
        )
    ax.set_xlabel("env steps")
    ax.set_ylabel("episode return (= Delta v/c / beta_ref when safe)")
    ax.set_title(title or run_dir.name)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    out = run_dir / "learning_curve.png"
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def train(
    config: str | Path,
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
    callbacks: list | None = None,
) -> Path:
    """Train one PPO run into its run folder and return the folder.

    ``callbacks``: extra SB3 callbacks run after the checkpoint and evaluation callbacks (agents.sweep
    reports progress to Ray Tune through one).
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    import mdep_env  # noqa: F401

    env_id, hp, agent = load_config(config, env_id)
    if vec_env is not None:
        agent["vec_env"] = vec_env
    if seed is not None:
        agent["seed"] = int(seed)
    if n_timesteps is not None:
        hp["n_timesteps"] = int(n_timesteps)
    seed = int(agent["seed"])
    total = int(float(hp.get("n_timesteps", 1e6)))
    n_envs = int(hp.get("n_envs", 1))
    run_dir = Path(out) if out else Path("runs") / f"{Path(config).stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "monitor").mkdir(exist_ok=True)
    torch.set_num_threads(1)
    set_random_seed(seed)

    venv = make_env(env_id, n_envs, seed, hp, agent["vec_env"], monitor_dir=str(run_dir / "monitor"))
    eval_id = agent["eval_env"] or env_id
    eval_env = make_env(eval_id, 1, seed + 10_000, hp, "dummy")
    if agent["vec_env"] == "mdep":
        from stable_baselines3.common.vec_env import VecMonitor

        # SB3 syncs VecNormalize statistics layer by layer: the eval env needs the same layers
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="The environment is already wrapped with a `Monitor`")
            eval_env = VecMonitor(eval_env)
    nk = normalize_kwargs(hp)
    ckpt_dir = run_dir / "checkpoints"
    if nk is not None:
        if resume:
            vn_path = _checkpoint_vecnormalize(Path(resume))
            venv = VecNormalize.load(str(vn_path), venv)
            venv.training = True
        else:
            venv = VecNormalize(venv, **nk)
        eval_env = VecNormalize(
            eval_env, training=False, norm_obs=nk.get("norm_obs", True), norm_reward=False, clip_obs=nk.get("clip_obs", 10.0)
        )

    kw = ppo_kwargs(hp)
    tb = None
    if tensorboard:
        try:
            import tensorboard  # noqa: F401

            tb = str(run_dir / "tb")
        except ImportError:
            print("tensorboard is not installed; no TensorBoard logs", file=sys.stderr)
    if resume:
        model = PPO.load(str(resume), env=venv, device=agent["device"], tensorboard_log=tb)
        done = int(model.num_timesteps)
    else:
        model = PPO(
            hp.get("policy", "MlpPolicy"), venv, seed=seed, device=agent["device"], verbose=0, tensorboard_log=tb, **kw
        )
        done = 0

    used = {env_id: copy.deepcopy(hp), "agents": dict(agent)}
    used["agents"]["resumed_from"] = str(resume) if resume else None
    with open(run_dir / "config.yaml", "w") as fh:
        yaml.safe_dump(used, fh, sort_keys=False)

    callbacks_extra = list(callbacks or [])
    callbacks = [
        CheckpointCallback(
            max(1, int(agent["checkpoint_freq"]) // n_envs),
            str(ckpt_dir),
            name_prefix="rl_model",
            save_vecnormalize=nk is not None,
        ),
        EvalCallback(
            eval_env,
            n_eval_episodes=int(agent["n_eval_episodes"]),
            eval_freq=max(1, int(agent["eval_freq"]) // n_envs),
            log_path=str(run_dir),
            best_model_save_path=str(run_dir),
            callback_on_new_best=_save_stats_callback(venv, run_dir / "best_vecnormalize.pkl") if nk is not None else None,
            deterministic=True,
            verbose=0,
        ),
    ]
    if max_minutes:
        callbacks.append(WallClockLimit(60.0 * float(max_minutes)))
    callbacks.extend(callbacks_extra)
    remaining = max(0, total - done)
    t0 = time.time()
    model.learn(remaining, callback=callbacks, progress_bar=progress_bar, reset_num_timesteps=not resume, tb_log_name="ppo")
    wall = time.time() - t0
    model.save(run_dir / "model.zip")
    if nk is not None:
        venv.save(str(run_dir / "vecnormalize.pkl"))
    steps = int(model.num_timesteps) - done
    meta = {
        "env_id": env_id,
        "eval_env_id": eval_id,
        "timesteps": int(model.num_timesteps),
        "timesteps_this_run": steps,
        "wall_time_s": wall,
        "steps_per_s": steps / wall if wall > 0 else None,
        "n_envs": n_envs,
        "vec_env": agent["vec_env"],
        "seed": seed,
        "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "wrapper": wrapper_spec(hp),
        "resumed_from": str(resume) if resume else None,
        "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    with open(run_dir / "meta.json", "w") as fh:
        json.dump(meta, fh, indent=2)
    plot_learning_curve(run_dir, f"PPO on {env_id}: {model.num_timesteps} steps, {wall / 60:.1f} min")
    venv.close()
    eval_env.close()
    if verbose:
        print(f"run folder: {run_dir}  ({steps} steps in {wall:.1f} s, {steps / max(wall, 1e-9):.0f} steps/s)")
    return run_dir


def _save_stats_callback(venv, path: Path):
    """EvalCallback's callback_on_new_best: save the VecNormalize statistics that go with best_model.zip."""
    from stable_baselines3.common.callbacks import BaseCallback

    class _SaveStats(BaseCallback):
        def _on_step(self) -> bool:
            venv.save(str(path))
            return True

    return _SaveStats()


def _wall_clock_callback():
    from stable_baselines3.common.callbacks import BaseCallback

    class _WallClockLimit(BaseCallback):
        """Stop training (cleanly: the run folder is still written) after ``seconds`` of wall time."""

        def __init__(self, seconds: float) -> None:
            super().__init__()
            self.seconds = seconds
            self.t0 = time.time()

        def _on_training_start(self) -> None:
            self.t0 = time.time()

        def _on_step(self) -> bool:
            return time.time() - self.t0 < self.seconds

    return _WallClockLimit


def WallClockLimit(seconds: float):  # noqa: N802 - a class factory (SB3 imported lazily)
    return _wall_clock_callback()(seconds)


def _checkpoint_vecnormalize(ckpt: Path) -> Path:
    """rl_model_<n>_steps.zip -> rl_model_vecnormalize_<n>_steps.pkl (or vecnormalize.pkl next to model.zip)."""
    m = re.search(r"(.*)_(\d+)_steps\.zip$", ckpt.name)
    cands = []
    if m:
        cands.append(ckpt.with_name(f"{m.group(1)}_vecnormalize_{m.group(2)}_steps.pkl"))
    cands.append(ckpt.with_name("vecnormalize.pkl"))
    cands.append(ckpt.parent.parent / "vecnormalize.pkl")
    for c in cands:
        if c.exists():
            return c
    raise FileNotFoundError(f"no VecNormalize statistics for {ckpt} (looked for {', '.join(map(str, cands))})")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m agents.train", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", required=True, help="rl-zoo3-style YAML, e.g. configs/ppo/default.yaml")
    ap.add_argument("--env", default=None, help="top-level key (env id) to use; default: the first MDEP id")
    ap.add_argument("--out", default=None, help="run folder (default runs/<config>-<time>)")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--n-timesteps", type=int, default=None, help="override n_timesteps (total, also on resume)")
    ap.add_argument("--resume", default=None, help="a checkpoint .zip to continue from")
    ap.add_argument("--tensorboard", action="store_true", help="TensorBoard logs in <run>/tb (needs tensorboard)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--max-minutes", type=float, default=None, help="stop cleanly after this wall time")
    ap.add_argument("--ship", default=None, help="after training, copy model + statistics + config to this folder")
    ap.add_argument(
        "--vec-env",
        choices=("dummy", "subproc", "mdep"),
        default=None,
        help="override agents.vec_env: one process, SB3 SubprocVecEnv, or the parallel MDEPVectorEnv",
    )
    a = ap.parse_args(argv)
    run = train(
        a.config,
        a.out,
        a.env,
        a.seed,
        a.n_timesteps,
        a.resume,
        a.tensorboard,
        not a.no_progress,
        max_minutes=a.max_minutes,
        vec_env=a.vec_env,
    )
    if a.ship:
        ship(run, a.ship)
    return 0


def ship(run_dir: str | Path, dest: str | Path, model: str = "model.zip") -> Path:
    """Copy a run's model, statistics, config, meta and learning curve to ``dest`` (the shipped policy)."""
    run_dir, dest = Path(run_dir), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy(run_dir / model, dest / "model.zip")
    for f in ("vecnormalize.pkl", "config.yaml", "meta.json", "learning_curve.png", "evaluations.npz"):
        if (run_dir / f).exists():
            shutil.copy(run_dir / f, dest / f)
    return dest


if __name__ == "__main__":
    sys.exit(main())
