"""A training run folder: its lock, what counts as a previous run in it, and histories that resumes append to.

Layout (written by :func:`agents.train.train`)::

    model.zip  vecnormalize.npz  best_model.zip  best_vecnormalize.npz  config.yaml  meta.json
    progress.csv  evaluations.npz  monitor/vec.monitor.csv  checkpoints/  tb/  learning_curve.png
    replay_buffer.npz  (SAC)
    .lock      (while a training runs: its pid)
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import shutil
import socket
from pathlib import Path

import numpy as np

from agents.artifacts import UnsafeFileError, write_checksums
from mdep_env.safe_io import (
    UnsafeInputError,
    atomic_path,
    load_npz,
    read_json,
    write_json_atomic,
)

__all__ = [
    "LOCK_FILE",
    "RUN_ARTIFACTS",
    "RunFolderError",
    "RunLock",
    "CHECKPOINT_NAME",
    "checkpoint_stats",
    "checkpoint_steps",
    "clear_previous_run",
    "plot_learning_curve",
    "previous_run",
    "read_evaluations",
    "remove_new_artifacts",
    "ship",
    "write_json_atomic",
]

LOCK_FILE = ".lock"
# what a run writes; --force removes exactly these (nothing else of the folder)
RUN_ARTIFACTS = (
    "model.zip",
    "vecnormalize.npz",
    "best_model.zip",
    "best_vecnormalize.npz",
    "config.yaml",
    "meta.json",
    "progress.csv",
    "evaluations.npz",
    "learning_curve.png",
    "replay_buffer.npz",
    "monitor",
    "checkpoints",
    "tb",
)


class RunFolderError(RuntimeError):
    """The run folder is in use, or holds a run that would be overwritten."""


class RunLock:
    """An exclusive lock on a run folder: ``<run>/.lock`` holding the owner's pid and host.

    The lock file is held with ``flock`` for the life of the training. It is never unlinked: a
    process that opened it must lock the same inode as every other contender, else a newcomer
    locking a fresh ``.lock`` and a contender locking the unlinked one would both hold it. A lock
    whose owner died (killed, crashed, machine rebooted) is free (the kernel drops ``flock`` with
    its holder) and is taken over; a live owner makes :meth:`acquire` fail with a message naming
    its pid. After release the file stays with the last owner's pid and ``released``.
    """

    def __init__(self, run_dir: str | Path) -> None:
        self.path = Path(run_dir) / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> RunLock:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError as exc:
            raise RunFolderError(
                f"run folder {self.path.parent}: cannot create its lock ({exc.strerror or type(exc).__name__})"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.read(fd, 200).decode(errors="replace").strip() or "unknown pid"
            os.close(fd)
            raise RunFolderError(
                f"run folder {self.path.parent} is in use by another training ({owner}; lock file {self.path}); "
                "use another --out, or wait for it to finish"
            ) from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
        except OSError:
            pass  # the pid is a courtesy for the message above; the flock is the lock
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            os.pwrite(fd, b"released\n", os.fstat(fd).st_size)
        except OSError:
            pass
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def previous_run(run_dir: Path) -> str | None:
    """How the folder's previous run ended ('finished', 'interrupted', ...) or None if it holds none."""
    meta = run_dir / "meta.json"
    if meta.exists():
        try:
            data = read_json(meta)
            return str(data.get("status", "finished")) if isinstance(data, dict) else "unreadable"
        except (UnsafeInputError, OSError):
            return "unreadable"
    if any((run_dir / f).exists() for f in ("model.zip", "evaluations.npz", "progress.csv", "checkpoints", "monitor")):
        return "unfinished"
    return None


def remove_new_artifacts(run_dir: Path, existed: set[str]) -> None:
    """Remove the files of :data:`RUN_ARTIFACTS` that were not in ``existed`` (a setup that failed leaves no run)."""
    for name in RUN_ARTIFACTS:
        p = run_dir / name
        if name in existed:
            continue
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


def clear_previous_run(run_dir: Path) -> None:
    """Remove the files of :data:`RUN_ARTIFACTS` (for ``--force``); other files of the folder stay."""
    for name in RUN_ARTIFACTS:
        p = run_dir / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()


MAX_EVALUATIONS_BYTES = 100_000_000
"""Largest evaluations.npz read, bytes (a float per evaluation episode)."""


def read_evaluations(path: Path) -> dict[str, np.ndarray] | None:
    """EvalCallback's evaluations.npz (timesteps, results, ep_lengths[, successes]) or None if absent.

    Raises
    ------
    RunFolderError
        One line, for a file that is truncated, corrupt, too large or lacks the arrays.
    """
    if not path.exists():
        return None
    try:
        ev = load_npz(path, MAX_EVALUATIONS_BYTES, MAX_EVALUATIONS_BYTES)
    except UnsafeInputError as exc:
        raise RunFolderError(f"{exc}; move it aside to resume without the evaluation history") from None
    missing = [k for k in ("timesteps", "results", "ep_lengths") if k not in ev]
    if missing:
        raise RunFolderError(f"{path}: no {', '.join(missing)} array; not an EvalCallback history")
    return ev


_HISTORIES = ("progress.csv", "evaluations.npz", "monitor/vec.monitor.csv")


def copy_history(src_run: Path, dest_run: Path) -> list[str]:
    """Seed a resumed run's new folder with the source run's histories (monitor, progress, evaluations).

    Each file is copied atomically; if any copy fails, the ones already made are removed again,
    so a failed seeding leaves the folder as it was.
    """
    copied: list[str] = []
    try:
        for name in _HISTORIES:
            src, dest = src_run / name, dest_run / name
            if src.exists() and not dest.exists():
                dest.parent.mkdir(parents=True, exist_ok=True)
                with atomic_path(dest) as tmp:
                    shutil.copy2(src, tmp)
                copied.append(name)
    except BaseException:
        for name in copied:
            (dest_run / name).unlink(missing_ok=True)
        raise
    return copied


def monitor_t_start(path: Path) -> float | None:
    """The t_start (s since the epoch) in a monitor CSV's JSON header line, or None."""
    if not path.exists():
        return None
    with open(path) as fh:
        first = fh.readline()
    if not first.startswith("#"):
        return None
    try:
        return float(json.loads(first[1:])["t_start"])
    except (json.JSONDecodeError, KeyError, TypeError, ValueError):
        return None


def make_vec_monitor(venv, filename: Path, append: bool):
    """SB3's VecMonitor writing ``filename``; with ``append``, an existing file is continued.

    A continued file keeps its header's t_start, so the ``t`` column (s since t_start) stays
    monotonic across the resume and ``stable_baselines3.common.monitor.load_results`` orders it.
    """
    import warnings

    from stable_baselines3.common.monitor import ResultsWriter
    from stable_baselines3.common.vec_env import VecMonitor

    with warnings.catch_warnings():
        # make_vec_env's per-env Monitor is there without a file; VecMonitor's episode stats replace its
        warnings.filterwarnings("ignore", message="The environment is already wrapped with a `Monitor`")
        mon = VecMonitor(venv, filename=None)
    if not filename.name.endswith("monitor.csv"):
        filename = filename.with_name(filename.name + ".monitor.csv")  # ResultsWriter's naming
    t0 = monitor_t_start(filename) if append else None
    if t0 is not None:
        mon.t_start = t0
    env_id = getattr(getattr(venv, "spec", None), "id", None)
    mon.results_writer = ResultsWriter(
        str(filename), header={"t_start": mon.t_start, "env_id": str(env_id)}, override_existing=t0 is None
    )
    return mon


def progress_csv_format(path: Path, append: bool):
    """SB3's CSV log output (progress.csv); with ``append``, the rows of an existing file are kept."""
    from stable_baselines3.common.logger import CSVOutputFormat

    if not (append and path.exists() and path.stat().st_size > 0):
        return CSVOutputFormat(str(path))
    fmt = CSVOutputFormat.__new__(CSVOutputFormat)
    # CSVOutputFormat rewrites the file when new keys appear: start it from the existing header
    fmt.file = open(path, "r+")  # noqa: SIM115 - closed by the logger
    header = fmt.file.readline().rstrip("\n")
    fmt.keys = header.split(",") if header else []
    fmt.separator, fmt.quotechar = ",", '"'
    fmt.file.seek(0, os.SEEK_END)
    return fmt


CHECKPOINT_NAME = re.compile(r"(.*)_(\d+)_steps\.zip$")
"""A step checkpoint's file name (SB3's ``CheckpointCallback``: ``rl_model_<n>_steps.zip``)."""


def checkpoint_steps(ckpt: Path) -> int | None:
    """The env steps a checkpoint holds where its name or its run's meta.json says so, without loading it:
    ``rl_model_<n>_steps.zip``, or a run's ``model.zip`` with the timesteps its meta.json recorded."""
    m = CHECKPOINT_NAME.search(ckpt.name)
    if m:
        return int(m.group(2))
    meta = run_of_checkpoint(ckpt) / "meta.json"
    if ckpt.name != "model.zip" or not meta.exists():
        return None
    try:
        data = read_json(meta)
    except (UnsafeInputError, OSError):
        return None
    t = data.get("timesteps") if isinstance(data, dict) else None
    return t if isinstance(t, int) and not isinstance(t, bool) else None


def checkpoint_stats(ckpt: Path) -> Path:
    """The normalisation statistics saved with a model zip (``rl_model_<n>_steps.zip``, ``model.zip``...)."""
    m = CHECKPOINT_NAME.search(ckpt.name)
    if m:
        npz = ckpt.with_name(f"{m.group(1)}_vecnormalize_{m.group(2)}_steps.npz")
    elif ckpt.name == "best_model.zip":
        npz = ckpt.with_name("best_vecnormalize.npz")
    else:
        npz = ckpt.with_name("vecnormalize.npz")
    if npz.exists():
        return npz
    pkl = npz.with_suffix(".pkl")
    if pkl.exists():
        raise UnsafeFileError(
            f"{pkl} is a pickle (loading it can run code) and is not read; if you trust it, convert it once: "
            f"python -m agents.artifacts convert {pkl} {npz}"
        )
    raise FileNotFoundError(f"--resume {ckpt}: its normalisation statistics {npz} do not exist")


def latest_model(run_dir: Path) -> Path:
    """model.zip, or (after a hard kill before the first save) the newest checkpoint."""
    if (run_dir / "model.zip").exists():
        return run_dir / "model.zip"
    ckpts = sorted((run_dir / "checkpoints").glob("rl_model_*_steps.zip"), key=lambda p: p.stat().st_mtime)
    return ckpts[-1] if ckpts else run_dir / "model.zip"


def run_of_checkpoint(ckpt: Path) -> Path:
    return ckpt.parent.parent if ckpt.parent.name == "checkpoints" else ckpt.parent


def plot_learning_curve(run_dir: Path, title: str = "") -> Path | None:
    """learning_curve.png: training episode returns (monitor) and the EvalCallback means."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs, ys = [], []
    files = sorted((run_dir / "monitor").glob("*.monitor.csv"))
    for f in files:
        rows = np.genfromtxt(f, delimiter=",", skip_header=2, ndmin=2)
        if rows.size == 0:
            continue
        # r, l, t; one file of all envs (VecMonitor): the cumulated lengths are the env steps
        xs.append(np.cumsum(rows[:, 1]) * len(files))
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
    ev = read_evaluations(run_dir / "evaluations.npz")
    if ev is not None:
        r = ev["results"]
        ax.errorbar(
            ev["timesteps"],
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
    try:
        with atomic_path(out) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        plt.close(fig)
    return out


def _copy_atomic(src: Path, dest: Path) -> None:
    with atomic_path(dest) as tmp:
        shutil.copyfile(src, tmp)


def ship(run_dir: str | Path, dest: str | Path, model: str = "model.zip") -> Path:
    """Copy a run's model, statistics, config, meta and learning curve to ``dest`` and write SHA256SUMS."""
    run_dir, dest = Path(run_dir), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    _copy_atomic(run_dir / model, dest / "model.zip")
    stats = "best_vecnormalize.npz" if model == "best_model.zip" else "vecnormalize.npz"
    names = ["model.zip"]
    if (run_dir / stats).exists():
        _copy_atomic(run_dir / stats, dest / "vecnormalize.npz")
        names.append("vecnormalize.npz")
    elif (dest / "vecnormalize.npz").exists():
        (dest / "vecnormalize.npz").unlink()  # a policy shipped before must leave none of its files behind
    for f in ("config.yaml", "meta.json", "learning_curve.png", "evaluations.npz"):
        if (run_dir / f).exists():
            _copy_atomic(run_dir / f, dest / f)
            names.append(f)
        elif (dest / f).exists():
            (dest / f).unlink()
    write_checksums(dest, names)
    return dest
