"""The files of a run or policy folder, read and written without running code from them.

* Normalisation statistics (SB3's ``VecNormalize``: ``obs_rms``, ``ret_rms``, clip, gamma,
  epsilon) are an ``.npz`` of plain arrays (:class:`NormalizationStats`), loaded with
  ``allow_pickle=False``: loading rebuilds a ``VecNormalize`` and sets its statistics. SB3's own
  ``vecnormalize.pkl`` is a pickle; it is never opened by the loaders (a folder that only has one
  is refused with the conversion command).
* SB3 model zips (``model.zip``, ``best_model.zip``, checkpoints) hold cloudpickled objects
  (policy class, spaces, schedules) next to the weights. SB3's ``PPO.load`` (``SAC.load``,
  ``RecurrentPPO.load``) unpickles them, so
  **a model zip can execute code when loaded and must come from a trusted source**.
  :func:`load_model` instead hands SB3 a rebuilt replacement for every pickled entry
  (``custom_objects``, which SB3 uses without unpickling) and SB3 loads the weights with
  ``torch.load(weights_only=True)``; an entry it cannot rebuild is refused. This narrows the
  exposure to torch's restricted weights unpickler; it does not make a hostile zip harmless
  to other tools (``PPO.load``, rl-zoo3), so keep trusting only zips you know.
* SAC's replay buffer (SB3 pickles it) is an ``.npz`` of plain arrays
  (:func:`save_replay_buffer`), so that a resumed SAC run continues from the same transitions.
* A shipped policy folder carries ``SHA256SUMS`` (``sha256sum`` format) over its files;
  :func:`verify_checksums` refuses a folder whose files do not match before anything is loaded.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mdep_env.safe_io import (
    MAX_MEMBER_BYTES,
    UnsafeInputError,
    atomic_path,
    check_zip,
    load_npz,
    open_bounded,
    read_text,
    read_zip_member,
    write_text_atomic,
)

__all__ = [
    "CHECKSUM_FILE",
    "ChecksumError",
    "NormalizationStats",
    "UnsafeFileError",
    "load_model",
    "load_ppo",
    "load_replay_buffer",
    "save_replay_buffer",
    "verify_checksums",
    "write_checksums",
]

CHECKSUM_FILE = "SHA256SUMS"
STATS_FORMAT = 1
MAX_MODEL_BYTES = 500_000_000
"""Largest model zip, checkpoint or replay buffer read, bytes (the shipped models are below 1 MB)."""
MAX_STATS_BYTES = 10_000_000
"""Largest normalisation statistics file read, bytes (a few kB for the project's observations)."""
MAX_CHECKSUMS_BYTES = 100_000
"""Largest SHA256SUMS read, bytes (a line per file)."""
MAX_DATA_BYTES = 50_000_000
"""Largest ``data`` member (SB3's JSON of a model's settings) read, bytes."""


class UnsafeFileError(ValueError):
    """A file that could only be read by running code from it (a pickle), or that asks for such an object."""


class ChecksumError(ValueError):
    """A policy folder whose files do not match its SHA256SUMS."""


@dataclass
class NormalizationStats:
    """VecNormalize's state without its env: running mean/variance of observations and returns.

    ``obs_mean``/``obs_var`` are per observation component (the observation's units, squared for the
    variance); ``ret_mean``/``ret_var`` are of the discounted return (reward units); counts are the
    number of samples folded in (SB3 starts them at epsilon = 1e-4).
    """

    obs_mean: np.ndarray
    obs_var: np.ndarray
    obs_count: float
    ret_mean: np.ndarray
    ret_var: np.ndarray
    ret_count: float
    clip_obs: float
    clip_reward: float
    gamma: float
    epsilon: float
    norm_obs: bool
    norm_reward: bool

    @classmethod
    def from_vecnormalize(cls, vn) -> NormalizationStats:
        if isinstance(vn.obs_rms, dict):
            raise ValueError("dict observation spaces are not supported (one RunningMeanStd per key)")
        return cls(
            obs_mean=np.array(vn.obs_rms.mean, dtype=np.float64),
            obs_var=np.array(vn.obs_rms.var, dtype=np.float64),
            obs_count=float(vn.obs_rms.count),
            ret_mean=np.array(vn.ret_rms.mean, dtype=np.float64),
            ret_var=np.array(vn.ret_rms.var, dtype=np.float64),
            ret_count=float(vn.ret_rms.count),
            clip_obs=float(vn.clip_obs),
            clip_reward=float(vn.clip_reward),
            gamma=float(vn.gamma),
            epsilon=float(vn.epsilon),
            norm_obs=bool(vn.norm_obs),
            norm_reward=bool(vn.norm_reward),
        )

    def save(self, path: str | Path) -> Path:
        """Write an ``.npz`` of plain arrays (atomically: a crash leaves the old file or the new one)."""
        path = Path(path)
        with atomic_path(path) as tmp:
            self._savez(tmp)
        return path

    def _savez(self, tmp: Path) -> None:
        np.savez(
            tmp,
            format=np.int64(STATS_FORMAT),
            obs_mean=self.obs_mean,
            obs_var=self.obs_var,
            obs_count=np.float64(self.obs_count),
            ret_mean=self.ret_mean,
            ret_var=self.ret_var,
            ret_count=np.float64(self.ret_count),
            clip_obs=np.float64(self.clip_obs),
            clip_reward=np.float64(self.clip_reward),
            gamma=np.float64(self.gamma),
            epsilon=np.float64(self.epsilon),
            norm_obs=np.bool_(self.norm_obs),
            norm_reward=np.bool_(self.norm_reward),
        )

    @classmethod
    def load(cls, path: str | Path) -> NormalizationStats:
        """Read an ``.npz`` written by :meth:`save` (bounded, no pickles), its arrays checked finite and of one shape."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"normalisation statistics {path} do not exist")
        try:
            f = load_npz(path, MAX_STATS_BYTES, MAX_STATS_BYTES)
            if int(f["format"]) != STATS_FORMAT:
                raise ValueError(f"statistics format {int(f['format'])}; this version reads {STATS_FORMAT}")
            _check_stats(f)
        except (ValueError, KeyError, TypeError) as exc:
            reason = str(exc).removeprefix(f"{path}: ")
            raise UnsafeFileError(f"{path}: not a normalisation statistics file ({reason})") from None
        return cls(
            obs_mean=f["obs_mean"],
            obs_var=f["obs_var"],
            obs_count=float(f["obs_count"]),
            ret_mean=f["ret_mean"],
            ret_var=f["ret_var"],
            ret_count=float(f["ret_count"]),
            clip_obs=float(f["clip_obs"]),
            clip_reward=float(f["clip_reward"]),
            gamma=float(f["gamma"]),
            epsilon=float(f["epsilon"]),
            norm_obs=bool(f["norm_obs"]),
            norm_reward=bool(f["norm_reward"]),
        )

    def apply_to(self, vn) -> None:
        """Set a (freshly built) VecNormalize's statistics and settings to these."""
        if vn.obs_rms.mean.shape != self.obs_mean.shape:
            raise ValueError(
                f"normalisation statistics are for observations of shape {self.obs_mean.shape}, "
                f"the env's are {vn.obs_rms.mean.shape}"
            )
        vn.obs_rms.mean, vn.obs_rms.var, vn.obs_rms.count = self.obs_mean.copy(), self.obs_var.copy(), self.obs_count
        vn.ret_rms.mean, vn.ret_rms.var, vn.ret_rms.count = self.ret_mean.copy(), self.ret_var.copy(), self.ret_count
        vn.clip_obs, vn.clip_reward = self.clip_obs, self.clip_reward
        vn.gamma, vn.epsilon = self.gamma, self.epsilon
        vn.norm_obs, vn.norm_reward = self.norm_obs, self.norm_reward

    def wrap(self, venv, training: bool = True):
        """A VecNormalize around ``venv`` carrying these statistics."""
        from stable_baselines3.common.vec_env import VecNormalize

        vn = VecNormalize(
            venv,
            training=training,
            norm_obs=self.norm_obs,
            norm_reward=self.norm_reward,
            clip_obs=self.clip_obs,
            clip_reward=self.clip_reward,
            gamma=self.gamma,
            epsilon=self.epsilon,
        )
        self.apply_to(vn)
        return vn

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        """VecNormalize.normalize_obs: clip((obs - mean) / sqrt(var + epsilon), +-clip_obs), as float32."""
        if not self.norm_obs:
            return obs
        z = np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon), -self.clip_obs, self.clip_obs)
        return z.astype(np.float32)


def _check_stats(f: dict[str, np.ndarray]) -> None:
    """Refuse statistics a policy could not use: mismatched shapes, non-finite values or negative variances."""
    for key in ("obs_mean", "obs_var", "ret_mean", "ret_var"):
        if not np.issubdtype(f[key].dtype, np.floating) or not np.all(np.isfinite(f[key])):
            raise ValueError(f"{key} must be finite floats")
    if f["obs_mean"].ndim < 1 or f["obs_mean"].shape != f["obs_var"].shape:
        raise ValueError(f"obs_mean {f['obs_mean'].shape} and obs_var {f['obs_var'].shape} must have one shape")
    if np.any(f["obs_var"] < 0) or np.any(f["ret_var"] < 0):
        raise ValueError("variances must be >= 0")
    for key in ("obs_count", "ret_count", "clip_obs", "clip_reward", "gamma", "epsilon"):
        v = float(f[key])
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{key} = {v} must be finite and > 0")


def convert_vecnormalize_pickle(pkl: str | Path, npz: str | Path) -> Path:
    """Convert SB3's ``vecnormalize.pkl`` to the ``.npz`` format. UNPICKLES ``pkl``: run it on trusted files only."""
    import pickle

    with open(pkl, "rb") as fh:
        vn = pickle.load(fh)  # noqa: S301 - explicit, one-off conversion of a trusted file
    return NormalizationStats.from_vecnormalize(vn).save(npz)


# ---------------------------------------------------------------- checksums


def _sha256(path: Path, root: Path | None = None) -> str:
    """SHA-256 of a regular file inside ``root`` of at most :data:`MAX_MODEL_BYTES` (a FIFO or /dev/zero is refused)."""
    h = hashlib.sha256()
    with open_bounded(path, MAX_MODEL_BYTES, root) as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_checksums(folder: str | Path, names: list[str] | None = None) -> Path:
    """Write ``folder/SHA256SUMS`` over ``names`` (default: every file of the folder but itself)."""
    folder = Path(folder)
    if names is None:
        names = sorted(p.name for p in folder.iterdir() if p.is_file() and p.name != CHECKSUM_FILE)
    lines = [f"{_sha256(folder / n, folder)}  {n}\n" for n in names]
    return write_text_atomic(folder / CHECKSUM_FILE, "".join(lines))


def verify_checksums(folder: str | Path, required: tuple[str, ...] = ()) -> list[str]:
    """Check every file listed in ``folder/SHA256SUMS``; return the names checked.

    Raises
    ------
    ChecksumError
        If SHA256SUMS is missing, a listed file is missing or differs, or a ``required`` file is not listed.
    """
    folder = Path(folder)
    sums = folder / CHECKSUM_FILE
    if not sums.exists():
        raise ChecksumError(f"{folder}: no {CHECKSUM_FILE}; a shipped policy must carry the checksums of its files")
    listed: dict[str, str] = {}
    try:
        text = read_text(sums, MAX_CHECKSUMS_BYTES, folder)
    except UnsafeInputError as exc:
        raise ChecksumError(str(exc)) from None
    for i, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        digest, _, name = line.partition("  ")
        name = name.strip().lstrip("*")
        if len(digest) != 64 or not name or "/" in name or name.startswith("."):
            raise ChecksumError(f"{sums}:{i}: not a '<sha256>  <file name>' line")
        listed[name] = digest.lower()
    for name in required:
        if name not in listed:
            raise ChecksumError(f"{sums}: {name} is not listed; refusing to load it unchecked")
    for name, digest in listed.items():
        p = folder / name
        if not p.exists():
            raise ChecksumError(f"{folder}: {name} is listed in {CHECKSUM_FILE} but missing")
        try:
            actual = _sha256(p, folder)
        except UnsafeInputError as exc:
            raise ChecksumError(str(exc)) from None
        if actual != digest:
            raise ChecksumError(
                f"{p}: SHA-256 {actual[:16]}... does not match {CHECKSUM_FILE} ({digest[:16]}...); "
                "the file was changed or corrupted: refusing to load it"
            )
    return sorted(listed)


# ---------------------------------------------------------------- SB3 model zips

# data entries that SB3 cloudpickles and that are rebuilt as None: the rollout state (reset), the
# episode buffers (restart), and what the algorithm's _setup_model rebuilds from plain fields
# (lr_schedule from learning_rate; the replay buffer class from the observation space, as SB3's
# default; action noise, which a config cannot set)
_RESET_TO_NONE = (
    "_last_obs",
    "_last_episode_starts",
    "_last_original_obs",
    "ep_info_buffer",
    "ep_success_buffer",
    "rollout_buffer_class",
    "replay_buffer_class",
    "action_noise",
    "lr_schedule",
)


def _zip_data(path: Path) -> dict[str, Any]:
    """The ``data`` member of an SB3 zip, after every member's size is checked (:func:`mdep_env.safe_io.check_zip`)."""
    try:
        members = check_zip(path, MAX_MODEL_BYTES, MAX_MEMBER_BYTES)
        if "data" not in members:
            raise UnsafeInputError(f"no 'data' member (members: {', '.join(sorted(members)) or 'none'})")
        with zipfile.ZipFile(path) as z:
            data = json.loads(read_zip_member(z, "data", MAX_DATA_BYTES).decode())
    except (UnsafeInputError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise UnsafeFileError(f"{path}: not a readable SB3 model zip ({' '.join(str(exc).split())})") from None
    if not isinstance(data, dict):
        raise UnsafeFileError(f"{path}: not an SB3 model zip (its data is a {type(data).__name__})")
    return data


def _shape(entry: dict[str, Any]) -> tuple[int, ...]:
    v = entry["_shape"]
    return tuple(int(n) for n in (json.loads(v) if isinstance(v, str) else v))


def _box_from_json(entry: dict[str, Any], what: str, path: Path):
    """A Box space from the plain (non-pickled) fields SB3 writes beside the pickle."""
    import gymnasium as gym

    if entry.get(":type:") != "<class 'gymnasium.spaces.box.Box'>":
        raise UnsafeFileError(f"{path}: {what} is a {entry.get(':type:')}; only Box spaces are rebuilt without unpickling")
    shape = _shape(entry)

    def arr(key: str) -> np.ndarray:
        text = entry[key]
        if "..." in text:
            raise UnsafeFileError(f"{path}: {what}.{key} is abbreviated; cannot rebuild the space")
        values = [float(t) for t in text.replace("[", " ").replace("]", " ").split()]
        return np.array(values, dtype=np.dtype(entry["dtype"])).reshape(shape)

    return gym.spaces.Box(arr("low"), arr("high"), shape, np.dtype(entry["dtype"]))


def load_model(
    path: str | Path,
    algo: str = "ppo",
    env=None,
    hp: dict[str, Any] | None = None,
    device: str = "cpu",
    **kwargs,
):
    """Load an SB3 model zip of ``algo`` (``ppo``, ``sac``, ``recurrent_ppo``) without unpickling its entries.

    Every ``:serialized:`` entry of the zip's ``data`` is replaced (SB3's ``custom_objects``):
    the policy class from ``hp["policy"]`` (``MlpPolicy``, ``MlpLstmPolicy``...), the spaces from
    ``env`` (or, without an env, rebuilt from the plain fields SB3 writes beside the pickle; Box
    spaces only), the policy kwargs, schedules (``learning_rate``, ``clip_range``,
    ``clip_range_vf``) and SAC's ``train_freq`` from ``hp`` (the run's config), and the rollout
    state, episode buffers, action noise and buffer classes reset (SB3's ``_setup_model`` rebuilds
    them). Weights and optimiser states are read by SB3 with ``torch.load(weights_only=True)``.
    An entry not in this list is refused.

    Warning
    -------
    An SB3 model zip is a pickle container: SB3's own ``PPO.load``, ``SAC.load``,
    ``RecurrentPPO.load`` (and rl-zoo3) execute code from it. Load only model zips and
    checkpoints from a trusted source.

    Parameters
    ----------
    path
        The ``.zip``.
    algo
        The algorithm that wrote it (a run's ``meta.json["algo"]``).
    env
        The VecEnv to continue training on (None: inference only).
    hp
        The run's rl-zoo3 hyper-parameters (``policy``, ``policy_kwargs``, ``learning_rate``,
        ``clip_range``, ``train_freq``...) as parsed by :func:`agents.train_config.algo_kwargs`
        with ``policy`` added.
    """
    from agents.algorithms import algorithm

    spec = algorithm(algo)
    cls = spec.cls()
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"model {path} does not exist")
    hp = dict(hp or {})
    data = _zip_data(path)
    policy = hp.get("policy", spec.policies[0])
    if policy not in cls.policy_aliases:
        raise ValueError(f"policy {policy!r} is not one of {sorted(cls.policy_aliases)} ({spec.name})")
    custom: dict[str, Any] = {}
    for key, value in data.items():
        if not (isinstance(value, dict) and ":serialized:" in value):
            continue
        if key in _RESET_TO_NONE:
            custom[key] = None
        elif key == "policy_class":
            custom[key] = cls.policy_aliases[policy]
        elif key in ("observation_space", "action_space"):
            custom[key] = getattr(env, key) if env is not None else _box_from_json(value, key, path)
        elif key == "policy_kwargs":
            custom[key] = dict(hp.get("policy_kwargs") or {})
            if spec.off_policy:
                # OffPolicyAlgorithm.__init__ adds use_sde to the policy kwargs it saves
                custom[key]["use_sde"] = bool(data.get("use_sde", False))
        elif key in spec.schedules or (spec.off_policy and key == "train_freq"):
            custom[key] = hp.get(key, spec.default(key))
        else:
            raise UnsafeFileError(f"{path}: the model holds a pickled {key!r} that cannot be rebuilt without unpickling it")
    if env is not None:
        for key in ("observation_space", "action_space"):
            saved = data.get(key) or {}
            if "_shape" in saved and _shape(saved) != getattr(env, key).shape:
                raise ValueError(f"{path}: the model's {key} has shape {_shape(saved)}, the env's {getattr(env, key).shape}")
    return cls.load(str(path), env=env, device=device, custom_objects=custom, **kwargs)


def load_ppo(path: str | Path, env=None, hp: dict[str, Any] | None = None, device: str = "cpu", **kwargs):
    """:func:`load_model` of a PPO zip."""
    return load_model(path, "ppo", env=env, hp=hp, device=device, **kwargs)


# ---------------------------------------------------------------- replay buffers

REPLAY_FORMAT = 1
_REPLAY_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def _rows(key: str, n: int, size: int, optimize_memory_usage: bool) -> int:
    """Rows of ``key`` that hold data when ``n`` are filled: with optimize_memory_usage the next
    observation of the last transition sits in the following row of ``observations``."""
    return min(n + 1, size) if optimize_memory_usage and key == "observations" else n


def save_replay_buffer(buffer, path: str | Path) -> Path:
    """An off-policy algorithm's ``ReplayBuffer`` as an ``.npz`` of plain arrays (SB3's own format is a pickle).

    Only the filled part is written (``buffer_size`` rows once full), with the write position and
    whether it wrapped; atomically, as :meth:`NormalizationStats.save`.
    """
    from stable_baselines3.common.buffers import ReplayBuffer

    if type(buffer) is not ReplayBuffer:
        raise ValueError(f"{type(buffer).__name__}: only SB3's plain ReplayBuffer is saved without pickling")
    path = Path(path)
    n = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {
        k: getattr(buffer, k)[: _rows(k, n, buffer.buffer_size, buffer.optimize_memory_usage)]
        for k in _REPLAY_ARRAYS
        if getattr(buffer, k, None) is not None
    }
    with atomic_path(path) as tmp:
        np.savez(
            tmp,
            format=np.int64(REPLAY_FORMAT),
            pos=np.int64(buffer.pos),
            full=np.bool_(buffer.full),
            buffer_size=np.int64(buffer.buffer_size),
            optimize_memory_usage=np.bool_(buffer.optimize_memory_usage),
            **arrays,
        )
    return path


def load_replay_buffer(buffer, path: str | Path) -> int:
    """Fill a freshly built ``ReplayBuffer`` from :func:`save_replay_buffer`'s file; return the transitions read.

    ``allow_pickle=False``; the shapes must be those of ``buffer`` (same spaces, envs, size).
    """
    path = Path(path)
    try:
        f = load_npz(path, MAX_MODEL_BYTES, MAX_MODEL_BYTES)
        if int(f["format"]) != REPLAY_FORMAT:
            raise ValueError(f"replay buffer format {int(f['format'])}; this version reads {REPLAY_FORMAT}")
    except (ValueError, KeyError) as exc:
        raise ValueError(f"{path}: not a replay buffer file ({str(exc).removeprefix(f'{path}: ')})") from None
    if int(f["buffer_size"]) != buffer.buffer_size or bool(f["optimize_memory_usage"]) != buffer.optimize_memory_usage:
        raise ValueError(
            f"{path}: a buffer of {int(f['buffer_size'])} rows (optimize_memory_usage "
            f"{bool(f['optimize_memory_usage'])}); the model's has {buffer.buffer_size} "
            f"({buffer.optimize_memory_usage}): keep buffer_size when resuming"
        )
    n = buffer.buffer_size if bool(f["full"]) else int(f["pos"])
    for k in _REPLAY_ARRAYS:
        target = getattr(buffer, k, None)
        if target is None:
            continue
        rows = _rows(k, n, buffer.buffer_size, buffer.optimize_memory_usage)
        if k not in f or f[k].shape != (rows, *target.shape[1:]):
            expected = (rows, *target.shape[1:])
            raise ValueError(f"{path}: {k} has shape {f[k].shape if k in f else None}; expected {expected}")
        target[:rows] = f[k]
    buffer.pos, buffer.full = int(f["pos"]), bool(f["full"])
    return n * buffer.n_envs


def main(argv: list[str] | None = None) -> int:
    """``python -m agents.artifacts convert PKL NPZ`` | ``checksums FOLDER`` | ``verify FOLDER``."""
    import sys

    from mdep_env.cli_errors import ArgumentParser

    ap = ArgumentParser(prog="python -m agents.artifacts", description="run and policy folder files")
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("convert", help="vecnormalize.pkl -> .npz (UNPICKLES the file: trusted files only)")
    c.add_argument("pkl")
    c.add_argument("npz")
    s = sub.add_parser("checksums", help="write FOLDER/SHA256SUMS over its files")
    s.add_argument("folder")
    v = sub.add_parser("verify", help="check FOLDER/SHA256SUMS")
    v.add_argument("folder")
    a = ap.parse_args(argv)
    try:
        if a.cmd == "convert":
            print(convert_vecnormalize_pickle(a.pkl, a.npz))
        elif a.cmd == "checksums":
            print(write_checksums(a.folder))
        else:
            print(f"{a.folder}: {', '.join(verify_checksums(a.folder))} match {CHECKSUM_FILE}")
    except (ChecksumError, ValueError, OSError) as exc:
        print(f"agents.artifacts: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    from mdep_env.cli_errors import run_command

    raise SystemExit(run_command(main, "python -m agents.artifacts"))
