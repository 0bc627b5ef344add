"""Constant protocols (model-free): one power fraction and one cut-off for the whole launch.

:func:`tune` finds, on the tuning seeds, the pair with the highest mean safe Delta v/c: for
each cut-off of a grid it bisects the highest power whose every tuning launch stays below
0.999 T_limit (the peak grows with the power at a fixed cut-off), then keeps the best pair.
"""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np

from agents.controllers.ground import GroundPolicy, GroundView, run_ground_episode, setup_of
from agents.controllers.tuning import load_tuned, save_tuned, tuning_seeds

__all__ = ["Constant", "tune"]


class Constant(GroundPolicy):
    """Constant power fraction and cut-off ratio, optimal focus."""

    name = "best_constant"

    def __init__(self, power_fraction: float, cutoff_ratio: float) -> None:
        super().__init__()
        self.power_fraction = float(power_fraction)
        self.cutoff_ratio = float(cutoff_ratio)

    def controls(self, view: GroundView) -> dict[str, float]:
        return {"power_fraction": self.power_fraction, "cutoff_ratio": self.cutoff_ratio}


def tune(env_id: str, cutoffs=None, tol: float = 4e-3, safety: float = 0.999, verbose: bool = False) -> dict[str, Any]:
    """Best safe constant pair on the tuning seeds (about 10 bisection steps per cut-off)."""
    import mdep_env  # noqa: F401

    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    seeds = tuning_seeds(env_id)
    cutoffs = [0.52, 0.54, 0.56, 0.58, 0.6, 0.65, 0.7, 0.8, 1.0] if cutoffs is None else list(cutoffs)
    t0 = time.time()

    def safe(p: float, c: float) -> tuple[bool, float]:
        dv = []
        for s in seeds:
            r = run_ground_episode(env, Constant(p, c), s, env_id, setup)
            if r.terminated or r.T_peak_K >= safety * r.T_limit_K:
                return False, 0.0
            dv.append(r.delta_v_over_c)
        return True, float(np.mean(dv))

    rows = []
    for c in cutoffs:
        ok, v = safe(1.0, c)
        best = (1.0, v) if ok else None
        lo, hi = 0.0, 1.0
        while best is None or (best[0] < 1.0 and hi - lo > tol):
            if hi - lo <= tol:
                break
            mid = 0.5 * (lo + hi)
            ok, v = safe(mid, c)
            if ok:
                lo, best = mid, (mid, v)
            else:
                hi = mid
        if best is not None:
            rows.append({"power_fraction": round(best[0], 6), "cutoff_ratio": c, "safe_delta_v_mean": best[1]})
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
