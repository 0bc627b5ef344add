"""A grid posterior over an episode's unknowns from the ground view, the project's Simulator as the forward model.

The ground knows the task's declared prior (:attr:`mdep_env.envs.tasks.Task.prior`, handed over in
:attr:`GroundSetup.prior <agents.controllers.ground.GroundSetup>`), the nominal design, the commands
it sent and the delayed telemetry: the range q (as the light time), beta, the beam power at the sail
and the temperature of one solver node. From these, :class:`GridPosterior` keeps

* **q0** from the first observation: the sail is at rest at q0 until the first light reaches it, so
  the launch row's light time is q0 / c (exact up to the observation's float32 rounding);
* **the mass and the mirrors** as a grid of cells over the payload ratio and the *loop gain*
  ``g = min(f_S, 1) f_G`` (sail reflectance factor, clipped as the env clips R <= 1 - A, times the M_DE
  factor): the recycled light scales with the product ``R_S b`` of one round trip, so the telemetry
  tells g, and how it splits between the two mirrors only through the 1-2 % of thrust that ``1 + R_S``
  carries. A grid over the two factors themselves put its cells off that ridge and lost the truth's.
  Each cell is a hypothesis: its own :class:`Simulator` at the cell's centre (the split at the prior's
  mean sail factor within the cell), driven by the commands actually sent. Each lit telemetry sample is compared with
  the hypothesis's nodes: beta *at the same range q* (not at the same time: a lighter sail gets there
  sooner), the beam power at the sail *at the same emission time v* (the light of the same commands),
  by their log-residuals, each scaled by a model
  discrepancy (``sigma_beta``, ``sigma_power``: a cell's centre is not the truth) and clipped, so a
  sample next to a power step cannot veto a cell alone. The log-likelihood of a cell is the mean
  squared residual times ``min(n, n_eff)``: the residuals of one cell are one bias seen again and
  again, not independent noise, and ``n_eff`` (set on tuning seeds for coverage) says how many
  independent looks the telemetry is worth. A cell far behind the best (``drop``) stops being
  simulated. Once few cells are left, each is split and its children replayed from t = 0
  (``refine``; a grid scored at coarse centres trades a payload error for a loop-gain error);
* **the absorptance** A analytically per cell: the sail's temperature is an equilibrium, so a lit
  sample gives the absorbed power ``P_abs(T_seen)`` (the thermal table inverted) and the hypothesis's
  node the absorbed power per watt of beam at its own reference absorptance (the sail-frame Doppler
  factor and the mix of direct and recycled light are the hypothesis's, at the same emission time),
  hence ``A = A_ref (P_abs/P)_seen / (P_abs/P)_h``. The spread of these values over a cell's
  samples, with a floor ``sigma_log_a``, is that cell's uncertainty in ln A.

Credible intervals are those of the mixture: uniform within each cell for the payload (a cell that
survives does not know where inside it the truth lies), the prior restricted to the cell's loop gains
for the two reflectance factors (weighted samples of the declared prior), log-normal per cell for A,
and until the first lit sample the prior itself. :meth:`GridPosterior.plausible` lists the cells that remain.

Cost per decision: each surviving cell advances its simulator over one control interval (every cell
until the first lit telemetry, then typically a handful), plus a search of its node records; the grid
is built at the first decision. ``max_cells`` bounds the grid. Measured on MDEP-Identify-v0 (tuning
seeds 0-7, ``benchmarks/bench_estimator.py``): 3.2 ms of CPU per decision on average, 185 ms for the
first (80 simulators built).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import product

import numpy as np

from agents.controllers.ground import GroundSetup, GroundView
from mdep_env.core.constants import C_M_S
from mdep_env.envs.mdep import _scale_reflectance as scale_reflectance  # the env's own draw of the sail factor
from mdep_env.envs.tasks import Unknown
from mdep_env.physics.cavity import Simulator
from mdep_env.physics.sail_thermal import thermal_for_scenario

__all__ = ["DEFAULT_CELLS", "Estimate", "GridPosterior", "Hypothesis"]

REFLECTANCES = ("sail_reflectance_factor", "ground_reflectance_factor")

DEFAULT_CELLS: dict[str, int] = {"payload_ratio": 10, "loop_gain": 8}
"""Cells per grid axis (equal widths over the prior's range of each); q0 is read directly, A per cell."""
PRIOR_SAMPLES = 20_000  # draws of the declared prior: the reflectance factors' cell masses and intervals
P_LIT_FRACTION = 0.002  # a sample is lit above this share of the full laser power at the sail
T_LIT_K = 20.0  # and with a temperature above this (the absorptance needs a heated sail)
CLIP = 9.0  # a residual counts at most 3 sigma squared


@dataclass(frozen=True)
class Estimate:
    """One unknown's posterior summary: the mean and a central credible interval [low, high] at ``level``."""

    name: str
    mean: float
    low: float
    high: float
    level: float

    def covers(self, value: float) -> bool:
        return self.low <= value <= self.high


@dataclass
class Hypothesis:
    """One grid cell: its centre, its edges, its simulator and what its telemetry comparisons gave."""

    centre: dict[str, float]
    edges: dict[str, tuple[float, float]]
    log_prior: float
    sim: Simulator | None  # None once dropped
    sq: list[float] = field(default_factory=list)  # squared scaled residuals per lit sample
    log_a: list[float] = field(default_factory=list)  # ln A per lit sample
    log_p: list[float] = field(default_factory=list)  # ln (P_seen / P_cell) per comparable sample
    r_beta: list[float] = field(default_factory=list)  # ln (beta_seen / beta_cell) per lit sample (nan: far off)
    e_rest: list[float] = field(default_factory=list)  # the rest of each sample's squared residual (the power's)
    beta_span: tuple[float, float] = (0.0, 0.0)  # ln beta offsets the cell's own extent explains (fit_beta)
    alive: bool = True
    log_post: float = 0.0

    def absorptance(self, z: float, sigma_floor: float, a_range: tuple[float, float]) -> float:
        """The absorptance at ``z`` standard deviations of this cell's ln A (the prior's top before a sample)."""
        if not self.log_a:
            return a_range[1]
        mu, sd = self.log_a_stats(sigma_floor)
        return float(np.clip(math.exp(mu + z * sd), a_range[0], a_range[1]))

    def power_correction(self, memory: int) -> float:
        """How much more beam power the sail saw than this cell predicted, the most of the last ``memory`` samples (>= 1)."""
        return math.exp(max([0.0, *self.log_p[-memory:]])) if memory > 0 else 1.0

    def log_a_stats(self, sigma_floor: float) -> tuple[float, float]:
        """Mean and standard deviation of ln A over the last samples (with the floor)."""
        la = np.asarray(self.log_a[-6:])
        return float(la[-1]), math.hypot(float(la.std()), sigma_floor)


class GridPosterior:
    """The posterior over a task's unknowns on a grid of simulated hypotheses (module docstring).

    Parameters
    ----------
    setup : GroundSetup
        The ground setup (nominal scenario, prior, interval).
    cells : dict
        Cells per grid axis (default :data:`DEFAULT_CELLS`).
    sigma_beta, sigma_power : float
        Model discrepancy of a cell's centre in ln beta and ln P (dimensionless).
    n_eff : float
        Independent looks the telemetry is worth (caps the likelihood's growth).
    drop : float
        A cell whose log-posterior falls this far below the best stops being simulated.
    sigma_log_a : float
        Floor of a cell's uncertainty in ln A.
    max_cells : int
        Refuse a grid with more cells (the cost bound: one simulator advance per cell and decision).
    refine, split, refine_alive, refine_after : int
        At most ``refine`` times, once at most ``refine_alive`` cells are alive and ``refine_after`` lit
        samples have come since the last refinement, every live cell is split into ``split`` parts per
        axis, each child replayed from t = 0 (:meth:`_replayed`). The first grid's cells are ~2 % of loop
        gain and 0.1 of payload wide; the look-ahead runs on cell centres, and on selection seeds
        1000-1099 one refinement raised the robust MPC from 0.815 to 0.850 of the exact-model MPC
        (``benchmarks/robust_mpc_variants.py``), a second one added nothing (0.850).
    sharpen : float
        Factor on ``sigma_beta`` and ``sigma_power`` at each refinement (1: unchanged).
    fit_beta : bool
        Score beta about the best offset the cell's own extent explains (:meth:`misfit`), off by default.
    """

    def __init__(
        self,
        setup: GroundSetup,
        cells: dict[str, int] | None = None,
        sigma_beta: float = 0.01,
        sigma_power: float = 0.02,
        n_eff: float = 8.0,
        drop: float = 8.0,
        sigma_log_a: float = 0.002,
        max_cells: int = 128,
        refine: int = 1,
        split: int = 3,
        refine_alive: int = 4,
        refine_after: int = 6,
        sharpen: float = 1.0,
        fit_beta: bool = False,
    ) -> None:
        self.setup = setup
        self.prior: dict[str, Unknown] = {u.name: u for u in setup.prior}
        self.sigma_beta, self.sigma_power = float(sigma_beta), float(sigma_power)
        self.n_eff, self.drop, self.sigma_log_a = float(n_eff), float(drop), float(sigma_log_a)
        self.max_cells = int(max_cells)
        self.refine, self.split = int(refine), int(split)
        self.refine_alive, self.refine_after = int(refine_alive), int(refine_after)
        self.sharpen = float(sharpen)
        self.fit_beta = bool(fit_beta)
        self.n_refined = 0
        self._lit_at_refine = 0
        self._samples: list[tuple[float, ...]] = []  # (q m, beta, P W, P_abs W, decision time s, emission time s)
        self._commands: list = []
        n = {**DEFAULT_CELLS, **(cells or {})}
        self._edges: dict[str, np.ndarray] = {}
        if "payload_ratio" in self.prior:
            u = self.prior["payload_ratio"]
            self._edges["payload_ratio"] = np.linspace(u.low, u.high, int(n["payload_ratio"]) + 1)
        self._refl = _reflectance_samples(self.prior)
        if self._refl:
            g = self._refl["loop_gain"]
            self._edges["loop_gain"] = np.linspace(g.min(), g.max(), int(n["loop_gain"]) + 1)
        a = self.prior.get("absorptance_in_band")
        self.a_range = (a.low, a.high) if a is not None else (math.nan, math.nan)
        self.cells: list[Hypothesis] = []
        self.q0_m: float | None = None
        self.n_lit = 0
        self._applied = 0  # commands already applied to the cells' simulators

    # ------------------------------------------------------------------ set-up
    def start(self, view: GroundView) -> None:
        """Read q0 from the first observation and build one simulator per cell."""
        st = self.setup
        self.q0_m = view.light_time_seen_s * C_M_S
        base = st.scenario
        over: dict[str, float] = {}
        if "q0_factor" in self.prior:
            over["launch.q0_m"] = self.q0_m
        th = thermal_for_scenario(base)
        self._base, self._over, self._th = base, over, th
        self._table = th.table
        self.a_ref = float(th.mirror.A_in) if th.mirror is not None else math.nan
        self._r_sail = float(th.mirror.R_in) if th.mirror is not None else 0.0  # the nominal in-band R_S (thrust 1 + R)
        self._p_grid = np.geomspace(1e-12, 1e6, 4000)  # W absorbed: the thermal table inverted on it
        self._log_t = np.log(np.asarray(self._table.temperature_K(self._p_grid), dtype=np.float64))
        self._log_p = np.log(self._p_grid)
        names = list(self._edges)
        spans = [list(zip(self._edges[k][:-1], self._edges[k][1:], strict=True)) for k in names]
        n_cells = math.prod(len(x) for x in spans)
        if n_cells > self.max_cells:
            raise ValueError(f"GridPosterior: {n_cells} cells; allowed at most max_cells = {self.max_cells}")
        self.cells = []
        for combo in product(*spans):
            h = self._cell(dict(zip(names, combo, strict=True)))
            if h is not None:
                self.cells.append(h)
        if not self.cells:  # nothing drawn but A (or nothing at all): one hypothesis, the nominal launch
            self.cells.append(Hypothesis({}, {}, 0.0, self._simulator(base, over, th, {})))
        for h in self.cells:
            h.log_post = h.log_prior
        self._applied = 0

    def _cell(self, edges: dict[str, tuple[float, float]]) -> Hypothesis | None:
        """A hypothesis of the prior's mass in ``edges`` (None where the prior has none), its simulator at t = 0."""
        centre = {k: 0.5 * (lo + hi) for k, (lo, hi) in edges.items()}
        log_prior = 0.0
        if "payload_ratio" in edges:
            u, (lo, hi) = self.prior["payload_ratio"], edges["payload_ratio"]
            log_prior += math.log((hi - lo) / (u.high - u.low))
        if "loop_gain" in edges:
            inside = self._in_gain_cell(edges["loop_gain"])
            if not inside.any():
                return None  # a corner of the product's range the prior does not reach
            log_prior += math.log(inside.mean())
            centre["sail_reflectance_factor"] = float(self._refl["sail_eff"][inside].mean())
        h = Hypothesis(centre, edges, log_prior, self._simulator(self._base, self._over, self._th, centre))
        h.beta_span = self._beta_span(h)
        return h

    @staticmethod
    def _simulator(base, over: dict[str, float], th, centre: dict[str, float]) -> Simulator:
        o = dict(over)
        if "payload_ratio" in centre:
            o["sail.payload_ratio"] = centre["payload_ratio"]
        f_s = centre.get("sail_reflectance_factor", 1.0)
        if "loop_gain" in centre:
            o["ground_mirror.fill_factor"] = min(1.0, base.ground_mirror.fill_factor * centre["loop_gain"] / f_s)
        s = base.replace(o) if o else base
        sail = th.mirror
        if "sail_reflectance_factor" in centre:
            sail = scale_reflectance(th.mirror, f_s)
        return Simulator(s, record="nodes", thermal=th.table, sail=sail)

    # ------------------------------------------------------------------ update
    def update(self, view: GroundView) -> None:
        """Drive every live cell by the commands sent, to the present; score the new telemetry."""
        if self.q0_m is None:
            self.start(view)
        self._commands = view.commands
        live = [h for h in self.cells if h.alive]
        new = view.commands[self._applied :]
        for h in live:
            for tc, c in new:
                h.sim.set_controls(ground_time_s=tc, **{k: v for k, v in c.items() if k in _CONTROL_NAMES})
            if h.sim.state.t_s < view.t_s - 1e-9:
                h.sim.advance_to(view.t_s)
        self._applied = len(view.commands)
        if not self._lit(view):
            return
        self.n_lit += 1
        p_abs = float(self.absorbed_power_W(view.T_seen_K))
        v_seen = view.t_seen_s - view.light_time_seen_s  # the emission time of the light the sail then received
        sample = (view.light_time_seen_s * C_M_S, view.beta_seen, view.power_seen_W, p_abs, view.t_s, v_seen)
        self._samples.append(sample)
        for h in live:
            self._score(h, sample)
        self._reweigh()
        if self._concentrated():
            self._subdivide(view.t_s)
            self._reweigh()

    def _lit(self, view: GroundView) -> bool:
        st = self.setup
        return (
            view.t_seen_s >= st.control_interval_s - 1e-9
            and view.power_seen_W > P_LIT_FRACTION * st.power_W
            and view.T_seen_K > T_LIT_K
        )

    def _score(self, h: Hypothesis, sample: tuple[float, ...]) -> None:
        q, beta_seen, power_seen, p_abs_seen, t_s, v_seen = sample
        rows = h.sim.node_records()[0]
        # the nodes the cell had at that decision: a cell replayed later scores a sample as it would have then
        rows = rows[: int(np.searchsorted(rows[:, 0], t_s + 1e-9, side="right"))]
        i = int(np.searchsorted(rows[:, 2], q))
        if i == 0 or i >= len(rows):  # this sail has not reached the seen range by now: far off
            h.sq.append(2.0 * CLIP)
            h.r_beta.append(math.nan)
            h.e_rest.append(2.0 * CLIP)
            return
        a, b = rows[i - 1], rows[i]
        w = (q - a[2]) / max(b[2] - a[2], 1e-30)
        beta = a[3] + w * (b[3] - a[3])
        r_beta = math.log(beta_seen / beta) if beta > 0 and beta_seen > 0 else 0.0
        e_beta = min((r_beta / self.sigma_beta) ** 2, CLIP)
        e = 0.0
        # the beam power and the absorbed share at the same emission time v (the ground time of the direct
        # light arriving): the light of the same commands, so a power step sent from the ground sits at
        # the same v in the seen and the cell's records whatever their ranges. At the same range q
        # instead, a sail 0.5 % slow compares the two sides of a step (residuals of ln P up to 0.8 at
        # the truth's own parameters, selection seed 1055)
        j = int(np.searchsorted(rows[:, 1], v_seen))
        if 0 < j < len(rows):
            a, b = rows[j - 1], rows[j]
            w = (v_seen - a[1]) / max(b[1] - a[1], 1e-30)
            if a[5] > 0 and b[5] > 0:
                if abs(math.log(b[5] / a[5])) < 0.05:  # no power step between the nodes: the power is comparable
                    p_h = a[5] + w * (b[5] - a[5])
                    h.log_p.append(math.log(power_seen / p_h))
                    e += min((h.log_p[-1] / self.sigma_power) ** 2, CLIP)
                # absorbed per beam watt: the sail-frame Doppler factor and the mix of direct and recycled light
                ratio_h = a[6] / a[5] + w * (b[6] / b[5] - a[6] / a[5])
                if ratio_h > 0 and p_abs_seen > 0:
                    h.log_a.append(math.log(self.a_ref * (p_abs_seen / power_seen) / ratio_h))
        h.r_beta.append(r_beta)
        h.e_rest.append(e)
        h.sq.append(e_beta + e)

    # ------------------------------------------------------------------ refinement
    def _concentrated(self) -> bool:
        """Whether to subdivide now: refinements left, few cells alive, enough lit samples since the last."""
        alive = sum(h.alive for h in self.cells)
        return (
            self.n_refined < self.refine
            and "loop_gain" in self._edges
            and alive <= self.refine_alive
            and self.n_lit - self._lit_at_refine >= self.refine_after
        )

    def _subdivide(self, t_s: float) -> None:
        """Split every live cell into ``split`` x ``split`` children, replayed from t = 0 and scored on every sample.

        A child's simulator runs the commands actually sent from the launch to the present (one
        simulator run, ~20 ms for a whole launch), then its residuals are those of every lit sample
        so far, as if it had been a cell from the start. The children partition their parent, so the
        mixture stays one over the prior; a dead cell stays dead (the telemetry ruled it out).
        """
        parents = [h for h in self.cells if h.alive]
        self.sigma_beta *= self.sharpen
        self.sigma_power *= self.sharpen
        children: list[Hypothesis] = []
        for p in parents:
            names = list(p.edges)
            spans = [_split(p.edges[k], self.split) for k in names]
            for combo in product(*spans):
                h = self._replayed(dict(zip(names, combo, strict=True)), t_s)
                if h is not None:
                    children.append(h)
        if not children:
            return
        for p in parents:
            p.alive, p.sim = False, None
        self.cells = [h for h in self.cells if h not in parents] + children
        self.n_refined += 1
        self._lit_at_refine = self.n_lit

    def _replayed(self, edges: dict[str, tuple[float, float]], t_s: float) -> Hypothesis | None:
        """A new cell over ``edges`` as if it had been one from the start: its simulator driven from t = 0
        by every command sent, to ``t_s``, and its residuals those of every lit sample so far."""
        h = self._cell(edges)
        if h is None:
            return None
        # the very calls a cell of the first grid got, one decision at a time (the solver stops at each
        # decision, so the same stops give the same nodes)
        for tc, c in self._commands:
            if h.sim.state.t_s < tc - 1e-9:
                h.sim.advance_to(tc)
            h.sim.set_controls(ground_time_s=tc, **{k: v for k, v in c.items() if k in _CONTROL_NAMES})
        if h.sim.state.t_s < t_s - 1e-9:
            h.sim.advance_to(t_s)
        for sample in self._samples:
            self._score(h, sample)
        return h

    def _log_post(self, h: Hypothesis, n_eff: float) -> float:
        n = len(h.sq)
        if not n:
            return h.log_prior
        return h.log_prior - 0.5 * self.misfit(h) * min(n, n_eff)

    def misfit(self, h: Hypothesis) -> float:
        """A cell's mean squared scaled residual per lit sample.

        With ``fit_beta``, the beta residuals are taken about the one ln beta offset within what the
        cell's own extent explains (:meth:`_beta_span`), not about its centre: at the same range beta
        goes as sqrt((1 + R_S) / (1 + payload)), so a cell whose centre is 0.05 of payload off misfits
        beta by ~2.5 % (6 sigma squared) at every sample, and a grid scored at its centres prefers a
        wrong loop gain whose extra light makes up the mass (selection seed 1055: the best cell 0.986
        against the truth's 0.959).
        """
        if not self.fit_beta or not h.r_beta:
            return float(np.mean(h.sq))
        r = np.asarray(h.r_beta)
        ok = np.isfinite(r)
        c = float(np.clip(np.mean(r[ok]), *h.beta_span)) if ok.any() else 0.0
        e_beta = np.where(ok, np.minimum(((np.where(ok, r, 0.0) - c) / self.sigma_beta) ** 2, CLIP), 0.0)
        return float(np.mean(e_beta + np.asarray(h.e_rest)))

    def _beta_span(self, h: Hypothesis) -> tuple[float, float]:
        """The ln beta offsets from the cell's centre that a sail inside the cell shows (payload and sail R)."""
        eta_lo, eta_hi = h.edges.get("payload_ratio", (0.0, 0.0))
        eta_c = h.centre.get("payload_ratio", 0.0)
        r_c = r_lo = r_hi = self._r_sail
        if "loop_gain" in h.edges:
            f = self._refl["sail_eff"][self._in_gain_cell(h.edges["loop_gain"])]
            r_c, r_lo, r_hi = (self._r_sail * x for x in (h.centre["sail_reflectance_factor"], f.min(), f.max()))
        lo = 0.5 * math.log((1.0 + r_lo) * (1.0 + eta_c) / ((1.0 + r_c) * (1.0 + eta_hi)))
        hi = 0.5 * math.log((1.0 + r_hi) * (1.0 + eta_c) / ((1.0 + r_c) * (1.0 + eta_lo)))
        return lo, hi

    def _reweigh(self) -> None:
        for h in self.cells:
            if h.alive:
                h.log_post = self._log_post(h, self.n_eff)
        best = max((h for h in self.cells if h.alive), key=lambda h: h.log_post)
        # the best cell's neighbours stay simulated: the truth may lie past the best cell's edge
        keep = {id(n) for axis in self._edges for n in self.neighbours(best, axis)}
        for h in self.cells:
            if h.alive and h.log_post < best.log_post - self.drop and id(h) not in keep:
                h.alive = False
                h.sim = None  # ~7 MB of solver state a cell

    # ------------------------------------------------------------------ what it says
    def absorbed_power_W(self, T_K):
        """The sail-frame absorbed power (W) of an equilibrium temperature (K; the thermal table inverted)."""
        return np.exp(np.interp(np.log(T_K), self._log_t, self._log_p))

    def temperature_K(self, p_abs_W: np.ndarray) -> np.ndarray:
        return np.asarray(self._table.temperature_K(np.maximum(p_abs_W, 1e-12)), dtype=np.float64)

    def weights(self, n_eff: float | None = None) -> np.ndarray:
        """Posterior weight of each cell (dropped cells 0); ``n_eff`` other than the estimator's for a calibration study."""
        if n_eff is None:
            lp = np.array([h.log_post if h.alive else -np.inf for h in self.cells])
        else:
            lp = np.array([self._log_post(h, n_eff) if h.alive else -np.inf for h in self.cells])
        w = np.exp(lp - lp.max())
        return w / w.sum()

    def plausible(self, mass: float = 0.999) -> list[Hypothesis]:
        """The live cells that hold ``mass`` of the posterior, most probable first."""
        w = self.weights()
        order = np.argsort(-w)
        out, acc = [], 0.0
        for k in order:
            if w[k] <= 0.0:
                break
            out.append(self.cells[k])
            acc += w[k]
            if acc >= mass:
                break
        return out

    def estimates(self, level: float = 0.9, n_eff: float | None = None) -> dict[str, Estimate]:
        """Mean and central credible interval of every unknown of the prior (``n_eff``: see :meth:`weights`)."""
        w = self.weights(n_eff)
        out: dict[str, Estimate] = {}
        if "payload_ratio" in self._edges:
            out["payload_ratio"] = self._payload_estimate(w, level)
        if self._refl:
            ws = np.zeros(PRIOR_SAMPLES)
            for h, wk in zip(self.cells, w, strict=True):
                if wk > 0.0:
                    inside = self._in_gain_cell(h.edges["loop_gain"])
                    ws[inside] += wk / inside.sum()
            for name in REFLECTANCES:
                if name in self.prior:
                    out[name] = _weighted_interval(name, self._refl[name], ws, level)
        if "absorptance_in_band" in self.prior:
            out["absorptance_in_band"] = self._absorptance_estimate(w, level)
        if "q0_factor" in self.prior and self.q0_m is not None:
            f = self.q0_m / self.setup.scenario.launch.q0_m
            rel = 2.0**-23  # the light time's float32 rounding in the observation
            out["q0_factor"] = Estimate("q0_factor", f, f * (1 - rel), f * (1 + rel), level)
        return out

    def _payload_estimate(self, w: np.ndarray, level: float) -> Estimate:
        """The payload: linear between cell centres, smeared by the thrust's share of the sail's reflectance.

        Between cells the posterior is interpolated linearly (a cell's mass spreads as a triangle over
        its neighbours' centres): a cell centre 0.05 from the truth misfits beta about as much as its
        neighbour, and on tuning seeds a uniform within the winning cell covered the truth in only ~0.8
        of the launches (``benchmarks/estimator_calibration.py``). A cell's simulator has the sail
        reflectance R_c (the mean of its loop-gain cell); a sail of
        reflectance R and payload eta shows the same acceleration as the cell's at payload eta_c when
        ``(1 + eta) / (1 + R) = (1 + eta_c) / (1 + R_c)``, and R ranges over the cell's share of the prior.
        """
        if not self._refl:
            lo = np.array([h.edges["payload_ratio"][0] for h in self.cells])
            hi = np.array([h.edges["payload_ratio"][1] for h in self.cells])
            return _uniform_mixture("payload_ratio", w, lo, hi, level)
        u = self.prior["payload_ratio"]
        rng = np.random.default_rng(1)  # a numerical integration of the posterior, fixed
        xs, ws = [], []
        for h, wk in zip(self.cells, w, strict=True):
            if wk < 1e-6:
                continue
            lo, hi = h.edges["payload_ratio"]
            r_s = self._refl["sail_eff"][self._in_gain_cell(h.edges["loop_gain"])]
            c, half = 0.5 * (lo + hi), hi - lo
            eta_c = rng.triangular(c - half, c, c + half, 256)
            r = rng.choice(r_s, 256)
            xs.append(np.clip((1.0 + eta_c) * (1.0 + r) / (1.0 + h.centre["sail_reflectance_factor"]) - 1.0, u.low, u.high))
            ws.append(np.full(256, wk / 256))
        return _weighted_interval("payload_ratio", np.concatenate(xs), np.concatenate(ws), level)

    def _absorptance_estimate(self, w: np.ndarray, level: float) -> Estimate:
        lo_a, hi_a = math.log(self.a_range[0]), math.log(self.a_range[1])
        grid = np.linspace(lo_a, hi_a, 801)
        cdf = np.zeros_like(grid)
        for h, wk in zip(self.cells, w, strict=True):
            if wk <= 0.0:
                continue
            if h.log_a:
                mu, sd = h.log_a_stats(self.sigma_log_a)
                z = (grid - mu) / sd
                cdf += wk * 0.5 * (1.0 + np.vectorize(math.erf)(z / math.sqrt(2.0)))
            else:
                cdf += wk * (grid - lo_a) / (hi_a - lo_a)
        cdf = np.clip(cdf, 0.0, 1.0)
        cdf = np.maximum.accumulate(cdf)
        tail = 0.5 * (1.0 - level)
        lo, mid, hi = (float(np.exp(np.interp(p, cdf + 1e-12 * np.arange(len(cdf)), grid))) for p in (tail, 0.5, 1 - tail))
        return Estimate("absorptance_in_band", mid, lo, hi, level)


    def neighbours(self, h: Hypothesis, axis: str, direction: int = 0) -> list[Hypothesis]:
        """The cells next to ``h`` along one grid axis (``direction`` +1: above only, -1: below only, 0: both)."""
        lo, hi = h.edges[axis]
        tol = 1e-9 * (self._edges[axis][-1] - self._edges[axis][0])
        out = []
        for c in self.cells:
            # touching along the axis, overlapping along the others (cells of a refinement differ in size)
            if c is h or any(c.edges[k][0] >= h.edges[k][1] - tol or c.edges[k][1] <= h.edges[k][0] + tol
                             for k in h.edges if k != axis):
                continue
            above, below = abs(c.edges[axis][0] - hi) < tol, abs(c.edges[axis][1] - lo) < tol
            if (direction >= 0 and above) or (direction <= 0 and below):
                out.append(c)
        return out

    def _in_gain_cell(self, span: tuple[float, float]) -> np.ndarray:
        g = self._refl["loop_gain"]
        lo, hi = span
        return (g >= lo) & ((g < hi) | (hi >= self._edges["loop_gain"][-1]))


_CONTROL_NAMES = ("power_fraction", "cutoff_ratio", "focus_ratio")


def _split(span: tuple[float, float], n: int) -> list[tuple[float, float]]:
    e = np.linspace(span[0], span[1], n + 1)
    e[0], e[-1] = span  # the parent's own edges, bit for bit (neighbours meet there)
    return list(zip(e[:-1].tolist(), e[1:].tolist(), strict=True))


def _reflectance_samples(prior: dict[str, Unknown]) -> dict[str, np.ndarray]:
    """Draws of the declared prior's reflectance factors and their loop gain (empty when neither is drawn).

    A fixed generator: this integrates the declared prior numerically; it draws nothing of the episode.
    """
    if not any(n in prior for n in REFLECTANCES):
        return {}
    rng = np.random.default_rng(0)
    out = {}
    for n in REFLECTANCES:
        u = prior.get(n)
        out[n] = rng.uniform(u.low, u.high, PRIOR_SAMPLES) if u is not None else np.ones(PRIOR_SAMPLES)
    out["sail_eff"] = np.minimum(out["sail_reflectance_factor"], 1.0)  # R_S <= 1 - A: the env clips the sail
    out["loop_gain"] = out["sail_eff"] * out["ground_reflectance_factor"]
    return out


def _weighted_interval(name: str, x: np.ndarray, w: np.ndarray, level: float) -> Estimate:
    """Mean and central interval of weighted samples."""
    order = np.argsort(x)
    xs, ws = x[order], w[order]
    cdf = np.cumsum(ws) / ws.sum()
    tail = 0.5 * (1.0 - level)
    lo, hi = (float(xs[min(int(np.searchsorted(cdf, p)), len(xs) - 1)]) for p in (tail, 1.0 - tail))
    return Estimate(name, float(np.sum(xs * ws) / ws.sum()), lo, hi, level)


def _uniform_mixture(name: str, w: np.ndarray, lo: np.ndarray, hi: np.ndarray, level: float) -> Estimate:
    """Mean and central interval of a mixture of uniforms on [lo_k, hi_k] with weights w_k."""
    pts = np.unique(np.concatenate([lo, hi]))
    cdf = np.array([float(np.sum(w * np.clip((x - lo) / np.maximum(hi - lo, 1e-300), 0.0, 1.0))) for x in pts])
    tail = 0.5 * (1.0 - level)
    cdf_s = cdf + 1e-12 * np.arange(len(cdf))  # strictly increasing for the inverse
    qlo, qhi = (float(np.interp(p, cdf_s, pts)) for p in (tail, 1.0 - tail))
    mean = float(np.sum(w * 0.5 * (lo + hi)))
    return Estimate(name, mean, qlo, qhi, level)

