"""Constant protocols (model-free): one power fraction and one cut-off for the whole launch.

:func:`search` is the one search of a constant pair: for each cut-off of a grid it bisects the highest
power whose every launch on the given seeds stays below ``safety x T_limit`` (and is not terminated; the
peak grows with the power at a fixed cut-off, so bisection applies). :func:`tune` runs it on a task's
tuning seeds and keeps the pair with the highest mean safe Delta v/c; the nominal baseline of
:mod:`agents.baselines` (``search_best_constant``) runs it on MDEP-v0's one launch.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from agents.controllers.ground import EpisodeRecord, GroundPolicy, GroundView, run_ground_episode, setup_of
from agents.controllers.tuning import load_tuned, save_tuned, tuning_seeds

__all__ = ["TUNE_CUTOFFS", "Constant", "highest_safe_power", "search", "tune"]

TUNE_CUTOFFS = (0.52, 0.54, 0.56, 0.58, 0.6, 0.65, 0.7, 0.8, 1.0)
"""The cut-off grid of :func:`tune` (x w_L)."""


class Constant(GroundPolicy):
    """Constant power fraction and cut-off ratio, optimal focus.

    Also ``agents.baselines.ConstantProtocol`` (its old name, kept one release): it runs on the one
    runner (:func:`agents.controllers.ground.run_episode`) like every controller.
    """

    name = "best_constant"

    def __init__(self, power_fraction: float, cutoff_ratio: float, name: str | None = None) -> None:
        super().__init__()
        self.power_fraction = float(power_fraction)
        self.cutoff_ratio = float(cutoff_ratio)
        if name:
            self.name = name

    def controls(self, view: GroundView) -> dict[str, float]:
        return {"power_fraction": self.power_fraction, "cutoff_ratio": self.cutoff_ratio}


def highest_safe_power(safe: Callable[[float], tuple[bool, Any]], tol: float) -> tuple[float, Any] | None:
    """Bisect the highest power fraction in (0, 1] that ``safe`` accepts, to ``tol``: (power, what ``safe``
    returned for it), or None when no power tried was safe. Full power is tried first."""
    ok, found = safe(1.0)
    if ok:
        return 1.0, found
    lo, hi, best = 0.0, 1.0, None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        ok, found = safe(mid)
        if ok:
            lo, best = mid, (mid, found)
        else:
            hi = mid
    return best


def search(
    env: gym.Env, env_id: str, seeds: Sequence[int], cutoffs: Iterable[float], tol: float, safety: float,
) -> Iterator[tuple[float, float, list[EpisodeRecord]]]:
    """(cut-off, highest safe power, its episode records) for each cut-off with a safe power, as each is found.

    A power is safe when no launch on ``seeds`` is terminated or peaks at ``safety x T_limit`` or above
    (the seeds after the first unsafe one are not run).
    """
    setup = setup_of(env, env_id)

    def safe(p: float, c: float) -> tuple[bool, list[EpisodeRecord]]:
        records = []
        for s in seeds:
            r = run_ground_episode(env, Constant(p, c), s, env_id, setup)
            if r.terminated or (r.T_limit_K is not None and not r.T_peak_K < safety * r.T_limit_K):
                return False, records
            records.append(r)
        return True, records

    for c in cutoffs:
        best = highest_safe_power(lambda p, c=c: safe(p, c), tol)
        if best is not None:
            yield c, best[0], best[1]


def tune(env_id: str, cutoffs=None, tol: float = 4e-3, safety: float = 0.999, verbose: bool = False) -> dict[str, Any]:
    """Best safe constant pair on the tuning seeds (about 10 bisection steps per cut-off)."""
    import mdep_env  # noqa: F401

    env = gym.make(env_id)
    seeds = tuning_seeds(env_id)
    t0 = time.time()
    rows = []
    for c, p, records in search(env, env_id, seeds, TUNE_CUTOFFS if cutoffs is None else cutoffs, tol, safety):
        rows.append({"power_fraction": round(p, 6), "cutoff_ratio": c,
                     "safe_delta_v_mean": float(np.mean([r.delta_v_over_c for r in records]))})
        if verbose:
            print(env_id, rows[-1], flush=True)
    env.close()
    top = max(rows, key=lambda r: r["safe_delta_v_mean"])
    out = {"best": top, "grid": rows, "seeds": seeds, "safety": safety, "search_s": time.time() - t0}
    save_tuned(env_id, "best_constant", out)
    return out


def tuned(env_id: str) -> Constant:
    """The tuned constant protocol of a task (tuned now if the cache has none)."""
    d = load_tuned(env_id).get("best_constant") or tune(env_id)
    return Constant(d["best"]["power_fraction"], d["best"]["cutoff_ratio"])
