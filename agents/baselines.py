"""Reference launch controllers, all with the env-side :class:`agents.controllers.ground.Policy` interface.

1. :class:`SeedProtocol` - the seed's protocol: full power, cut-off w_L/2, optimal focus.
2. :class:`ConstantProtocol` - constant power fraction and cut-off; :func:`search_best_constant`
   finds the pair with the highest Delta v/c whose peak temperature stays below the limit
   over the whole nominal launch (cached in ``configs/ppo/baselines.json``).
3. :class:`FeedbackHeuristic` - a thermostat on the laser power that accounts for the light-time
   latency, and a cut-off tracking 0.5 / sqrt(D(beta)) with a margin. It reads the physical
   values in ``info`` (T_peak_step_K, T_limit_K, beta, light_time_s, t_s), the true present
   state of the sail (as the env's reward does), not the observation.
4. :class:`OpenLoopSchedule` - a piecewise-constant power schedule in time (10 segments) and a
   cut-off schedule in time (a margin times the threshold on the nominal beta(t)), optimised
   offline on the nominal scenario by :func:`optimise_open_loop` (cached like 2).

:class:`FeedbackHeuristic` lives in :mod:`agents.controllers.thermostat` beside the ground-view
thermostats, :class:`OpenLoopSchedule` and :func:`optimise_open_loop` in
:mod:`agents.controllers.open_loop`; they stay importable here. Also :class:`HandSchedule`, the hand-made
schedule of docs/env.md (0.7 for t < 30 s, then 1.0;
cut-off 1.01 x threshold), and :func:`make_baseline` / :data:`BASELINES` by name.
"""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np

from agents.cache import BASELINES_PATH as CACHE_PATH
from agents.cache import load_baselines as load_cache
from agents.cache import save_baselines
from agents.controllers.ground import Policy, cutoff_threshold, run_episode
from agents.controllers.open_loop import (
    OPEN_LOOP_EDGES,
    OpenLoopSchedule,
    control_step,
    edge_steps,
    open_loop,
    optimise_open_loop,
    schedule_segment,
)
from agents.controllers.thermostat import FeedbackHeuristic

__all__ = [
    "BASELINES",
    "CACHE_PATH",
    "OPEN_LOOP_EDGES",
    "ConstantProtocol",
    "FeedbackHeuristic",
    "HandSchedule",
    "OpenLoopSchedule",
    "SeedProtocol",
    "control_step",
    "edge_steps",
    "load_cache",
    "make_baseline",
    "open_loop",
    "optimise_open_loop",
    "schedule_segment",
    "search_best_constant",
]

# the "feedback" baseline's temperature set point (x T_limit): 0.985 (the class default, which the
# shipped PPO residual policy is built on) let one of 60 randomised launches pass the limit by 2 K
FEEDBACK_TARGET = 0.975

class SeedProtocol(Policy):
    """The seed's protocol: full power, cut-off w_L / 2, optimal focus (destroys the MDEP-v0 sail in 20 s)."""

    name = "seed"

    def controls(self, obs, info):
        return {"power_fraction": 1.0, "cutoff_ratio": 0.5, "focus_ratio": 1.0}


class ConstantProtocol(Policy):
    """Constant power fraction and cut-off ratio, optimal focus."""

    name = "constant"

    def __init__(self, power_fraction: float, cutoff_ratio: float, name: str | None = None) -> None:
        super().__init__()
        self.power_fraction = float(power_fraction)
        self.cutoff_ratio = float(cutoff_ratio)
        if name:
            self.name = name

    def controls(self, obs, info):
        return {"power_fraction": self.power_fraction, "cutoff_ratio": self.cutoff_ratio, "focus_ratio": 1.0}


class HandSchedule(Policy):
    """docs/env.md's hand schedule: power 0.7 for t < 30 s then 1.0; cut-off 1.01 x 0.5/sqrt(D(beta))."""

    name = "hand"

    def controls(self, obs, info):
        t = self.time_of(obs, info)
        return {
            "power_fraction": 0.7 if t < 30.0 else 1.0,
            "cutoff_ratio": 1.01 * cutoff_threshold(self.beta_of(obs, info)),
            "focus_ratio": 1.0,
        }


# ---------------------------------------------------------------- searches


def search_best_constant(
    env_id: str = "MDEP-v0", cutoffs=None, tol: float = 2e-3, safety: float = 0.999, verbose: bool = False
) -> dict[str, Any]:
    """Best safe constant protocol: for each cut-off, bisect the highest power fraction whose peak
    temperature stays below ``safety x T_limit`` over the whole launch (and is not terminated);
    return the pair with the highest Delta v/c.

    The peak temperature grows with the power at a fixed cut-off, so bisection applies. A
    cut-off below the threshold at the final beta kills the sail late in the launch whatever the
    power; such cut-offs give low powers and lose. ~20 cut-offs x 9 bisections, ~10 s.
    """
    import mdep_env  # noqa: F401  (registers the ids)

    env = gym.make(env_id)
    cutoffs = np.round(np.arange(0.52, 0.701, 0.01), 4) if cutoffs is None else cutoffs
    rows = []
    t0 = time.time()
    for c in cutoffs:
        lo, hi = 0.0, 1.0
        best = None

        def safe(p, c=c):
            r = run_episode(env, ConstantProtocol(p, c), 0)
            ok = (not r.terminated) and (r.T_limit_K is None or r.T_peak_K < safety * r.T_limit_K)
            return ok, r

        ok, r = safe(1.0)
        if ok:
            best = (1.0, r)
        else:
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                ok, r = safe(mid)
                if ok:
                    lo, best = mid, (mid, r)
                else:
                    hi = mid
        if best is not None:
            rows.append(
                {
                    "power_fraction": round(best[0], 6),
                    "cutoff_ratio": float(c),
                    "delta_v_over_c": best[1].delta_v_over_c,
                    "T_peak_K": best[1].T_peak_K,
                }
            )
            if verbose:
                print(rows[-1])
    env.close()
    top = max(rows, key=lambda r: r["delta_v_over_c"])
    return {**top, "env_id": env_id, "safety": safety, "grid": rows, "search_s": time.time() - t0}


# ---------------------------------------------------------------- cache and names


def best_constant(recompute: bool = False) -> ConstantProtocol:
    cache = load_cache()
    if recompute or "best_constant" not in cache:
        cache["best_constant"] = search_best_constant()
        save_baselines(cache)
    bc = cache["best_constant"]
    return ConstantProtocol(bc["power_fraction"], bc["cutoff_ratio"], name="best_constant")


BASELINES = {
    "seed": SeedProtocol,
    "best_constant": best_constant,
    "feedback": lambda: FeedbackHeuristic(target=FEEDBACK_TARGET),
    "open_loop": open_loop,
    "hand": HandSchedule,
}
"""Baseline names for :mod:`agents.evaluate` (each a zero-argument factory)."""


def make_baseline(name: str) -> Policy:
    if name not in BASELINES:
        raise KeyError(f"unknown baseline {name!r}; known: {', '.join(BASELINES)}")
    pol = BASELINES[name]()
    pol.name = name
    return pol


def main(argv: list[str] | None = None) -> int:
    """``python -m agents.baselines [--only best_constant|open_loop]``: recompute the cached baselines."""
    from mdep_env.cli_errors import ArgumentParser

    ap = ArgumentParser(prog="python -m agents.baselines", description="recompute the cached best constant and open loop")
    ap.add_argument("--only", choices=["best_constant", "open_loop"], default=None)
    a = ap.parse_args(argv)
    if a.only in (None, "best_constant"):
        print(best_constant(recompute=True).__dict__)
    if a.only in (None, "open_loop"):
        print(open_loop(recompute=True).to_dict()["power"])
    return 0


if __name__ == "__main__":
    from mdep_env.cli_errors import run_command

    raise SystemExit(run_command(main, "python -m agents.baselines"))
