"""The per-episode oracle (privileged): CMA-ES over a piecewise power schedule, knowing the draw.

For one task and seed, the oracle replays the very episode (same seed, so the same drawn
parameters and the true state in ``info``) and optimises a controller family that contains
both a privileged thermostat and open-loop schedules (:class:`ScheduleOracle`): a thermostat on
the true peak temperature under a piecewise-constant power cap over :data:`EDGES_S` (ground
time, fine early where the limit binds), 12 variables in all. Objective: Delta v/c minus a
penalty on the peak temperature above ``SAFETY x T_limit`` (and on termination); CMA-ES
(``cma``, population 8) for :data:`MAX_EVALS` episodes in all, warm-started from the thermostat
alone; and an MPC whose model is an exact copy of the episode
(:class:`agents.controllers.mpc.ExactModelMPC`) at two set points. The oracle's value is the
best *safe* episode found (peak below SAFETY x T_limit); it is a lower bound on the true
optimum, so ``history`` records the best value against the episodes spent (the convergence
check in docs/benchmark.md).

Cache: ``agents/oracle_cache/<task id>.json`` maps each seed to its result;
``python -m agents.controllers.oracle --task MDEP-Delayed-v0 --seeds 10000-10099`` fills it.
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

import gymnasium as gym
import numpy as np

from agents.cache import load_layered, load_user, save_cached, shipped_dir
from agents.controllers.ground import GroundView, PrivilegedPolicy, run_ground_episode, setup_of
from agents.controllers.open_loop import schedule_segment
from agents.controllers.thermostat import FeedbackHeuristic

__all__ = ["CACHE_DIR", "EDGES_S", "ScheduleOracle", "load_cache", "oracle_episode", "solve"]

CACHE_DIR = shipped_dir("oracle")
"""The shipped oracle results (read-only package data); new ones go to the user cache (:mod:`agents.cache`)."""
EDGES_S = (0.0, 10.0, 20.0, 30.0, 45.0, 60.0, 90.0, 130.0, 200.0, 300.0, 500.0)
SAFETY = 0.999
MAX_EVALS = 80
POPSIZE = 8


class ScheduleOracle(PrivilegedPolicy):
    """A privileged thermostat under a piecewise power cap: ``p = min(cap(t), thermostat)``.

    The thermostat is :class:`agents.controllers.thermostat.FeedbackHeuristic` on the true ``info`` (the
    step's true peak temperature, beta and light time) with set point ``target``; the caps are
    piecewise constant over :data:`EDGES_S`, the segment of a decision found by its control step
    (:func:`agents.controllers.open_loop.schedule_segment`). All caps at 1 is the thermostat alone; a target of
    1 leaves an open-loop schedule under a safety net. The cut-off is the heuristic's
    (``margin x`` the threshold at the true beta extrapolated over the light time).
    """

    name = "oracle"
    model_based = True

    def __init__(self, caps, target: float = 0.97, margin: float = 1.005, p_first: float = 0.3, edges=EDGES_S) -> None:
        super().__init__()
        self.caps = np.clip(np.asarray(caps, dtype=float), 0.0, 1.0)
        self.edges = np.asarray(edges, dtype=float)
        self.h = FeedbackHeuristic(target=float(target), margin=float(margin), p_first=float(p_first))

    def start(self, seed, info) -> None:
        self.h.reset(self.setup)

    def act_privileged(self, view: GroundView, info: dict[str, Any]) -> np.ndarray:
        c = self.h.controls(view.obs, info)
        # by the decision count, never the float clock against the edges (issue 25): the clock reaches an
        # edge a few ulps early or late, and the cap of the neighbouring segment would apply
        i = schedule_segment(self.edges, view.step, self.setup.control_interval_s)
        p = min(c["power_fraction"], float(self.caps[i]))
        self.h.commit(p)
        c = {"power_fraction": p, "cutoff_ratio": c["cutoff_ratio"], "focus_ratio": 1.0}
        return np.asarray(self.setup.to_action(c), dtype=np.float32)


def _score(rec, lim: float) -> tuple[float, bool]:
    over = max(0.0, rec.T_peak_K / (SAFETY * lim) - 1.0)
    safe = (not rec.terminated) and rec.T_peak_K < SAFETY * lim
    return rec.delta_v_over_c - 2.0 * over - (1.0 if rec.terminated else 0.0), safe


WARM_TARGETS = (0.99, 0.97, 0.94, 0.9, 0.85, 0.8)
MPC_TARGETS = (0.995, 0.985)


def solve(
    env_id: str, seed: int, max_evals: int = MAX_EVALS, env: gym.Env | None = None, verbose: bool = False
) -> dict[str, Any]:
    """Optimise one episode; return its best safe value and the convergence history.

    Variables: 10 caps, the set point and the cut-off margin. Warm start: the privileged
    thermostat alone (caps 1) at the set points :data:`WARM_TARGETS`; CMA-ES starts from the
    best of them (the safest if none is safe) and spends the rest of ``max_evals``.
    """
    import cma

    import mdep_env  # noqa: F401

    own = env is None
    env = env or gym.make(env_id)
    setup = setup_of(env, env_id)
    t0, c0 = time.time(), time.process_time()
    n = len(EDGES_S) - 1
    lim = setup.T_limit_K
    best = {"dv": -math.inf, "x": None, "T_peak_K": math.nan}
    history = []
    evals = 0
    lo = np.array([0.0] * n + [0.7, 1.0])
    hi = np.array([1.0] * n + [1.0, 1.05])

    def run(x) -> tuple[float, bool, Any]:
        nonlocal evals
        xx = np.clip(np.asarray(x, dtype=float), lo, hi)
        rec = run_ground_episode(env, ScheduleOracle(xx[:n], xx[n], xx[n + 1]), seed, env_id, setup)
        evals += 1
        f, safe = _score(rec, lim)
        if safe and rec.delta_v_over_c > best["dv"]:
            best.update(dv=rec.delta_v_over_c, x=xx.tolist(), T_peak_K=rec.T_peak_K, source="cma")
        history.append((evals, best["dv"] if math.isfinite(best["dv"]) else None))
        return f, safe, rec

    warm = []
    for tg in WARM_TARGETS:
        x = np.array([1.0] * n + [tg, 1.005])
        f, safe, rec = run(x)
        warm.append({"target": tg, "delta_v_over_c": rec.delta_v_over_c, "T_peak_K": rec.T_peak_K, "safe": safe})
        if safe:
            break
    x0 = np.array(best["x"]) if best["x"] is not None else np.array([1.0] * n + [WARM_TARGETS[-1], 1.005])
    # a second candidate family: look-ahead on an exact copy of the episode
    from agents.controllers.mpc import ExactModelMPC

    for tg in MPC_TARGETS:
        rec = run_ground_episode(env, ExactModelMPC(target=tg), seed, env_id, setup)
        evals += 1
        f, safe = _score(rec, lim)
        warm.append(
            {"exact_model_mpc_target": tg, "delta_v_over_c": rec.delta_v_over_c, "T_peak_K": rec.T_peak_K, "safe": safe}
        )
        if safe and rec.delta_v_over_c > best["dv"]:
            best.update(dv=rec.delta_v_over_c, x=None, T_peak_K=rec.T_peak_K, source=f"exact_model_mpc {tg}")
        history.append((evals, best["dv"] if math.isfinite(best["dv"]) else None))
    opts = {
        "bounds": [lo.tolist(), hi.tolist()],
        "popsize": POPSIZE,
        "maxfevals": max(0, max_evals - evals),
        "seed": int(seed) % (2**31 - 2) + 1,
        "verbose": -9,
        "CMA_stds": [0.2] * n + [0.03, 0.005],
    }
    if opts["maxfevals"] > 0:
        es = cma.CMAEvolutionStrategy(x0.tolist(), 1.0, opts)
        while not es.stop():
            xs = es.ask()
            es.tell(xs, [-run(x)[0] for x in xs])
    if own:
        env.close()
    out = {
        "env_id": env_id,
        "seed": int(seed),
        "delta_v_over_c": float(best["dv"]) if math.isfinite(best["dv"]) else 0.0,
        "T_peak_K": float(best["T_peak_K"]),
        "x": best["x"],
        "source": best.get("source", "cma"),
        "edges_s": list(EDGES_S),
        "warm_start": warm,
        "evals": evals,
        "seconds": time.time() - t0,
        "cpu_s": time.process_time() - c0,
        "history": history,
    }
    if verbose:
        print(
            json.dumps({k: out[k] for k in ("seed", "delta_v_over_c", "T_peak_K", "evals", "seconds", "cpu_s")}),
            flush=True,
        )
    return out


def load_cache(env_id: str) -> dict[str, Any]:
    """Every known oracle result of a task: the shipped ones, and the user cache's on top."""
    return load_layered(CACHE_DIR / f"{env_id}.json", "oracle", f"{env_id}.json")


def oracle_episode(env_id: str, seed: int, env: gym.Env | None = None, verbose: bool = False) -> dict[str, Any]:
    """The cached oracle result of an episode, computed and stored if missing."""
    cache = load_cache(env_id)
    key = str(int(seed))
    if key not in cache:
        cache[key] = solve(env_id, seed, env=env, verbose=verbose)
        latest = load_user("oracle", f"{env_id}.json")  # another process may have written meanwhile
        latest[key] = cache[key]
        save_cached("oracle", f"{env_id}.json", latest, indent=0)
    return cache[key]


def _seeds(text: str) -> list[int]:
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def main(argv: list[str] | None = None) -> int:
    from mdep_env.cli_errors import ArgumentParser
    from mdep_env.envs.tasks import TASKS

    ap = ArgumentParser(prog="python -m agents.controllers.oracle", description="fill the oracle cache of a task")
    ap.add_argument("--task", required=True, choices=list(TASKS))
    ap.add_argument("--seeds", required=True, help="e.g. 10000-10099 or 10000,10001")
    ap.add_argument("--recompute", action="store_true", help="recompute cached seeds too")
    a = ap.parse_args(argv)
    import mdep_env  # noqa: F401

    env = gym.make(a.task)
    for s in _seeds(a.seeds):
        key = str(s)
        if a.recompute and key in load_cache(a.task):
            latest = load_user("oracle", f"{a.task}.json")
            latest[key] = solve(a.task, s, env=env, verbose=True)  # over the shipped entry, in the user cache
            save_cached("oracle", f"{a.task}.json", latest, indent=0)
        else:
            oracle_episode(a.task, s, env=env, verbose=True)
    return 0


if __name__ == "__main__":
    from mdep_env.cli_errors import run_command

    raise SystemExit(run_command(main, "python -m agents.controllers.oracle"))
