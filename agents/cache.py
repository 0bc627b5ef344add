"""Where generated data lives: a user cache folder, layered over the shipped read-only copies.

Results the project computes on demand (oracle episodes, tuned controllers, the cached baselines)
are written to ``platformdirs.user_cache_dir("mdep-env")/<kind>/<name>`` (``XDG_CACHE_HOME`` moves
it), never next to the source: a checkout stays clean (``git status``) and a read-only install
works. The copies shipped with the package (``agents/oracle_cache/``, ``configs/...``) are only
read; an entry computed by the user is read from the cache on top of them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mdep_env.config_dir import config_dir
from mdep_env.safe_io import UnsafeInputError, read_json, write_json_atomic

__all__ = [
    "BASELINES_PATH",
    "cache_path",
    "load_baselines",
    "load_layered",
    "save_baselines",
    "save_cached",
    "user_cache_dir",
]

BASELINES_PATH = config_dir() / "ppo" / "baselines.json"
"""The shipped cached baselines (MDEP-v0's best constant and open loop; read only)."""

MAX_CACHE_BYTES = 50_000_000
"""Largest cache file read, bytes."""


def user_cache_dir() -> Path:
    import platformdirs

    return Path(platformdirs.user_cache_dir("mdep-env"))


def cache_path(kind: str, name: str) -> Path:
    """The user-cache file of a generated result (``kind``: ``oracle``, ``tuning``, ``baselines``)."""
    return user_cache_dir() / kind / name


def _read(path: Path) -> dict[str, Any]:
    if not path.exists():
        return {}
    try:
        data = read_json(path, MAX_CACHE_BYTES)
    except UnsafeInputError as exc:
        raise UnsafeInputError(f"{exc} (a cache file: delete it to recompute)") from None
    if not isinstance(data, dict):
        raise UnsafeInputError(f"{path}: a cache file must hold a JSON object (delete it to recompute)")
    return data


def load_layered(shipped: Path | None, kind: str, name: str) -> dict[str, Any]:
    """The shipped copy's entries (if any), with the user cache's entries of the same file on top."""
    data = _read(shipped) if shipped is not None else {}
    return {**data, **_read(cache_path(kind, name))}


def load_user(kind: str, name: str) -> dict[str, Any]:
    """Only what the user computed (the user-cache file), without the shipped entries."""
    return _read(cache_path(kind, name))


def save_cached(kind: str, name: str, data: dict[str, Any], indent: int | None = 1) -> Path:
    """Write a generated result to the user cache (atomically)."""
    p = cache_path(kind, name)
    p.parent.mkdir(parents=True, exist_ok=True)
    return write_json_atomic(p, data, indent=indent)


def load_baselines(path: Path | str = BASELINES_PATH) -> dict[str, Any]:
    """The cached baselines: the shipped ``path``, and the user cache's entries on top."""
    return load_layered(Path(path), "baselines", "baselines.json")


def save_baselines(data: dict[str, Any]) -> Path:
    """Write recomputed baselines to the user cache (the shipped file stays as it is)."""
    return save_cached("baselines", "baselines.json", data)
