"""A robust model-predictive controller on the estimator's posterior (model-based, not privileged).

Each decision, :class:`~agents.controllers.estimator.GridPosterior` brings its cells up to the present
with the commands sent and scores the new telemetry. The look-ahead then runs on the plausible set,
not on one nominal model:

* **which sails**: the most probable cells holding ``mass`` of the posterior (at most ``max_lookahead``)
  (with ``neighbours``, also the most probable cell's neighbours of the next higher loop gain and the
  next heavier payload: off by default since the estimator refines, where on selection seeds they
  cost 0.016 of the exact-model MPC's score and prevented no overheating),
  each at an upper quantile of its absorptance (``z`` standard deviations of its ln A), its heating
  raised by the most beam power the telemetry showed above the cell's own prediction lately (a
  cell's centre is not the truth: a loop gain 1 % off changes the recycled light by several %). Before the
  first lit telemetry nothing is known but the prior, and the look-ahead takes the hottest sails of
  it: the top absorptance of the prior, the highest loop gain, the lightest, middle and heaviest
  payload cells;
* **what is predicted**: each sail's simulator is forked (array copies) and run over ``horizon``
  light times plus two intervals, once dark from now on and once at full power for this interval
  (as :class:`agents.controllers.mpc.MPC`). The absorbed power is linear in the power sent, so each
  future step's peak absorbed power is ``(1 - p) P_dark + p P_full`` (scaled from the cell's reference
  absorptance to its quantile), and the command is the highest ``p`` that keeps every step it heats,
  of every sail, below the set point ``target x T_limit`` (the worst case over the plausible set;
  ``all_steps`` counts the steps it cannot reach too, the first version's rule);
* **the cut-off** is a decision too: the cut-off tracks the Doppler threshold at the seen beta (the
  thermostats' tracker, ``margin``), and when even the dark look-ahead passes the set point at it
  (recycled light already in flight, or a component about to be shifted out of the sail's band,
  which heats it within one step) the look-ahead is run again with the cut-off at its top (1: M_DE
  returns nothing), and that cut-off is sent if it predicts a cooler sail.

The set point and the cut-off margin are tuned on tuning seeds only (:func:`tune`); the rest of a task's
design, where it departs from the defaults, was chosen on the selection seeds (:data:`DESIGN`; Identify:
the neighbours until the refinement, the look-ahead past the episode's end, the refinement at 5 live cells).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from agents.controllers.estimator import GridPosterior, Hypothesis
from agents.controllers.ground import GroundPolicy, GroundView
from agents.controllers.mpc import _SHARED
from agents.controllers.thermostat import CutoffTracker
from agents.controllers.tuning import grid_search, load_tuned, save_tuned
from mdep_env.core.constants import C_M_S
from mdep_env.physics import kernel as K

__all__ = ["DESIGN", "RobustMPC", "tune", "tuned", "tuned_settings"]

CUT_TOP = 1.0  # the top of the env's cut-off range: M_DE reflects no recycled (redshifted) light


class RobustMPC(GroundPolicy):
    """The look-ahead on the estimator's plausible set (module docstring).

    Parameters
    ----------
    target : float
        Highest predicted step peak, x T_limit (the safety margin, tuned).
    margin : float
        Cut-off over the Doppler threshold.
    z : float
        Upper quantile of each cell's absorptance, in standard deviations of ln A.
    horizon : float
        Look-ahead in light times (plus two intervals).
    mass : float
        Posterior mass the look-ahead covers.
    max_lookahead : int
        Most cells in the look-ahead (the cost bound: two forked runs per cell and decision).
    memory : int
        A cell's predicted heating is raised by the most beam power the sail showed above the cell's
        prediction in the last ``memory`` comparable samples (0: not at all).
    estimator : dict
        Keyword arguments of :class:`GridPosterior`.
    escape : bool
        Whether to try the top cut-off when the dark look-ahead passes the set point.
    all_steps : bool
        Whether a step past the set point in the dark look-ahead forces the power to 0 even when the
        light sent now cannot reach the sail by then (the first version's rule). Otherwise only the
        steps this command heats limit it: the heat of the others is already in flight, and the
        cut-off escape is what can still cool them.
    escape_excess : float
        The escape is tried only above this excess over the set point's absorbed power (a fraction of it).
    neighbours : bool
        Whether the best cell's next hotter neighbours join the look-ahead.
    neighbours_until_refine : bool
        With ``neighbours``: only until the estimator has refined its grid (the first grid's cells are
        wide, and the hottest selection launches of the design without neighbours peaked there, at
        ~65 s; after the refinement the neighbours cost score and prevented no overheating).
    misfit, misfit_heat : float
        When the best cell's mean squared scaled residual exceeds ``misfit`` (no cell fits the
        telemetry), every sail's heating is raised by ``misfit_heat`` (a fraction). Off by default.
    end_guard_s : float
        The look-ahead runs this long (s) past the episode's end. Light sent late that a cell's model
        lands just after the end is free there (no thrust counts, no heat), so the look-ahead lets it go
        at full power; the true sail, whose range the cell knows only to its own error, may take it just
        before the end, within one step and at the equilibrium temperature of full power (selection
        launch 1055 at set point 0.965: full power sent at 480 s, light time 19.3 s, 1016 K in the last
        step; 1110 K on launch 1049). 0: the look-ahead stops at the end (the design before 2026-12-22's
        revision).
    """

    name = "robust_mpc"
    model_based = True

    def __init__(
        self,
        target: float = 0.95,
        margin: float = 1.005,
        z: float = 2.0,
        horizon: float = 2.0,
        mass: float = 0.99,
        max_lookahead: int = 4,
        memory: int = 0,
        estimator: dict[str, Any] | None = None,
        escape: bool = True,
        all_steps: bool = False,
        escape_excess: float = 0.0,
        misfit: float = float("inf"),
        misfit_heat: float = 0.0,
        neighbours: bool = False,
        end_guard_s: float = 0.0,
        neighbours_until_refine: bool = False,
    ) -> None:
        super().__init__()
        self.target, self.z, self.horizon, self.mass = float(target), float(z), float(horizon), float(mass)
        self.max_lookahead, self.memory = int(max_lookahead), int(memory)
        self.escape, self.all_steps, self.escape_excess = bool(escape), bool(all_steps), float(escape_excess)
        self.misfit, self.misfit_heat = float(misfit), float(misfit_heat)
        self.neighbours = bool(neighbours)
        self.end_guard_s = float(end_guard_s)
        self.neighbours_until_refine = bool(neighbours_until_refine)
        self.estimator_kwargs = dict(estimator or {})
        self._cut = CutoffTracker(margin)
        self.est: GridPosterior | None = None

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self._cut.reset()
        self.est = None

    # ------------------------------------------------------------------ the look-ahead set
    def lookahead_set(self) -> list[tuple[Hypothesis, float]]:
        """(cell, absorptance) pairs the look-ahead covers."""
        est = self.est
        a_range = est.a_range
        if est.n_lit == 0 or not np.isfinite(a_range[1]):
            return [(h, a_range[1] if np.isfinite(a_range[1]) else est.a_ref) for h in self._hottest_of_prior()]
        cells = est.plausible(self.mass)[: self.max_lookahead]
        # and the best cell's next hotter neighbours (more recycled light, a slower sail and less Doppler
        # loss): the truth may lie past its edge
        nb = self.neighbours and not (self.neighbours_until_refine and est.n_refined > 0)
        for axis in ("loop_gain", "payload_ratio") if nb else ():
            if axis in cells[0].edges:
                cells += [n for n in est.neighbours(cells[0], axis, +1) if n.alive and n not in cells]
        heat = 1.0 + self.misfit_heat if cells[0].sq and est.misfit(cells[0]) > self.misfit else 1.0
        return [(h, h.absorptance(self.z, est.sigma_log_a, a_range) * h.power_correction(self.memory) * heat) for h in cells]

    def _hottest_of_prior(self) -> list[Hypothesis]:
        """The cells of the highest loop gain (the most recycled light), lightest, middle and heaviest payload."""
        cells = self.est.cells
        if len(cells) == 1 or "loop_gain" not in cells[0].centre:
            return cells[: self.max_lookahead]
        top = max(h.centre["loop_gain"] for h in cells)
        hot = [h for h in cells if h.centre["loop_gain"] == top]
        if "payload_ratio" in hot[0].centre:
            hot.sort(key=lambda h: h.centre["payload_ratio"])
            hot = list({id(h): h for h in (hot[0], hot[len(hot) // 2], hot[-1])}.values())
        return hot[: self.max_lookahead]

    # ------------------------------------------------------------------ one decision
    def controls(self, view: GroundView) -> dict[str, float]:
        st = self.setup
        dt = st.control_interval_s
        if self.est is None:
            self.est = GridPosterior(st, **self.estimator_kwargs)
        self.est.update(view)
        cut = self._cut.cutoff(view, dt)
        t_end = min(st.t_final_s + self.end_guard_s, view.t_s + self.horizon * view.light_time_seen_s + 2.0 * dt)
        if st.T_limit_K is None or t_end <= view.t_s + 1e-9:
            return {"power_fraction": 1.0, "cutoff_ratio": cut}
        sails = self.lookahead_set()
        p, excess = self._power(sails, view.t_s, cut, t_end, dt)
        cap = float(self.est.absorbed_power_W(self.target * st.T_limit_K))
        if self.escape and excess > self.escape_excess * cap and cut < CUT_TOP:
            p_top, excess_top = self._power(sails, view.t_s, CUT_TOP, t_end, dt)
            if excess_top < excess:
                return {"power_fraction": p_top, "cutoff_ratio": CUT_TOP}
        return {"power_fraction": p, "cutoff_ratio": cut}

    def _power(self, sails, t: float, cut: float, t_end: float, dt: float) -> tuple[float, float]:
        """The highest power every sail keeps below the set point, and the dark look-ahead's worst excess (W)."""
        est = self.est
        cap = float(est.absorbed_power_W(self.target * self.setup.T_limit_K))
        p, excess = 1.0, 0.0
        self.sail_limits: list[tuple[Hypothesis, float, float]] = []  # (cell, A, its own highest power): diagnostics
        for h, a in sails:
            scale = a / est.a_ref
            dark_K, full_K = lookahead(h.sim, t, cut, t_end, dt, self.horizon)
            dark, full = scale * _absorbed(est, dark_K), scale * _absorbed(est, full_K)
            room = cap - dark
            excess = max(excess, float(-room.min()))
            gain = full - dark
            affected = gain > 1e-9 * cap
            if np.any(room[affected] < 0.0) or (self.all_steps and np.any(room < 0.0)):
                p_h = 0.0
            else:
                with np.errstate(divide="ignore", invalid="ignore"):
                    lim = np.where(affected, room / gain, np.inf)
                p_h = float(np.clip(lim.min(), 0.0, 1.0))
            self.sail_limits.append((h, a, p_h))
            p = min(p, p_h)
        return p, excess


def _absorbed(est: GridPosterior, T_K: np.ndarray) -> np.ndarray:
    return np.where(T_K > 0, est.absorbed_power_W(np.maximum(T_K, 1e-3)), 0.0)


_PIECES = ("_pc_g", "_pc_t", "_pc_n", "_pc_X", "_pc_Y", "_pc_W", "_pc_lo", "_pc_hi", "_pc_tl", "_pc_cum", "_pc_E")
_RECORDS = ("_rec", "_rec_c")


def fork_lean(sim):
    """A look-ahead fork: :func:`agents.controllers.mpc.fork` without copying what a look-ahead never reads.

    The node records are shared: the fork appends its rows past the original's count, which the
    original overwrites before it reads them (and a fork whose records outgrow the array gets its
    own). Of the light pieces only the stored ones are copied. ``fork`` copied ~6 MB per fork here;
    ``tests/agents/test_estimator.py`` checks that both forks run to the same peaks.
    """
    c = copy.copy(sim)
    npc = int(sim._st[K.S_NPC])
    for k, v in vars(sim).items():
        if k in _SHARED or k in _RECORDS or not isinstance(v, np.ndarray):
            continue
        if k in _PIECES:
            a = np.empty_like(v)  # rows past the count are written before they are read
            a[:npc] = v[:npc]
            setattr(c, k, a)
        else:
            setattr(c, k, v.copy())
    return c


def lookahead(sim, t: float, cut: float, t_end: float, dt: float, horizon: float) -> tuple[np.ndarray, np.ndarray]:
    """Step peaks (K) of a forked simulator from ground time ``t`` to ``t_end``: dark, and full power for one interval.

    The two runs are the same until the light sent at ``t`` reaches the sail (at least one light time
    q/c later), so the full run is forked from the dark one at the last step boundary before that.
    Within a horizon of two light times only that direct light differs (its first return from M_DE
    arrives three light times later), so the full run stops three intervals after its arrival and
    the dark run's peaks stand for the rest.
    """
    dark = fork_lean(sim)
    dark.set_controls(ground_time_s=t, power_fraction=0.0, cutoff_ratio=cut, focus_ratio=1.0)
    dark.pop_peak_temperature_K()
    arrive = t + sim.state.q_m / C_M_S  # no light sent at t lands before this sail time
    ends = list(np.arange(t + dt, t_end - 1e-9, dt)) + [t_end]
    ends = [e for e in ends if e <= t_end + 1e-9]
    dark_peaks: list[float] = []
    full_peaks: list[float] = []
    full = None
    full_end = t_end if horizon > 2.0 else min(t_end, arrive + 3.0 * dt)
    for tt in ends:
        if full is None and tt > arrive - 1e-9:
            full = fork_lean(dark)
            full.set_controls(ground_time_s=t, power_fraction=1.0)
            full.set_controls(ground_time_s=t + dt, power_fraction=0.0)
            full.pop_peak_temperature_K()
        dark.advance_to(tt)
        dark_peaks.append(dark.pop_peak_temperature_K())
        if full is not None and tt <= full_end + 1e-9:
            full.advance_to(tt)
            full_peaks.append(full.pop_peak_temperature_K())
        else:
            full_peaks.append(dark_peaks[-1] if full is not None else dark_peaks[-1])
    return np.asarray(dark_peaks), np.asarray(full_peaks)


TUNING_SEEDS = list(range(0, 16))
"""Tuning seeds of the robust MPC (below the selection range 1000-1099 and the held-out 10,000 up)."""


TARGETS = {"MDEP-Delayed-v0": (0.955, 0.965, 0.975, 0.985, 0.99, 0.995), "MDEP-Identify-v0": (0.975, 0.985, 0.99, 0.995)}
"""Set points searched per task (default 0.955-0.985): on Delayed, where only A is drawn, 0.985 was the best of those;
on Identify, with the refined estimator (2026-12-22), 0.975 had been the best of the first design's search."""
MARGINS = {"MDEP-Identify-v0": (1.02,)}
"""Cut-off margins searched per task (default 1.005 and 1.02): on Identify 1.02 won the first design's search."""


DESIGN: dict[str, dict[str, Any]] = {
    "MDEP-Identify-v0": {
        "neighbours": True, "neighbours_until_refine": True, "end_guard_s": 5.0, "estimator": {"refine_alive": 5},
    },
}
"""Per-task settings chosen on the selection seeds 1000-1099, not tuned (``benchmarks/robust_mpc_variants.py``; the
rule and the candidates in docs/benchmark.md). Identify, revised on 2026-12-22 after held-out launch 10063 of the
earlier design overheated: the best cell's hotter neighbours in the look-ahead until the estimator refines, the
look-ahead 5 s past the episode's end, the refinement once at most 5 cells are alive (the best cell and its four
neighbours, which are never dropped). Each acts only where the task draws the payload and the mirrors, or at the
episode's end, so the other tasks keep the constructor's defaults. :func:`tune` tunes the set point and the cut-off
margin with these settings in every grid point."""


def tune(env_id: str, verbose: bool = False, seeds: list[int] | None = None) -> dict[str, Any]:
    """Grid over the set point and the cut-off margin on the tuning seeds (the highest mean safe Delta v/c)."""
    from mdep_env.envs.tasks import task

    seeds = seeds or (TUNING_SEEDS if task(env_id).randomized else [0])
    targets = TARGETS.get(env_id, (0.955, 0.965, 0.975, 0.985))
    design = DESIGN.get(env_id, {})
    grid = [{"target": t, "margin": m, **design} for t in targets for m in MARGINS.get(env_id, (1.005, 1.02))]
    out = grid_search(env_id, RobustMPC, grid, seeds, verbose)
    save_tuned(env_id, "robust_mpc", out)
    return out


def tuned_settings(env_id: str) -> dict[str, Any]:
    """The shipped controller's keyword arguments: the tuning cache's best grid point (tuned first if missing)
    with the task's :data:`DESIGN` on top (the shipped Identify set point and margin were tuned before the
    2026-12-22 revision, and the selection seeds chose the revision at them)."""
    d = load_tuned(env_id).get("robust_mpc") or tune(env_id)
    out = {k: v for k, v in d["best"].items() if k != "safe_delta_v_mean"}
    design = DESIGN.get(env_id, {})
    est = {**out.get("estimator", {}), **design.get("estimator", {})}
    return {**out, **design, **({"estimator": est} if est else {})}


def tuned(env_id: str) -> RobustMPC:
    return RobustMPC(**tuned_settings(env_id))
