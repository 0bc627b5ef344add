"""SB3 callbacks of a training run: checkpoints by steps and wall time, stop on a signal, progress lines, a report hook.

SB3 is imported lazily by :func:`agents.train.train`; these classes import it at module import,
so import this module only where SB3 is wanted.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from agents.artifacts import NormalizationStats
from mdep_env.safe_io import atomic_path

__all__ = [
    "AtomicEvalCallback",
    "CheckpointSaver",
    "ProgressLines",
    "ReportHook",
    "SaveStatsOnBest",
    "SignalStop",
    "WallClockLimit",
]


def save_checkpoint(model, venv_norm, ckpt_dir: Path, prefix: str = "rl_model") -> Path:
    """``<prefix>_<n>_steps.zip`` and, with normalisation, ``<prefix>_vecnormalize_<n>_steps.npz``."""
    ckpt_dir.mkdir(parents=True, exist_ok=True)
    n = int(model.num_timesteps)
    path = ckpt_dir / f"{prefix}_{n}_steps.zip"
    if venv_norm is not None:
        NormalizationStats.from_vecnormalize(venv_norm).save(ckpt_dir / f"{prefix}_vecnormalize_{n}_steps.npz")
    with atomic_path(path) as tmp:
        model.save(tmp)  # the zip appears complete or not at all
    return path


class AtomicEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` whose ``evaluations.npz`` and ``best_model.zip`` are replaced atomically.

    SB3 writes both in place (``np.savez``, ``model.save``): a full disk or a kill mid-write leaves a
    truncated file that a ``--resume`` cannot read. Here SB3 writes the history under a temporary
    name in the same folder (``log_path`` redirected), renamed over ``evaluations.npz`` once
    complete, and the best model is saved by this class through :func:`mdep_env.safe_io.atomic_path`;
    a failed write leaves the previous file intact.
    """

    def __init__(self, eval_env, *args, log_path: str, best_model_save_path: str | None = None, **kwargs) -> None:
        super().__init__(eval_env, *args, log_path=log_path, best_model_save_path=None, **kwargs)
        self.run_dir = Path(log_path)
        self.log_path = str(self.run_dir / ".evaluations.tmp")  # np.savez adds .npz
        self._best_dir = Path(best_model_save_path) if best_model_save_path is not None else None

    def _on_step(self) -> bool:
        tmp = Path(self.log_path + ".npz")
        best_before = self.best_mean_reward
        try:
            go_on = super()._on_step()
            if tmp.exists():
                with open(tmp, "rb+") as fh:
                    os.fsync(fh.fileno())
                os.replace(tmp, self.run_dir / "evaluations.npz")
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        if self._best_dir is not None and self.best_mean_reward > best_before:
            self._best_dir.mkdir(parents=True, exist_ok=True)
            with atomic_path(self._best_dir / "best_model.zip") as best:
                self.model.save(best)
        return go_on


class CheckpointSaver(BaseCallback):
    """Save a checkpoint every ``every_steps`` env steps and every ``every_s`` seconds of wall time (either may be None)."""

    def __init__(self, ckpt_dir: Path, venv_norm, every_steps: int | None, every_s: float | None) -> None:
        super().__init__()
        self.ckpt_dir, self.venv_norm = Path(ckpt_dir), venv_norm
        self.every_steps = int(every_steps) if every_steps else None
        self.every_s = float(every_s) if every_s else None
        self._next_steps = None
        self._t_last = time.monotonic()
        self.saved: list[Path] = []

    def _on_training_start(self) -> None:
        self._t_last = time.monotonic()
        if self.every_steps:
            self._next_steps = (self.num_timesteps // self.every_steps + 1) * self.every_steps

    def _on_step(self) -> bool:
        due = self._next_steps is not None and self.num_timesteps >= self._next_steps
        due = due or (self.every_s is not None and time.monotonic() - self._t_last >= self.every_s)
        if due:
            self.saved.append(save_checkpoint(self.model, self.venv_norm, self.ckpt_dir))
            self._t_last = time.monotonic()
            if self.every_steps:
                self._next_steps = (self.num_timesteps // self.every_steps + 1) * self.every_steps
        return True


class SaveStatsOnBest(BaseCallback):
    """EvalCallback's ``callback_on_new_best``: the statistics that go with best_model.zip."""

    def __init__(self, venv_norm, path: Path) -> None:
        super().__init__()
        self.venv_norm, self.path = venv_norm, Path(path)

    def _on_step(self) -> bool:
        NormalizationStats.from_vecnormalize(self.venv_norm).save(self.path)
        return True


class SignalStop(BaseCallback):
    """Turn SIGINT/SIGTERM into a clean stop at the next env step (the caller then saves the run).

    The handlers are installed for the life of the training (main thread only: a trainable
    running in a worker thread, as Ray Tune's are, keeps its host's handlers) and the previous
    ones restored afterwards. A second signal while stopping raises KeyboardInterrupt, which
    :func:`agents.train.train` also turns into a save (the last update may then be cut short).
    """

    def __init__(self) -> None:
        super().__init__()
        self.received: int | None = None
        self.deferred = False
        self._previous: dict[int, Any] = {}

    def install(self) -> SignalStop:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def restore(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def defer(self) -> None:
        """From now on only record signals (while the run is being saved)."""
        self.deferred = True

    def _handle(self, signum, frame) -> None:
        if self.received is not None and not self.deferred:
            raise KeyboardInterrupt
        self.received = self.received or signum

    @property
    def signal_name(self) -> str | None:
        return signal.Signals(self.received).name if self.received is not None else None

    def _on_step(self) -> bool:
        return self.received is None


class WallClockLimit(BaseCallback):
    """Stop training (cleanly: the run folder is still written) after ``seconds`` of wall time."""

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds = float(seconds)
        self.t0 = time.monotonic()
        self.reached = False

    def _on_training_start(self) -> None:
        self.t0 = time.monotonic()

    def _on_step(self) -> bool:
        self.reached = time.monotonic() - self.t0 >= self.seconds
        return not self.reached


def _last_episode_mean(model) -> float | None:
    buf = getattr(model, "ep_info_buffer", None)
    if not buf:
        return None
    return float(np.mean([e["r"] for e in buf]))


class ProgressLines(BaseCallback):
    """One plain line every ``every_steps`` env steps or ``every_s`` seconds (for logs that are not a terminal)."""

    def __init__(self, total: int, every_steps: int | None, every_s: float | None, stream: TextIO | None = None) -> None:
        super().__init__()
        self.total = int(total)
        self.every_steps = int(every_steps) if every_steps else None
        self.every_s = float(every_s) if every_s else None
        self.stream = stream
        self._t0 = self._t_last = time.monotonic()
        self._steps0 = 0
        self._next_steps: int | None = None

    def _on_training_start(self) -> None:
        self._t0 = self._t_last = time.monotonic()
        self._steps0 = self.num_timesteps
        if self.every_steps:
            self._next_steps = self.num_timesteps + self.every_steps

    def line(self) -> str:
        dt = time.monotonic() - self._t0
        done = self.num_timesteps - self._steps0
        rate = done / dt if dt > 0 else 0.0
        left = max(0, self.total - self.num_timesteps)
        eta = f"{left / rate / 60:.1f} min" if rate > 0 else "?"
        ep = _last_episode_mean(self.model)
        ep_txt = f", episode return (last 100) {ep:.4g}" if ep is not None else ""
        pct = 100.0 * self.num_timesteps / self.total if self.total else 100.0
        return f"progress: {self.num_timesteps}/{self.total} steps ({pct:.1f} %), {rate:.0f} steps/s, eta {eta}{ep_txt}"

    def _on_step(self) -> bool:
        due = self._next_steps is not None and self.num_timesteps >= self._next_steps
        due = due or (self.every_s is not None and time.monotonic() - self._t_last >= self.every_s)
        if due:
            print(self.line(), file=self.stream or sys.stdout, flush=True)
            self._t_last = time.monotonic()
            if self.every_steps:
                self._next_steps = self.num_timesteps + self.every_steps
        return True


class ReportHook(BaseCallback):
    """Call ``hook(report)`` after every evaluation and every ``every_steps`` env steps; ``False`` stops training.

    ``report`` (a dict; see docs/training.md): ``timesteps``, ``total_timesteps``, ``wall_time_s``,
    ``steps_per_s``, ``episode_return_mean`` (training episodes, last 100, or None), ``eval_timesteps``,
    ``eval_return_mean`` and ``eval_return_std`` (the latest evaluation, or None),
    ``best_eval_return_mean``, ``evaluated`` (True when this report follows a new evaluation).
    """

    def __init__(self, hook: Callable[[dict[str, Any]], Any], total: int, eval_cb, every_steps: int | None) -> None:
        super().__init__()
        self.hook, self.total, self.eval_cb = hook, int(total), eval_cb
        self.every_steps = int(every_steps) if every_steps else None
        self._n_evals = 0
        self._next_steps: int | None = None
        self._t0 = time.monotonic()
        self._steps0 = 0
        self.stopped = False

    def _on_training_start(self) -> None:
        self._t0 = time.monotonic()
        self._steps0 = self.num_timesteps
        self._n_evals = len(self.eval_cb.evaluations_timesteps) if self.eval_cb is not None else 0
        if self.every_steps:
            self._next_steps = self.num_timesteps + self.every_steps

    def report(self, evaluated: bool) -> dict[str, Any]:
        dt = time.monotonic() - self._t0
        r: dict[str, Any] = {
            "timesteps": int(self.num_timesteps),
            "total_timesteps": self.total,
            "wall_time_s": dt,
            "steps_per_s": (self.num_timesteps - self._steps0) / dt if dt > 0 else None,
            "episode_return_mean": _last_episode_mean(self.model),
            "eval_timesteps": None,
            "eval_return_mean": None,
            "eval_return_std": None,
            "best_eval_return_mean": None,
            "evaluated": evaluated,
        }
        ev = self.eval_cb
        if ev is not None and ev.evaluations_timesteps:
            last = np.asarray(ev.evaluations_results[-1], dtype=float)
            r.update(
                eval_timesteps=int(ev.evaluations_timesteps[-1]),
                eval_return_mean=float(last.mean()),
                eval_return_std=float(last.std()),
                best_eval_return_mean=float(ev.best_mean_reward),
            )
        return r

    def _on_step(self) -> bool:
        evaluated = self.eval_cb is not None and len(self.eval_cb.evaluations_timesteps) > self._n_evals
        due = evaluated or (self._next_steps is not None and self.num_timesteps >= self._next_steps)
        if not due:
            return True
        if evaluated:
            self._n_evals = len(self.eval_cb.evaluations_timesteps)
        if self._next_steps is not None and self.num_timesteps >= self._next_steps:
            self._next_steps = self.num_timesteps + self.every_steps
        if self.hook(self.report(evaluated)) is False:
            self.stopped = True
            return False
        return True
