"""Per-task tuning of the classical controllers on tuning seeds (never the held-out ones).

Objective of every search: the mean over the tuning episodes of the *safe* Delta v/c
(Delta v/c of an episode whose peak stayed below the limit, 0 otherwise), so a setting that
overheats any launch pays for it. Tuning seeds are ``0 .. n-1`` (held-out evaluation starts at
10,000). The shipped results are ``agents/tuning_cache/<task id>.json``; ``python -m agents.controllers.tuning``
regenerates them into the user cache (:mod:`agents.cache`), which is read on top of the shipped copies.

This package's ``__init__`` is the library the controllers tune with (seeds, objective, grid search,
the store of results); the command line is :mod:`agents.controllers.tuning.__main__`, which imports
the controllers it tunes. Kept apart, the import runs one way: ``__main__`` -> ``constant``,
``thermostat`` -> this library, never back.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any

import gymnasium as gym
import numpy as np

from agents.cache import load_layered, load_user, save_cached, shipped_dir
from agents.controllers.ground import GroundPolicy, run_ground_episode, setup_of

__all__ = ["TUNED_DIR", "load_tuned", "safe_delta_v", "save_tuned", "tuning_seeds"]

TUNED_DIR = shipped_dir("tuning")
"""The shipped tuned controllers (read only); a retuning writes to the user cache (:mod:`agents.cache`)."""


def tuning_seeds(env_id: str, n: int = 8) -> list[int]:
    """Seeds the tuning uses: 0 .. n-1 on a randomised task, [0] on a deterministic one."""
    from mdep_env.envs.tasks import task

    return list(range(n)) if task(env_id).randomized else [0]


def safe_delta_v(env: gym.Env, make: Callable[[], GroundPolicy], seeds: Iterable[int], env_id: str) -> float:
    """Mean safe Delta v/c of a controller over seeds (0 for an episode past the limit)."""
    setup = setup_of(env, env_id)
    vals = []
    for s in seeds:
        r = run_ground_episode(env, make(), s, env_id, setup)
        vals.append(0.0 if r.violation else r.delta_v_over_c)
    return float(np.mean(vals))


def grid_search(
    env_id: str, make: Callable[..., GroundPolicy], grid: list[dict[str, Any]], seeds: list[int], verbose: bool = False
) -> dict[str, Any]:
    """The grid point with the highest mean safe Delta v/c."""
    import mdep_env  # noqa: F401

    env = gym.make(env_id)
    t0 = time.time()
    rows = []
    for g in grid:
        v = safe_delta_v(env, lambda g=g: make(**g), seeds, env_id)
        rows.append({**g, "safe_delta_v_mean": v})
        if verbose:
            print(env_id, rows[-1], flush=True)
    env.close()
    best = max(rows, key=lambda r: r["safe_delta_v_mean"])
    return {"best": best, "grid": rows, "seeds": seeds, "search_s": time.time() - t0}


def load_tuned(env_id: str) -> dict[str, Any]:
    """The tuned controllers of a task: the shipped ones, and the user cache's on top."""
    return load_layered(TUNED_DIR / f"{env_id}.json", "tuning", f"{env_id}.json")


def save_tuned(env_id: str, key: str, value: dict[str, Any]) -> None:
    data = load_user("tuning", f"{env_id}.json")
    data[key] = value
    save_cached("tuning", f"{env_id}.json", data)
