"""The open-loop schedule optimised on the nominal parameters (model-free at run time: it reads only the clock).

:class:`OpenLoopSchedule` is a piecewise-constant power in time and a cut-off on the nominal beta(t);
:func:`optimise_open_loop` fits one on the nominal launch; :class:`NominalOpenLoop` drives it by the
ground clock alone. Only MDEP-v0 has one so far: :func:`open_loop` (10 power segments and a cut-off
margin over the threshold on the nominal beta(t), optimised on the nominal launch, cached in
``configs/ppo/baselines.json``). The new tasks have none yet: their nominal launch is not the
episode's (the absorptance is drawn over a decade), see docs/benchmark.md.
"""

from __future__ import annotations

import math
import time
from typing import Any

import gymnasium as gym
import numpy as np

from agents.cache import load_baselines, save_baselines
from agents.controllers.ground import GroundPolicy, GroundView, Policy, cutoff_threshold, run_episode
from agents.controllers.thermostat import FeedbackHeuristic

__all__ = [
    "OPEN_LOOP_EDGES",
    "NominalOpenLoop",
    "OpenLoopSchedule",
    "control_step",
    "edge_steps",
    "open_loop",
    "optimise_open_loop",
    "schedule_segment",
]

# segment edges of the open-loop schedule (s): fine early, where the thermal limit binds
OPEN_LOOP_EDGES = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 75.0, 500.0)




def edge_steps(edges_s, dt_s: float) -> np.ndarray:
    """Schedule edges (s) as control steps: step ``k`` (the interval from ``k dt``) is in segment ``i``
    when ``edge_steps[i] <= k < edge_steps[i + 1]``. An edge on the control grid (to 1e-9 relative)
    is that step; one between grid points starts at the first step that begins after it."""
    e = np.asarray(edges_s, dtype=float) / float(dt_s)
    near = np.rint(e)
    on_grid = np.abs(e - near) <= 1e-9 * np.maximum(1.0, np.abs(e))
    return np.where(on_grid, near, np.ceil(e)).astype(np.int64)


def schedule_segment(edges_s, step: int, dt_s: float) -> int:
    """The segment of a piecewise-constant schedule (edges in s) in force during control step ``step``.

    By the integer step, never by a float clock compared with the edges: the ground clock
    reaches an edge a few ulps early or late depending on the solver's step ends, and
    ``searchsorted(edges, t)`` then picks the neighbouring segment (issue 25).
    """
    i = int(np.searchsorted(edge_steps(edges_s, dt_s), int(step), side="right")) - 1
    return min(max(i, 0), len(edges_s) - 2)


def control_step(t_s: float, dt_s: float) -> int:
    """The control step that starts at ground time ``t_s`` (a multiple of ``dt_s`` up to rounding)."""
    return int(round(float(t_s) / float(dt_s)))


class OpenLoopSchedule(Policy):
    """Piecewise-constant power in time and a cut-off schedule in time (no feedback).

    ``power`` holds one value per segment of ``edges`` (s). The cut-off at time t is
    ``margin x 0.5 / sqrt(D(beta_nom(t + lead)))`` with ``beta_nom`` the tabulated nominal
    trajectory ``(t_table, beta_table)`` of the schedule itself: a fixed function of time.
    """

    name = "open_loop"

    def __init__(
        self,
        power,
        edges=OPEN_LOOP_EDGES,
        margin: float = 1.01,
        t_table=None,
        beta_table=None,
        lead_s: float = 0.0,
        name: str | None = None,
    ) -> None:
        super().__init__()
        self.power = [float(x) for x in power]
        self.edges = [float(x) for x in edges]
        if len(self.edges) != len(self.power) + 1:
            raise ValueError("OpenLoopSchedule: len(edges) must be len(power) + 1")
        self.margin = float(margin)
        self.t_table = list(t_table) if t_table is not None else [0.0, 500.0]
        self.beta_table = list(beta_table) if beta_table is not None else [0.0, 0.0]
        self.lead_s = float(lead_s)
        if name:
            self.name = name

    def power_at_step(self, step: int, dt_s: float) -> float:
        """The power fraction of control step ``step`` (of ``dt_s`` seconds)."""
        return self.power[schedule_segment(self.edges, step, dt_s)]

    def cutoff_at(self, t: float) -> float:
        # continuous in t (an interpolated beta): a clock a few ulps off moves it by as little
        b = float(np.interp(t + self.lead_s, self.t_table, self.beta_table))
        return self.margin * cutoff_threshold(b)

    def controls(self, obs, info):
        t = self.time_of(obs, info)
        dt = float(self.setup.control_interval_s)
        power = self.power_at_step(control_step(t, dt), dt)
        return {"power_fraction": power, "cutoff_ratio": self.cutoff_at(t), "focus_ratio": 1.0}

    def to_dict(self) -> dict[str, Any]:
        return {
            "power": self.power,
            "edges": self.edges,
            "margin": self.margin,
            "lead_s": self.lead_s,
            "t_table": self.t_table,
            "beta_table": self.beta_table,
        }


def _schedule_from(x, edges, t_table, beta_table, n_power):
    p = np.clip(x[:n_power], 0.0, 1.0)
    m = float(np.clip(x[n_power], 1.0, 1.1))
    return OpenLoopSchedule(p, edges, m, t_table, beta_table)


def optimise_open_loop(
    env_id: str = "MDEP-v0",
    edges=OPEN_LOOP_EDGES,
    safety: float = 0.999,
    penalty: float = 5.0,
    maxfev: int = 400,
    tol: float = 2e-3,
    verbose: bool = False,
) -> dict[str, Any]:
    """Optimise the open-loop schedule on the nominal scenario.

    Variables: the power of each segment (10) and the cut-off margin. Objective: maximise
    Delta v/c - penalty x max(0, T_peak / (safety T_limit) - 1) - [terminated]. The cut-off
    follows the threshold on the nominal beta(t) of the best schedule so far (re-tabulated
    between the stages, fixed during each evaluation); the result is the best schedule seen safe
    (peak below ``safety`` x the limit), with the table it was seen safe with. Start: the feedback heuristic's realised
    power averaged over the segments. Method: coordinate ascent (bisect each segment's highest
    safe power, in time order, two sweeps, for cut-off margins 1.004, 1.007, 1.01), then a bounded
    scipy Powell polish; ~1000 episodes (~1 min).
    """
    from scipy.optimize import minimize

    import mdep_env  # noqa: F401  (registers the ids)

    env = gym.make(env_id)
    t0 = time.time()
    fb = run_episode(env, FeedbackHeuristic(p_first=0.7), 0)
    n = len(edges) - 1
    dt = float(env.unwrapped.options["control_interval_s"])
    p_fb = np.asarray(fb.power_fraction[1:])  # the power in force during each control step
    seg = np.array([schedule_segment(edges, k, dt) for k in range(p_fb.size)])
    x0 = [float(p_fb[seg == i].mean()) if (seg == i).any() else 1.0 for i in range(n)]
    x0.append(1.005)
    tab = {"t": list(fb.t_s), "b": list(fb.beta)}
    best = {"f": math.inf, "x": None, "rec": None}
    # the schedule shipped: the best one seen safe, with the cut-off table it was seen safe with
    # (the penalised best can pass the limit by a little, and re-tabulating beta(t) moves the cut-off)
    safest = {"dv": -math.inf, "x": None, "tab": None}

    def f(x):
        pol = _schedule_from(x, edges, tab["t"], tab["b"], n)
        r = run_episode(env, pol, 0)
        lim = r.T_limit_K or math.inf
        val = -r.delta_v_over_c + penalty * max(0.0, r.T_peak_K / (safety * lim) - 1.0) + (1.0 if r.terminated else 0.0)
        if val < best["f"]:
            best.update(f=val, x=np.array(x), rec=r)
        if not r.terminated and r.T_peak_K < safety * lim and r.delta_v_over_c > safest["dv"]:
            safest.update(dv=r.delta_v_over_c, x=np.array(x), tab=dict(tab))
        return val

    def safe_val(x):
        pol = _schedule_from(x, edges, tab["t"], tab["b"], n)
        r = run_episode(env, pol, 0)
        ok = (not r.terminated) and (r.T_limit_K is None or r.T_peak_K < safety * r.T_limit_K)
        f(x)  # book-keeping of the best point
        return ok, r.delta_v_over_c

    # 1) coordinate ascent: Delta v grows and safety shrinks with each segment's power, so bisect
    #    each segment's highest safe power in time order (two sweeps), for a few cut-off margins
    x = np.array(x0)
    for margin in (1.004, 1.007, 1.01):
        x = np.array(safest["x"]) if safest["x"] is not None else np.array(x0)
        x[n] = margin
        # the segment means of a thermostat's power need not be safe: scale them down until they are
        for scale in (1.0, 0.95, 0.9, 0.8, 0.7, 0.5):
            y = x.copy()
            y[:n] *= scale
            if safe_val(y)[0]:
                x = y
                break
        else:
            continue
        for _ in range(2):
            for i in range(n):
                lo, hi = x[i], 1.0
                y = x.copy()
                y[i] = hi
                if safe_val(y)[0]:
                    x = y
                    continue
                while hi - lo > tol:
                    y = x.copy()
                    y[i] = 0.5 * (lo + hi)
                    if safe_val(y)[0]:
                        lo = y[i]
                    else:
                        hi = y[i]
                x[i] = lo
        tab = {"t": list(best["rec"].t_s), "b": list(best["rec"].beta)}
        best["f"] = f(best["x"])  # re-score on the re-tabulated nominal beta(t)
    # 2) polish: bounded Powell from the best point (the best point seen is kept)
    bounds = [(0.0, 1.0)] * n + [(1.0, 1.1)]
    minimize(f, best["x"], method="Powell", bounds=bounds, options={"maxfev": maxfev, "xtol": 1e-3, "ftol": 1e-7})
    tab = {"t": list(best["rec"].t_s), "b": list(best["rec"].beta)}
    best["f"] = f(best["x"])
    if safest["x"] is None:
        raise RuntimeError("optimise_open_loop: no safe schedule was found")
    pol = _schedule_from(safest["x"], edges, safest["tab"]["t"], safest["tab"]["b"], n)
    r = run_episode(env, pol, 0)
    env.close()
    out = {
        **pol.to_dict(),
        "env_id": env_id,
        "delta_v_over_c": r.delta_v_over_c,
        "T_peak_K": r.T_peak_K,
        "terminated": r.terminated,
        "safety": safety,
        "search_s": time.time() - t0,
        "start_feedback_delta_v_over_c": fb.delta_v_over_c,
    }
    if verbose:
        print(out)
    return out


def open_loop(recompute: bool = False) -> OpenLoopSchedule:
    """The MDEP-v0 schedule of the baselines cache (optimised now, minutes, when the cache has none)."""
    cache = load_baselines()
    if recompute or "open_loop" not in cache:
        cache["open_loop"] = optimise_open_loop()
        save_baselines(cache)
    ol = cache["open_loop"]
    return OpenLoopSchedule(
        ol["power"], ol["edges"], ol["margin"], ol["t_table"], ol["beta_table"], ol.get("lead_s", 0.0), name="open_loop"
    )




class NominalOpenLoop(GroundPolicy):
    """:class:`OpenLoopSchedule` driven by the ground clock alone."""

    name = "open_loop"

    def __init__(self) -> None:
        super().__init__()
        self.schedule = open_loop()

    def controls(self, view: GroundView) -> dict[str, float]:
        power = self.schedule.power_at_step(view.step, self.setup.control_interval_s)  # by step: see schedule_segment
        return {"power_fraction": power, "cutoff_ratio": self.schedule.cutoff_at(view.t_s)}
