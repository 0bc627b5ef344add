"""Reference launch controllers, all with the :class:`agents.common.Policy` interface.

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

Also :class:`HandSchedule`, the hand-made schedule of docs/env.md (0.7 for t < 30 s, then 1.0;
cut-off 1.01 x threshold), and :func:`make_baseline` / :data:`BASELINES` by name.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.cache import load_layered, save_cached
from agents.common import OBS_BETA, OBS_ELAPSED, Policy, cutoff_threshold, run_episode
from mdep_env.config_dir import config_dir

__all__ = [
    "BASELINES",
    "CACHE_PATH",
    "ConstantProtocol",
    "FeedbackHeuristic",
    "HandSchedule",
    "OpenLoopSchedule",
    "SeedProtocol",
    "load_cache",
    "make_baseline",
    "optimise_open_loop",
    "schedule_segment",
    "search_best_constant",
]

CACHE_PATH = config_dir() / "ppo" / "baselines.json"
"""The shipped cached baselines (read only); a recomputation writes to the user cache (:mod:`agents.cache`)."""

# the "feedback" baseline's temperature set point (x T_limit): 0.985 (the class default, which the
# shipped PPO residual policy is built on) let one of 60 randomised launches pass the limit by 2 K
FEEDBACK_TARGET = 0.975

# segment edges of the open-loop schedule (s): fine early, where the thermal limit binds
OPEN_LOOP_EDGES = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 75.0, 500.0)


def _beta(obs, info, env) -> float:
    if info is not None and info.get("beta") is not None:
        return float(info["beta"])
    return float(obs[OBS_BETA]) * float(env.beta_ref)


def _time(obs, info, env) -> float:
    if info is not None and info.get("t_s") is not None:
        return float(info["t_s"])
    return float(obs[OBS_ELAPSED]) * float(env.scenario.launch.t_final_s)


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
        t = _time(obs, info, self._env)
        return {
            "power_fraction": 0.7 if t < 30.0 else 1.0,
            "cutoff_ratio": 1.01 * cutoff_threshold(_beta(obs, info, self._env)),
            "focus_ratio": 1.0,
        }


class FeedbackHeuristic(Policy):
    """Thermostat on the laser power with light-time compensation; cut-off tracking the Doppler threshold.

    Power. The step's peak temperature ``T_pk`` (info) was produced by the power that left the
    ground one light time ``q/c`` earlier, ``p_sail`` (the command history is kept). With the
    absorbed power proportional to the laser power, ``T^4`` scales with it, so the command
    ``p = p_sail (T_target / T_pk)^4`` (clipped to [p_min, 1], rises limited to ``max_rise`` per step)
    would bring the sail to ``T_target = target x T_limit``. Because each command is computed from
    the power that produced the measurement, and not from the last command, the commands in
    flight do not compound (a Smith-predictor-like correction of the latency). The first command
    (before any temperature is seen) is ``p_first``, safe for the hottest randomised sail.

    Cut-off. ``margin x 0.5 / sqrt(D(beta_arr))`` with ``beta_arr = beta + (d beta / dt) q/c``,
    the sail's beta extrapolated to when the light now leaving M_DE reaches it.
    """

    name = "feedback"

    def __init__(
        self, target: float = 0.985, margin: float = 1.005, p_first: float = 0.3, p_min: float = 0.05, max_rise: float = 1.5
    ) -> None:
        super().__init__()
        self.target = target
        self.margin = margin
        self.p_first = p_first
        self.p_min = p_min
        self.max_rise = max_rise

    def reset(self, env=None):
        super().reset(env)
        self._hist: list[tuple[float, float]] = []  # (ground time of command, power)
        self._prev: tuple[float, float] | None = None  # (t, beta)

    def _commanded_at(self, t_ground: float) -> float:
        p = self._hist[0][1]
        for tc, pc in self._hist:
            if tc <= t_ground + 1e-9:
                p = pc
            else:
                break
        return p

    def controls(self, obs, info):
        env = self._env
        t = _time(obs, info, env)
        beta = _beta(obs, info, env)
        lt = float(info.get("light_time_s") or 0.0) if info else 0.0
        tpk = info.get("T_peak_step_K") if info else None
        lim = info.get("T_limit_K") if info else None
        if not self._hist or tpk is None or lim is None or info.get("step", 0) == 0:
            p = self.p_first if lim is not None else 1.0
        else:
            # the step just ended ran from t - dt to t; its light left the ground about q/c earlier
            dt = t - self._hist[-1][0]
            p_sail = max(self._commanded_at(t - 0.5 * dt - lt), 1e-3)
            p = p_sail * (self.target * lim / max(tpk, 1.0)) ** 4
            p = min(p, self.max_rise * self._hist[-1][1])
            p = float(np.clip(p, self.p_min, 1.0))
        rate = 0.0
        if self._prev is not None and t > self._prev[0]:
            rate = max(0.0, (beta - self._prev[1]) / (t - self._prev[0]))
        self._prev = (t, beta)
        c = self.margin * cutoff_threshold(beta + rate * lt)
        self._hist.append((t, p))
        return {"power_fraction": p, "cutoff_ratio": c, "focus_ratio": 1.0}

    def commit(self, power_fraction: float) -> None:
        """Record the power actually applied for the last command (when a wrapper changed it)."""
        t, _ = self._hist[-1]
        self._hist[-1] = (t, float(power_fraction))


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
        t = _time(obs, info, self._env)
        dt = float(self._env.unwrapped.options["control_interval_s"])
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


# ---------------------------------------------------------------- searches


def _nominal_env(env_id: str = "MDEP-v0", **kwargs) -> gym.Env:
    import mdep_env  # noqa: F401

    return gym.make(env_id, **kwargs)


def _episode(env, policy, seed=0):
    return run_episode(env, policy, seed)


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
    env = _nominal_env(env_id)
    cutoffs = np.round(np.arange(0.52, 0.701, 0.01), 4) if cutoffs is None else cutoffs
    rows = []
    t0 = time.time()
    for c in cutoffs:
        lo, hi = 0.0, 1.0
        best = None

        def safe(p, c=c):
            r = _episode(env, ConstantProtocol(p, c))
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

    env = _nominal_env(env_id)
    t0 = time.time()
    fb = _episode(env, FeedbackHeuristic(p_first=0.7))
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
        r = _episode(env, pol)
        lim = r.T_limit_K or math.inf
        val = -r.delta_v_over_c + penalty * max(0.0, r.T_peak_K / (safety * lim) - 1.0) + (1.0 if r.terminated else 0.0)
        if val < best["f"]:
            best.update(f=val, x=np.array(x), rec=r)
        if not r.terminated and r.T_peak_K < safety * lim and r.delta_v_over_c > safest["dv"]:
            safest.update(dv=r.delta_v_over_c, x=np.array(x), tab=dict(tab))
        return val

    def safe_val(x):
        pol = _schedule_from(x, edges, tab["t"], tab["b"], n)
        r = _episode(env, pol)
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
    r = _episode(env, pol)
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


# ---------------------------------------------------------------- cache and names


def load_cache(path: Path | str = CACHE_PATH) -> dict[str, Any]:
    """The cached baselines: the shipped ``path``, and the user cache's entries on top."""
    return load_layered(Path(path), "baselines", "baselines.json")


def _save_cache(data: dict[str, Any]) -> None:
    save_cached("baselines", "baselines.json", data)


def best_constant(recompute: bool = False) -> ConstantProtocol:
    cache = load_cache()
    if recompute or "best_constant" not in cache:
        cache["best_constant"] = search_best_constant()
        _save_cache(cache)
    bc = cache["best_constant"]
    return ConstantProtocol(bc["power_fraction"], bc["cutoff_ratio"], name="best_constant")


def open_loop(recompute: bool = False) -> OpenLoopSchedule:
    cache = load_cache()
    if recompute or "open_loop" not in cache:
        cache["open_loop"] = optimise_open_loop()
        _save_cache(cache)
    ol = cache["open_loop"]
    return OpenLoopSchedule(
        ol["power"], ol["edges"], ol["margin"], ol["t_table"], ol["beta_table"], ol.get("lead_s", 0.0), name="open_loop"
    )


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
