"""Plain reference implementation of the MDEP cavity model, in lab (sail) time.

This module is the *independent* check of the fast cavity simulator. It solves
the model of ``model.md`` sections 1-4 and 7 in the most textbook way we could
think of, so that the two codes share as little design as possible:

* the unknowns are q(t) and beta(t) at the sail time t (the lab time at which
  the sail is at q), integrated with **fixed-step classical RK4** (a constant
  step, or a fixed fraction of the round trip 2q(t)/c: prescribed, never
  error-controlled, so halving it measures the solver's own error);
* the beam components are **never stored or interpolated**. The power and
  frequency of component i arriving at time t are recomputed, at every RK
  stage, by walking the delay chain back through the history of q:
  component i at t comes from component i-1 at tau(t) = t - Delta(t), which
  comes from component i-2 at tau(tau(t)), ..., down to component 0, the
  laser light P_L(t_e) F_up(q, w_L) emitted at t_e = s - q(s)/c;
* the history q(t), beta(t) is a piecewise cubic Hermite interpolant of the
  accepted RK nodes, built with q' = c beta and beta' = dbeta/dt (one-sided
  values at the two ends of every step), so it is accurate to O(dt^4);
* the delay Delta(t) solves c Delta = q(t - Delta) + q(t) (``delay="exact"``)
  by safeguarded Newton iteration on that interpolant, or is the seed's
  approximation Delta = 2 q(t) / (c + q'(t)) (``delay="approx"``);
* the solver steps exactly onto every instant where the right-hand side is
  not smooth, so that RK4 keeps its fourth order:
  - the arrival t_i of every component front (c (t_i - t_{i-1}) = q(t_{i-1})
    + q(t_i)), found by Newton iteration on the step length;
  - every instant at which a component switches on or off (cut-off death,
    tolerance drop, mirror band edge, laser off), found by bisection;
  - the *successors* of those instants (the sail times at which the light that
    left the sail at such an instant comes back), because the kink they put in
    beta(t) re-enters the force one round trip later;
  - the sail arrival (t - q(t)/c = b) and the sail departure (t + q(t)/c = b)
    of every ground instant b listed in ``ground_breaks_s`` (laser-power steps,
    M_DE changes), with their successors.
  The RK4 stages at the two ends of a step are evaluated a hair (about 1e-11
  of t) inside the step, so that the one-sided limits are used there. And the
  step's *modes* (which piecewise factors are on or off, which laser segment
  each component's light was emitted in) are recorded at its first stage and
  held at the others: an intermediate RK4 stage state is only an O(h^2)
  prediction and must not cross a switch that the step, by construction, does
  not contain (without this, a cut-off or laser step costs RK4 its order).

The energy ledger of section 7 is integrated alongside the motion: the rates
booked at the sail (absorbed, transmitted, spilled, dropped, work F v, and the
light sent back towards M_DE split into "returned into the cavity" and "lost
at M_DE") are extra components of the RK4 state. At the end the light still
in flight is booked from those integrals and the q history (see
:func:`reference_launch`), and the laser energy is integrated independently
with :func:`scipy.integrate.quad`.

Conventions that ``model.md`` leaves open, and how they are resolved here
(also listed in the report of the module's author):

* A component is *created* when the round-trip gain of its front (its power at
  t_i per unit laser power) is > 0 and >= ``power_tol``. A component that is
  not created becomes a *sink*: whatever light still arrives in it is booked
  as ``dropped_J`` and no further component is created. This assumes that a
  component which arrives with zero gain (below a ground cut-off) never
  revives; it holds for a high-pass M_DE and a sail that never decelerates.
  If it does not hold, the ledger shows it as dropped energy.
* ``power_tol`` drops light *pointwise at the sail*: if P_i(t) < power_tol *
  max(P_L), that light is not used (booked as dropped at rate P_i (1 - beta))
  and everything it would have produced later is zero.
* ``absorbed_J`` books the lab-frame heat A_S D P per unit lab time (section
  7) whatever k. The sail-frame absorbed power of section 6,
  D^(k-1) sum_i A_S P_i, is reported per node (sail layer only).
* Diffraction: P_i(t) includes F_up(q(t), w_i); light that misses the sail,
  (1 - F_up) P_up (1 - beta) per unit time, is ``spilled_sail_J``; at M_DE
  the fraction 1 - F_down(q(tau), w_i) of the returning beam is lost, and
  so is the fraction 1 - R_DE of what is intercepted (``left_ground_J``).
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from mdep_env.core.constants import C_M_S

C = C_M_S

# Layout of the RK4 state vector: the motion and the running ledger integrals.
IQ, IB, IABS, ITRANS, ISPILL, IDROP, IWORK, ILSPILL, ILTHRU, IUP = range(10)
NVAR = 10
"""q [m], beta, absorbed [J], transmitted through the sail [J], spilled at the
sail [J], dropped [J], work F v [J], and three integrals over the departure time
of the light sent back by the sail: lost by diffraction at M_DE [J], lost
through M_DE [J], returned into the cavity by M_DE [J]."""


def doppler(beta: float) -> float:
    """D(beta) = (1 - beta) / (1 + beta), one reflection on the receding sail."""
    return (1.0 - beta) / (1.0 + beta)


@dataclass
class ReferenceResult:
    """Output of :func:`reference_launch`. Arrays are indexed by node.

    Per-node quantities that jump at a node (components, force, absorbed power)
    are evaluated at the node on the branch of the step that starts there (right
    limits: a component arriving at t_i is listed at t_i), except at the last
    node, where the branch of the last step is used (left limits).
    """

    t_s: np.ndarray
    """Sail (lab) times of the nodes, s."""
    q_m: np.ndarray
    """Sail position, m."""
    beta: np.ndarray
    """Sail velocity / c."""
    components: list[list[tuple[float, float]]]
    """Per node, [(P_i [W], omega_i [rad/s]), ...] for every created component
    i = 0, 1, ... that exists at the node (t >= t_i): lab-frame beam power
    (including F_up; 0 once the component died) and lab-frame frequency
    arriving at the sail."""
    arrival_times_s: np.ndarray
    """t_i of the created components, i = 0.. (t_0 = 0)."""
    force_N: np.ndarray
    """Force on the sail at the nodes, N."""
    absorbed_power_sail_W: np.ndarray
    """Sail-frame absorbed power D^(k-1) sum_i A_S P_i at the nodes, W."""
    emitted_J: float
    """Laser energy emitted at the ground from -q0/c to t_final."""
    kinetic_J: float
    """(gamma - 1) M c^2 at t_final."""
    work_J: float
    """Integral of F v dt (equals kinetic_J - initial kinetic energy)."""
    absorbed_J: float
    """Heat deposited in the sail, integral of sum_i A_S D P_i dt."""
    transmitted_J: float
    """Light transmitted through the sail, integral of sum_i (1-R_S-A_S)(1-beta) P_i dt."""
    spilled_sail_J: float
    """Light that missed the sail (diffraction), integral of sum_i (P_up_i - P_i)(1-beta) dt."""
    left_ground_J: float
    """Light that reached M_DE and left the cavity there (spilled by diffraction
    at M_DE, below the cut-off, the 1 - b part of the array)."""
    spilled_ground_J: float
    """Part of left_ground_J lost by diffraction at M_DE (1 - F_down)."""
    dropped_J: float
    """Light discarded by the power tolerance or arriving in a non-created component."""
    in_flight_J: float
    """Energy of the light between M_DE and the sail at t_final."""
    in_flight_laser_J: float
    """Part of in_flight_J: direct laser light not yet at the sail."""
    in_flight_up_J: float
    """Part of in_flight_J: light reflected by M_DE, not yet at the sail."""
    in_flight_down_J: float
    """Part of in_flight_J: light reflected by the sail, not yet at M_DE."""
    ledger_residual_J: float
    """emitted - (kinetic + absorbed + transmitted + spilled_sail + left_ground
    + dropped + in_flight); ~0 with k = 2 and the exact delay, ~ -kinetic with k = 1
    and ideal mirrors."""
    n_created: int
    """Number of components created (ever carried power)."""
    n_alive: int
    """Components carrying power at the sail at t_final (left limit)."""
    sink_front_s: float
    """Arrival time of the first front that was not created (nan if none arrived)."""
    event_times_s: np.ndarray
    """Sail times at which some component switched on or off (located by bisection)."""
    n_steps: int
    """Accepted RK4 steps."""
    n_evaluations: int
    """Right-hand-side evaluations (including retaken steps and probes)."""
    runtime_s: float
    components_at: Callable[[float], list[tuple[float, float]]] = field(repr=False)
    """components_at(t) -> [(P_i, omega_i), ...] at any sail time 0 <= t <= t_final,
    recomputed by the delay chain on the final history."""


# --------------------------------------------------------------------------
# Cubic Hermite interpolation
# --------------------------------------------------------------------------


def _hermite(t0: float, t1: float, y0, y1, d0, d1, t: float):
    """Value and derivative at t of the cubic with values y and slopes d at t0, t1."""
    h = t1 - t0
    s = (t - t0) / h
    s2 = s * s
    h00 = (1.0 + 2.0 * s) * (1.0 - s) ** 2
    h10 = s * (1.0 - s) ** 2
    h01 = s2 * (3.0 - 2.0 * s)
    h11 = s2 * (s - 1.0)
    value = h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1
    g00 = 6.0 * s2 - 6.0 * s
    g10 = 3.0 * s2 - 4.0 * s + 1.0
    g11 = 3.0 * s2 - 2.0 * s
    slope = g00 * (y0 - y1) / h + g10 * d0 + g11 * d1
    return value, slope


class _History:
    """Accepted nodes (t_n, y_n) and, per step, the one-sided slopes at both ends."""

    def __init__(self, t0: float, y0: np.ndarray) -> None:
        cap = 1024
        self.t = np.empty(cap)
        self.y = np.empty((cap, NVAR))
        self.d_start = np.empty((cap, NVAR))  # slope at t_n, right limit (interval n)
        self.d_end = np.empty((cap, NVAR))  # slope at t_{n+1}, left limit (interval n)
        self.t[0] = t0
        self.y[0] = y0
        self.n = 1
        # the same history as plain floats for the hot q_beta lookups: node times, and per
        # interval (t0, t1, q0, q1, q'0, q'1, beta0, beta1, beta'0, beta'1)
        self.t_list = [float(t0)]
        self.motion: list[tuple[float, ...]] = []

    def append(self, t1: float, y1: np.ndarray, d_start: np.ndarray, d_end: np.ndarray) -> None:
        if self.n == len(self.t):
            grow = len(self.t)
            self.t = np.concatenate([self.t, np.empty(grow)])
            self.y = np.concatenate([self.y, np.empty((grow, NVAR))])
            self.d_start = np.concatenate([self.d_start, np.empty((grow, NVAR))])
            self.d_end = np.concatenate([self.d_end, np.empty((grow, NVAR))])
        i = self.n - 1
        self.d_start[i] = d_start
        self.d_end[i] = d_end
        self.t[i + 1] = t1
        self.y[i + 1] = y1
        self.n += 1
        y0 = self.y[i]
        self.motion.append((float(self.t[i]), float(t1), float(y0[IQ]), float(y1[IQ]), float(d_start[IQ]),
                            float(d_end[IQ]), float(y0[IB]), float(y1[IB]), float(d_start[IB]),
                            float(d_end[IB])))
        self.t_list.append(float(t1))

    @property
    def t_end(self) -> float:
        return float(self.t[self.n - 1])

    def _interval(self, tau: float) -> int:
        n = self.n
        if tau > self.t[n - 1] * (1.0 + 1e-15) + 1e-300 or tau < self.t[0]:
            raise ValueError(f"history queried at t = {tau!r} outside [{self.t[0]}, {self.t[n - 1]}]")
        i = int(np.searchsorted(self.t[:n], tau, side="right")) - 1
        return min(max(i, 0), n - 2)

    def column(self, tau: float, col: int) -> tuple[float, float]:
        """Value and slope of state column col at time tau."""
        if self.n == 1:
            return float(self.y[0, col]), float("nan")
        i = self._interval(tau)
        return _hermite(
            float(self.t[i]), float(self.t[i + 1]),
            float(self.y[i, col]), float(self.y[i + 1, col]),
            float(self.d_start[i, col]), float(self.d_end[i, col]), tau,
        )

    def q_beta(self, tau: float) -> tuple[float, float, float]:
        """q(tau), q'(tau) from the q interpolant, and beta(tau) from the beta interpolant."""
        if self.n == 1:
            return float(self.y[0, IQ]), C * float(self.y[0, IB]), float(self.y[0, IB])
        tl = self.t_list
        if tau > tl[-1] * (1.0 + 1e-15) + 1e-300 or tau < tl[0]:
            raise ValueError(f"history queried at t = {tau!r} outside [{tl[0]}, {tl[-1]}]")
        i = min(max(bisect.bisect_right(tl, tau) - 1, 0), len(tl) - 2)
        t0, t1, q0, q1, dq0, dq1, b0, b1, db0, db1 = self.motion[i]
        q, dq = _hermite(t0, t1, q0, q1, dq0, dq1, tau)
        b, _ = _hermite(t0, t1, b0, b1, db0, db1, tau)
        return q, dq, b


# --------------------------------------------------------------------------
# Right-hand side: the delay chain
# --------------------------------------------------------------------------


@dataclass
class _Component:
    index: int
    omega: float  # lab-frame frequency arriving at the sail
    P_up: float  # beam power arriving (before F_up)
    P: float  # beam power hitting the sail (after F_up); 0 if dropped upstream
    gain: float  # P / P_L(t_e): round-trip gain of this light
    dropped: bool  # light discarded at this arrival (tolerance or sink)


@dataclass
class _Evaluation:
    deriv: np.ndarray
    comps: list[_Component]
    force: float
    absorbed_sail: float
    indicator: tuple


@dataclass
class _Trial:
    """An RK4 step from (t, y0) to (t + h, y1), with its first-stage and end evaluations."""

    t: float
    h: float
    y0: np.ndarray
    y1: np.ndarray
    e1: _Evaluation  # at t (+ a hair): slopes at the start, the step's indicator
    e_end: _Evaluation  # at t + h (- a hair), state y1: slopes at the end, raw indicator
    modes: dict  # branches of the piecewise factors, recorded by e1

    def q_beta(self, tt: float) -> tuple[float, float]:
        """Dense output of the step (cubic Hermite): q(tt), beta(tt)."""
        args = (self.t, self.t + self.h)
        q, _ = _hermite(*args, self.y0[IQ], self.y1[IQ], self.e1.deriv[IQ], self.e_end.deriv[IQ], tt)
        b, _ = _hermite(*args, self.y0[IB], self.y1[IB], self.e1.deriv[IB], self.e_end.deriv[IB], tt)
        return q, b


@dataclass
class _Front:
    """An instant where the right-hand side is not smooth, defined by g(t) = 0 (g increasing).

    kind "succ": c(t - base) = q_base + q(t) (exact) or t - base = 2q/(c(1+beta))
    (approx): light that left the sail at base comes back. kind "ground_arr":
    t - q(t)/c = base. kind "ground_dep": t + q(t)/c = base.
    """

    kind: str
    base: float
    q_base: float = 0.0
    level: int = 0  # light that left/arrived at the origin event `level` round trips ago
    creates: int = -1  # for the arrival front of component i: i, else -1
    fading: int = 0  # successive levels at which no component >= level carried light


def _sail_on(v: tuple[float, float]) -> tuple[bool, bool]:
    """The branch of the sail's (R_S, A_S): which of them is non-zero."""
    return (v[0] > 0.0, v[1] > 0.0)


class _Branches:
    """The piecewise factors of one evaluation: their raw branches, recorded or held (see :meth:`_Solver.evaluate`)."""

    def __init__(self, record: dict | None, frozen: dict | None, solver: _Solver) -> None:
        self.record, self.frozen, self.solver = record, frozen, solver
        self.raw: list = []

    def factor(self, key, func, *args, on_of=lambda v: v > 0.0):
        val = func(*args)
        on = on_of(val)
        self.raw.append(on)
        if self.record is not None:
            self.record[key] = (args, on)
        elif self.frozen is not None:
            rec = self.frozen.get(key)
            if rec is not None and rec[1] != on:
                val = func(*rec[0])
        return val

    def decide(self, key, value: bool) -> bool:
        self.raw.append(value)
        if self.record is not None:
            self.record[key] = (None, value)
        elif self.frozen is not None and key in self.frozen:
            return self.frozen[key][1]
        return value

    def ground_time(self, key, x: float, position: int) -> float:
        if self.frozen is not None and self.solver.breaks and key in self.frozen:
            return self.solver.clamp_ground_time(x, self.frozen[key][0][position])
        return x


class _Solver:
    def __init__(self, *, mass_kg, q0_m, beta0, t_final_s, omega_L_rad_s, laser_power_W, sail_RA,
                 ground_R, f_up, f_down, k, delay, dt_s, round_trip_fraction, power_tol, ground_breaks_s,
                 laser_power_max_W) -> None:
        if delay not in ("exact", "approx"):
            raise ValueError("delay must be 'exact' or 'approx'")
        if not (dt_s > 0 and t_final_s > 0 and q0_m > 0 and mass_kg > 0):
            raise ValueError("dt_s, t_final_s, q0_m and mass_kg must be > 0")
        if round_trip_fraction is not None and not 0.0 < round_trip_fraction <= 0.5:
            raise ValueError(f"round_trip_fraction = {round_trip_fraction!r} is out of range; allowed (0, 0.5]")
        first = dt_s if round_trip_fraction is None else min(dt_s, round_trip_fraction * 2.0 * q0_m / C)
        if first >= 2.0 * q0_m / C:
            raise ValueError("dt_s must be shorter than the first round trip 2 q0 / c")
        self.M = float(mass_kg)
        self.q0 = float(q0_m)
        self.beta0 = float(beta0)
        self.T = float(t_final_s)
        self.wL = float(omega_L_rad_s)
        self.P_L = laser_power_W
        self.sail_RA = sail_RA
        self.ground_R = ground_R
        self.f_up = f_up
        self.f_down = f_down
        self.k = k
        self.exact = delay == "exact"
        self.dt = float(dt_s)
        self.rtf = round_trip_fraction
        self.scale = float(first)  # time scale of the tolerances: the first step, s
        self.power_tol = float(power_tol)
        self.breaks = sorted(float(b) for b in ground_breaks_s)
        if power_tol > 0:
            if laser_power_max_W is None:
                grid = list(np.linspace(-self.q0 / C, self.T, 4097)) + self.breaks
                laser_power_max_W = max(float(laser_power_W(te)) for te in grid)
            self.P_thr = power_tol * float(laser_power_max_W)
        else:
            self.P_thr = 0.0
        y0 = np.zeros(NVAR)
        y0[IQ] = self.q0
        y0[IB] = self.beta0
        self.hist = _History(0.0, y0)
        self.n_created = 0
        self.sink = False  # True once a front arrived that was not created
        self.n_evals = 0

    # ---------------------------------------------------------------- delay
    def tau(self, s: float, q_s: float, beta_s: float) -> float | None:
        """Departure time tau(s) of the light arriving at s after a round trip; None if < 0."""
        # A front is located to ~1e-15 relative: a component standing on its own front
        # (tau = -1e-16) is taken to exist.
        tol = 1e-13 * max(abs(s), self.scale)
        if not self.exact:
            tau = s - 2.0 * q_s / (C * (1.0 + beta_s))
            return max(tau, 0.0) if tau >= -tol else None
        hist = self.hist
        # G(tau) = c (s - tau) - q(tau) - q_s is strictly decreasing in tau.
        q_lo, _, _ = hist.q_beta(0.0)
        G_lo = C * s - q_lo - q_s
        if G_lo <= 0.0:
            return 0.0 if G_lo >= -C * tol else None
        lo, hi = 0.0, min(s, hist.t_end)
        q_hi, _, _ = hist.q_beta(hi)
        if C * (s - hi) - q_hi - q_s > 0.0:
            raise ValueError("dt_s too large: the round trip is shorter than the step")
        x = min(max(s - 2.0 * q_s / (C * (1.0 + beta_s)), lo), hi)
        for _ in range(100):
            qx, dqx, _ = hist.q_beta(x)
            G = C * (s - x) - qx - q_s
            if G > 0.0:
                lo = x
            else:
                hi = x
            x_new = x + G / (C + dqx)
            if not (lo <= x_new <= hi):
                x_new = 0.5 * (lo + hi)
            if abs(x_new - x) <= 1e-15 * abs(s) or hi - lo <= 1e-15 * abs(s):
                return x_new
            x = x_new
        return x

    # ------------------------------------------------------------ evaluation
    def n_eval(self) -> int:
        return self.n_created + (1 if self.sink else 0)

    def clamp_ground_time(self, x: float, x_ref: float) -> float:
        """Keep ground time x in the segment between ground breaks that contains x_ref."""
        i = bisect.bisect_right(self.breaks, x_ref)
        if i > 0 and x < self.breaks[i - 1]:
            return self.breaks[i - 1]
        if i < len(self.breaks) and x >= self.breaks[i]:
            return math.nextafter(self.breaks[i], -math.inf)
        return x

    def evaluate(self, t: float, q: float, beta: float, n_eval: int | None = None,
                 record: dict | None = None, frozen: dict | None = None) -> _Evaluation:
        """All rates at sail time t with sail state (q, beta); components 0..n_eval-1.

        Piecewise factors (laser, mirrors, diffraction, tolerance drops) go through
        :class:`_Branches`. With ``record`` the branch (on/off) and argument of each
        is stored: that is done at the first stage of a step, and defines the step's *modes*.
        With ``frozen`` (the other stages of the step), a factor found on the other branch
        than recorded is evaluated at its recorded argument, a drop decision is the
        recorded one, and ground times stay between the same ground breaks: an RK4 stage
        state is only an O(h^2) prediction and must not cross a switch that the step, by
        construction, does not contain. ``indicator`` is always the raw (unheld) state.
        """
        self.n_evals += 1
        t, q, beta = float(t), float(q), float(beta)
        if n_eval is None:
            n_eval = self.n_eval()
        branches = _Branches(record, frozen, self)
        s_list, q_list, b_list = self._chain(t, q, beta, n_eval)
        D_list = [doppler(b) for b in b_list]
        sink_index = self.n_created if self.sink else -1
        comps = [self._component(j, s_list, q_list, D_list, sink_index, branches) for j in range(len(s_list))]
        deriv, force, absorbed_sail = self._rates(t, q, beta, D_list[0], comps, branches)
        return _Evaluation(deriv, comps, force, D_list[0] ** (self.k - 1) * absorbed_sail, tuple(branches.raw))

    def _chain(self, t: float, q: float, beta: float, n_eval: int) -> tuple[list[float], list[float], list[float]]:
        """Backward chain of times s_0 = t, s_l = tau(s_{l-1}) and the sail's q, beta there; component j uses s_0..s_j."""
        s_list, q_list, b_list = [t], [q], [beta]
        while len(s_list) < n_eval:
            tau = self.tau(s_list[-1], q_list[-1], b_list[-1])
            if tau is None:
                break
            qt, _, bt = self.hist.q_beta(tau)
            s_list.append(tau)
            q_list.append(qt)
            b_list.append(bt)
        return s_list, q_list, b_list

    def _component(self, j: int, s_list: list[float], q_list: list[float], D_list: list[float], sink_index: int,
                   br: _Branches) -> _Component:
        """Component j at s_0: laser light that arrived at s_j, followed through j reflections on the sail and j on M_DE."""
        t_e = br.ground_time(("PL", j), s_list[j] - q_list[j] / C, 0)
        PL = float(br.factor(("PL", j), self.P_L, t_e))
        w = self.wL
        gain_up = 1.0  # gain of the beam arriving at the current level, before F_up
        alive = True  # False once this light was dropped, or a factor was zero, upstream
        dropped = False
        gain = 0.0
        for level in range(j, -1, -1):
            idx = j - level  # component index of this light at s_level
            if alive:
                t_g = br.ground_time(("FU", j, level), s_list[level] - q_list[level] / C, 2)
                gain = gain_up * br.factor(("FU", j, level), self.f_up, q_list[level], w, t_g)
                dropped = br.decide(("drop", j, level),
                                    idx == sink_index or (self.P_thr > 0.0 and PL * gain < self.P_thr))
            if level == 0:
                break
            # Reflection on the sail at s_level, then on M_DE at t_m.
            D = D_list[level]
            w_in = w
            w = D * w
            if alive and not dropped:  # a dropped light was booked when it arrived there
                R_S, _ = br.factor(("RS", j, level), self.sail_RA, math.sqrt(D) * w_in, on_of=_sail_on)
                F_dn = br.factor(("FD", j, level), self.f_down, q_list[level], w)
                t_m = br.ground_time(("RDE", j, level), s_list[level] + q_list[level] / C, 1)
                R_DE = br.factor(("RDE", j, level), self.ground_R, w, t_m)
                gain_up = gain * R_S * D**self.k * F_dn * R_DE
                alive = gain_up > 0.0
            else:
                alive = False
        if alive:
            return _Component(j, w, PL * gain_up, PL * gain, gain, dropped)
        return _Component(j, w, 0.0, 0.0, 0.0, False)

    def _rates(self, t: float, q: float, beta: float, D: float, comps: list[_Component],
               br: _Branches) -> tuple[np.ndarray, float, float]:
        """The rates at the sail (the state's derivative), the force (N) and sum_i A_S P_i (W)."""
        sqD = math.sqrt(D)
        force_sum = absorbed = absorbed_sail = trans = spill = drop = 0.0
        l_spill = l_thru = up = 0.0
        for comp in comps:
            j = comp.index
            spill += (comp.P_up - comp.P) * (1.0 - beta)
            if comp.dropped:
                drop += comp.P * (1.0 - beta)
                continue
            if comp.P == 0.0:
                continue
            R_S, A_S = br.factor(("RSA", j), self.sail_RA, sqD * comp.omega, on_of=_sail_on)
            force_sum += (2.0 * R_S + A_S) * comp.P
            absorbed += A_S * D * comp.P
            absorbed_sail += A_S * comp.P
            trans += (1.0 - R_S - A_S) * (1.0 - beta) * comp.P
            P_down = R_S * D**self.k * comp.P
            w_next = D * comp.omega
            F_dn = br.factor(("FD0", j), self.f_down, q, w_next)
            t_m = br.ground_time(("RDE0", j), t + q / C, 1)
            R_DE = br.factor(("RDE0", j), self.ground_R, w_next, t_m)
            l_spill += P_down * (1.0 - F_dn) * (1.0 + beta)
            l_thru += P_down * F_dn * (1.0 - R_DE) * (1.0 + beta)
            up += P_down * F_dn * R_DE * (1.0 + beta)
        force = D / C * force_sum

        deriv = np.empty(NVAR)
        deriv[IQ] = C * beta
        deriv[IB] = (1.0 - beta * beta) ** 1.5 * force / (self.M * C)
        deriv[IABS] = absorbed
        deriv[ITRANS] = trans
        deriv[ISPILL] = spill
        deriv[IDROP] = drop
        deriv[IWORK] = force * C * beta
        deriv[ILSPILL] = l_spill
        deriv[ILTHRU] = l_thru
        deriv[IUP] = up
        return deriv, force, absorbed_sail

    # ------------------------------------------------------------------ RK4
    def nominal_step(self, q: float) -> float:
        """The prescribed step at sail distance q: dt_s, or a fixed fraction of the round trip 2q/c."""
        if self.rtf is None:
            return self.dt
        return min(self.dt, self.rtf * 2.0 * q / C)

    def offset(self, t: float, h: float) -> float:
        """How far inside a step its end stages are evaluated (one-sided limits)."""
        return min(1e-11 * max(abs(t), self.scale), 0.25 * h)

    def step(self, t: float, y: np.ndarray, h: float, start_offset: float) -> _Trial:
        """One classical RK4 step from (t, y) over h."""
        eps = self.offset(t, h)
        modes: dict = {}
        e1 = self.evaluate(t + max(eps, start_offset), y[IQ], y[IB], record=modes)
        k1 = e1.deriv
        y2 = y + 0.5 * h * k1
        k2 = self.evaluate(t + 0.5 * h, y2[IQ], y2[IB], frozen=modes).deriv
        y3 = y + 0.5 * h * k2
        k3 = self.evaluate(t + 0.5 * h, y3[IQ], y3[IB], frozen=modes).deriv
        y4 = y + h * k3
        k4 = self.evaluate(t + h - eps, y4[IQ], y4[IB], frozen=modes).deriv
        y1 = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        # At the accepted end state: the slope (left limit, same modes) for the history,
        # and the raw indicator, which tells whether a switch happened inside the step.
        e_end = self.evaluate(t + h - eps, y1[IQ], y1[IB], frozen=modes)
        return _Trial(t, h, y, y1, e1, e_end, modes)

    # --------------------------------------------------------------- fronts
    def g_front(self, f: _Front, t: float, q: float, beta: float) -> tuple[float, float]:
        """Front function g(t) (in seconds) and a slope estimate dg/dt."""
        if f.kind == "succ":
            if self.exact:
                return (t - f.base) - (f.q_base + q) / C, 1.0 - beta
            return (t - f.base) - 2.0 * q / (C * (1.0 + beta)), (1.0 - beta) / (1.0 + beta)
        if f.kind == "ground_arr":
            return t - q / C - f.base, 1.0 - beta
        return t + q / C - f.base, 1.0 + beta  # ground_dep

    def g_front_newton(self, f: _Front, t: float, y: np.ndarray, a: float) -> tuple[float, float]:
        g, dg = self.g_front(f, t, y[IQ], y[IB])
        if f.kind == "succ" and not self.exact:
            q, beta = y[IQ], y[IB]
            dg = 1.0 - 2.0 * beta / (1.0 + beta) + 2.0 * q * a / (C * (1.0 + beta) ** 2)
        return g, dg


def reference_launch(
    *,
    mass_kg: float,
    q0_m: float,
    t_final_s: float,
    omega_L_rad_s: float,
    laser_power_W: Callable[[float], float],
    sail_RA: Callable[[float], tuple[float, float]],
    ground_R: Callable[[float, float], float],
    f_up: Callable[[float, float, float], float] = lambda q, w, t_g: 1.0,
    f_down: Callable[[float, float], float] = lambda q, w: 1.0,
    k: int = 2,
    delay: str = "exact",
    dt_s: float,
    round_trip_fraction: float | None = None,
    power_tol: float = 0.0,
    beta0: float = 0.0,
    ground_breaks_s: Sequence[float] = (),
    laser_power_max_W: float | None = None,
) -> ReferenceResult:
    """Integrate the MDEP launch of model.md sections 1-3 and book the ledger of section 7.

    Parameters (SI units)
    ----------
    mass_kg : total mass M.
    q0_m : sail position at t = 0, when the first laser light arrives.
    t_final_s : end of the simulation (sail time).
    omega_L_rad_s : laser angular frequency w_L.
    laser_power_W : P_L(t_e), laser power emitted at ground time t_e >= -q0/c.
    sail_RA : (R_S, A_S) of the sail at a sail-frame angular frequency.
    ground_R : R_DE(omega_lab, t_m) of M_DE, fill factor b included (0 for DEP).
    f_up : diffraction fraction F_up(q, omega, t_g) of light that left x = 0 at ground time
        t_g (the emitter's focus is set then) and meets the sail at distance q.
    f_down : diffraction fraction F_down(q, omega) of light the sail reflects at distance q.
    k : power exponent of the reflection on the sail (2 "einstein", 1 "seed").
    delay : "exact" (c Delta = q(t - Delta) + q(t)) or "approx" (Delta = 2q/(c + q')).
    dt_s : RK4 step; must be shorter than the shortest round trip.
    round_trip_fraction : if given, the step at sail distance q is
        min(dt_s, round_trip_fraction * 2 q / c): a prescribed (not error-controlled)
        step that grows with the round trip; halving it halves every step.
    power_tol : light with P_i < power_tol * max P_L is dropped (booked), and a
        component whose front gain is below power_tol is not created.
    beta0 : initial velocity (the sail is force-free before t = 0).
    ground_breaks_s : ground times where P_L or R_DE jump; the solver steps onto
        their arrivals at the sail (keeps RK4's order with a laser schedule).
    laser_power_max_W : reference for power_tol; default: max of P_L sampled on
        4097 emission times.

    Method: see the module docstring. The ledger at t_final = T: the sail-side
    integrals (absorbed, transmitted, spilled, dropped, work) come from the RK4
    state; the light the sail sent back at tau is booked by its departure time
    (lost at M_DE, returned by M_DE), and at T split by the geometry of the q
    history: with tau* + q(tau*)/c = T (light that left after tau* is still going
    down) and tau** + q(tau**)/c = T - q(T)/c (light returned by M_DE after it
    is still going up), in flight = int_{T-q(T)/c}^T P_L dt_e (laser light)
    + [returned(tau*) - returned(tau**)] + [sent back(T) - sent back(tau*)], and
    left_ground = lost at M_DE(tau*). emitted = int_{-q0/c}^T P_L dt_e by quad.
    """
    wall = time.perf_counter()
    s = _Solver(mass_kg=mass_kg, q0_m=q0_m, beta0=beta0, t_final_s=t_final_s, omega_L_rad_s=omega_L_rad_s,
                laser_power_W=laser_power_W, sail_RA=sail_RA, ground_R=ground_R, f_up=f_up, f_down=f_down,
                k=k, delay=delay, dt_s=dt_s, round_trip_fraction=round_trip_fraction, power_tol=power_tol,
                ground_breaks_s=ground_breaks_s, laser_power_max_W=laser_power_max_W)
    march = _March(s)
    march.run()
    ledger = _ledger(s, march.y)
    n = s.hist.n
    return ReferenceResult(
        t_s=s.hist.t[:n].copy(),
        q_m=s.hist.y[:n, IQ].copy(),
        beta=s.hist.y[:n, IB].copy(),
        components=march.node_comps,
        arrival_times_s=np.array(march.arrival_times[: s.n_created]),
        force_N=np.array(march.node_force),
        absorbed_power_sail_W=np.array(march.node_abs),
        **ledger,
        n_created=s.n_created,
        n_alive=sum(1 for P, _ in march.node_comps[-1] if P > 0.0),
        sink_front_s=march.sink_front[0] if march.sink_front else float("nan"),
        event_times_s=np.array(march.event_times),
        n_steps=march.n_steps,
        n_evaluations=s.n_evals,
        runtime_s=time.perf_counter() - wall,
        components_at=_components_at(s),
    )


class _March:
    """The march of :func:`reference_launch` from t = 0 to t_final: RK4 steps that land on every
    front (where the right-hand side is not smooth) and stop at every switch, and the outputs at the nodes."""

    def __init__(self, s: _Solver) -> None:
        self.s = s
        self.t = 0.0
        self.y = s.hist.y[0].copy()
        self.arrival_times = [0.0]
        self.fronts: list[_Front] = []
        self.event_times: list[float] = []
        self.sink_front: list[float] = []
        self.node_comps: list[list[tuple[float, float]]] = []
        self.node_force: list[float] = []
        self.node_abs: list[float] = []
        self.n_steps = 0
        self.start_offset = 0.0
        self.last_modes: dict | None = None

    def run(self) -> None:
        """March to t_final; the outputs at the last node are left limits (the branch of the last step)."""
        s, T = self.s, self.s.T
        self._start()
        while T - self.t > 1e-13 * T:
            # Fronts that the current node already stands on.
            for f in [f for f in self.fronts if self._reached(f, self.t, self.y)]:
                self.fronts.remove(f)
                self._process_front(f, self.t, self.y)
            trial = s.step(self.t, self.y, min(s.nominal_step(float(self.y[IQ])), T - self.t), self.start_offset)
            trial, landing = self._land_on_front(trial)
            trial, switched = self._stop_at_switch(trial)
            self._accept(trial, None if switched else landing, switched)
        last_eval = s.evaluate(self.t, self.y[IQ], self.y[IB], frozen=self.last_modes)
        self._book_node(last_eval)

    def _start(self) -> None:
        """Component 0 is created at t = 0 if the laser light reaches the sail at all; the fronts of the ground breaks."""
        s, y = self.s, self.y
        e0 = s.evaluate(s.offset(0.0, s.scale), y[IQ], y[IB], n_eval=1)
        if e0.comps and e0.comps[0].gain > 0.0:
            s.n_created = 1
        else:
            s.sink = True
        if s.n_created == 1:
            self.fronts.append(_Front("succ", 0.0, s.q0, level=1, creates=1))
        for b in s.breaks:
            if b > -s.q0 / C:
                self.fronts.append(_Front("ground_arr", b, level=0))
            if b > s.q0 / C:
                self.fronts.append(_Front("ground_dep", b, level=0))

    def _reached(self, f: _Front, t_now: float, y_now: np.ndarray) -> bool:
        g, dg = self.s.g_front(f, t_now, y_now[IQ], y_now[IB])
        return g >= -1e-14 * max(abs(t_now), self.s.scale) * max(dg, 1e-300)

    def _process_front(self, f: _Front, t_now: float, y_now: np.ndarray) -> None:
        """Book that the solver stands on front f; schedule what follows from it."""
        s = self.s
        if f.creates >= 0:
            i = f.creates
            e = s.evaluate(t_now + s.offset(t_now, s.scale), y_now[IQ], y_now[IB], n_eval=i + 1)
            comp = e.comps[i] if len(e.comps) > i else None
            if comp is not None and comp.gain > 0.0 and comp.gain >= s.power_tol:
                s.n_created = i + 1
                self.arrival_times.append(t_now)
                self.fronts.append(_Front("succ", t_now, y_now[IQ], level=1, creates=i + 1))
                return
            # Not created: component i becomes the sink and the arrival chain ends. The kink
            # that the arrival of component i-1 put into beta keeps coming back, at level 2, 3, ...
            s.sink = True
            self.sink_front.append(t_now)
            self._process_front(_Front("succ", t_now, y_now[IQ], level=1), t_now, y_now)
            return
        if f.kind == "ground_dep":
            return  # only the ledger rates jump there; nothing comes back from it
        # The jump that the origin event put into component 0 (or into every component) is carried
        # by components j >= level at t_now; the force jumps there, so beta has a kink, which makes
        # the force kink one round trip later, its second derivative jump the trip after, and so
        # on. RK4 keeps its order if it steps onto the jumps of F, F' and F'': the chain goes on
        # for two levels after the last one at which a component j >= level carried light (with
        # one level only, a laser step costs ~1e-8 in Delta v; see docs/verification.md). Once
        # no component will be created (dead components are assumed to stay dead, as for
        # creation) a chain that has faded for three levels is dropped.
        fading = 0
        if s.sink:
            e = s.evaluate(t_now + s.offset(t_now, s.scale), y_now[IQ], y_now[IB])
            carried = any(c_.P_up > 0.0 for c_ in e.comps if c_.index >= f.level)
            fading = 0 if carried else f.fading + 1
            if fading > 2:
                return
        self.fronts.append(_Front("succ", t_now, y_now[IQ], level=f.level + 1, fading=fading))

    def _land_on_front(self, trial: _Trial) -> tuple[_Trial, _Front | None]:
        """The earliest front inside the trial step: land on it by Newton on the step length."""
        s, t, y = self.s, self.t, self.y
        landing: _Front | None = None
        t_hit = t + trial.h
        for f in self.fronts:
            if s.g_front(f, t + trial.h, trial.y1[IQ], trial.y1[IB])[0] < 0.0:
                continue  # not reached within this step

            def g_dense(tt, f=f, trial=trial):
                return s.g_front(f, tt, *trial.q_beta(tt))[0]

            root = brentq(g_dense, t, t + trial.h, xtol=1e-15 * max(abs(t), trial.h), rtol=1e-15)
            if root < t_hit or landing is None:
                t_hit, landing = root, f
        if landing is not None:
            t_star = t_hit
            for _ in range(30):
                trial = s.step(t, y, t_star - t, self.start_offset)
                g, dg = s.g_front_newton(landing, t_star, trial.y1, trial.e_end.deriv[IB])
                if abs(g / dg) <= 2e-15 * abs(t_star):
                    break
                t_star = t_star - g / dg
        return trial, landing

    def _stop_at_switch(self, trial: _Trial) -> tuple[_Trial, bool]:
        """A component switching on or off inside the step: locate it by bisection, stop there."""
        s, t, y = self.s, self.t, self.y
        switched = False
        for _ in range(8):
            ind_start = trial.e1.indicator
            if trial.e_end.indicator == ind_start:
                break
            eps = s.offset(t, trial.h)
            lo, hi = t + max(eps, self.start_offset), t + trial.h - eps
            if hi - lo <= 4.0 * eps:
                break
            while hi - lo > 2.0 * eps:
                mid = 0.5 * (lo + hi)
                if s.evaluate(mid, *trial.q_beta(mid)).indicator == ind_start:
                    lo = mid
                else:
                    hi = mid
            # the end stages, at t + h - eps = lo, still see the old state
            trial = s.step(t, y, lo + eps - t, self.start_offset)
            switched = True
        return trial, switched

    def _book_node(self, e: _Evaluation) -> None:
        self.node_comps.append([(c_.P, c_.omega) for c_ in e.comps if c_.index < self.s.n_created])
        self.node_force.append(e.force)
        self.node_abs.append(e.absorbed_sail)

    def _accept(self, trial: _Trial, landing: _Front | None, switched: bool) -> None:
        """Accept the step; the outputs at the node t itself, on the branch the step took."""
        s = self.s
        e_node = s.evaluate(self.t, self.y[IQ], self.y[IB], frozen=trial.modes)
        s.hist.append(self.t + trial.h, trial.y1, trial.e1.deriv, trial.e_end.deriv)
        self._book_node(e_node)
        self.n_steps += 1
        self.t = self.t + trial.h
        self.y = trial.y1
        self.start_offset = 0.0
        if switched:
            self.start_offset = 3.0 * s.offset(self.t, s.scale)
            # A retaken step can stop a hair (~1e-9 s) before the switch, which is then found
            # again: one event, and one chain of successors, per switch.
            if not self.event_times or self.t - self.event_times[-1] > 1e-6 * s.scale:
                self.event_times.append(self.t)
                self.fronts.append(_Front("succ", self.t, self.y[IQ], level=1))
        elif landing is not None:
            self.fronts.remove(landing)
            self._process_front(landing, self.t, self.y)
        self.last_modes = trial.modes


def _ledger(s: _Solver, y_T: np.ndarray) -> dict[str, float]:
    """The energy ledger at t_final (J), the ReferenceResult fields of the same names (see :func:`reference_launch`)."""
    T, hist = s.T, s.hist
    q_T = float(y_T[IQ])
    pts = [b for b in s.breaks if -s.q0 / C < b < T]
    emitted = _integrate(s.P_L, -s.q0 / C, T, pts)
    in_flight_laser = _integrate(s.P_L, T - q_T / C, T, pts)

    def departure_time(t_ground: float) -> float:
        """Sail time tau whose light reaches M_DE at t_ground (tau + q(tau)/c = t_ground), >= 0."""
        if t_ground <= s.q0 / C:
            return 0.0
        return brentq(lambda tau: tau + hist.q_beta(tau)[0] / C - t_ground, 0.0, T,
                      xtol=1e-15 * T, rtol=1e-15)

    tau_star = departure_time(T)  # light that left after tau_star has not reached M_DE
    tau_2star = departure_time(T - q_T / C)  # M_DE light reflected after tau_2star is not at the sail

    def integral(col: int, tau: float) -> float:
        return hist.column(tau, col)[0]

    sent_back = y_T[ILSPILL] + y_T[ILTHRU] + y_T[IUP]
    in_flight_down = sent_back - (integral(ILSPILL, tau_star) + integral(ILTHRU, tau_star)
                                  + integral(IUP, tau_star))
    in_flight_up = integral(IUP, tau_star) - integral(IUP, tau_2star)
    spilled_ground = integral(ILSPILL, tau_star)
    left_ground = spilled_ground + integral(ILTHRU, tau_star)
    in_flight = in_flight_laser + in_flight_up + in_flight_down

    def gamma_minus_1(beta: float) -> float:  # beta^2 / (s (1 + s)): 1/s - 1 cancels to ~eps M c^2
        s_b = math.sqrt(1.0 - beta * beta)
        return beta * beta / (s_b * (1.0 + s_b))

    kinetic = gamma_minus_1(y_T[IB]) * s.M * C**2
    kinetic0 = gamma_minus_1(s.beta0) * s.M * C**2
    booked = (kinetic - kinetic0 + y_T[IABS] + y_T[ITRANS] + y_T[ISPILL] + left_ground + y_T[IDROP]
              + in_flight)
    return {
        "emitted_J": emitted,
        "kinetic_J": kinetic,
        "work_J": float(y_T[IWORK]),
        "absorbed_J": float(y_T[IABS]),
        "transmitted_J": float(y_T[ITRANS]),
        "spilled_sail_J": float(y_T[ISPILL]),
        "left_ground_J": left_ground,
        "spilled_ground_J": spilled_ground,
        "dropped_J": float(y_T[IDROP]),
        "in_flight_J": in_flight,
        "in_flight_laser_J": in_flight_laser,
        "in_flight_up_J": in_flight_up,
        "in_flight_down_J": in_flight_down,
        "ledger_residual_J": emitted - booked,
    }


def _components_at(s: _Solver) -> Callable[[float], list[tuple[float, float]]]:
    """components_at(t) -> [(P_i, omega_i), ...] at any sail time of the final history (the delay chain recomputed)."""
    n_final = s.n_eval()

    def components_at(tt: float) -> list[tuple[float, float]]:
        if not 0.0 <= tt <= s.T:
            raise ValueError("components_at: t outside [0, t_final]")
        qq, _, bb = s.hist.q_beta(tt)
        e = s.evaluate(tt, qq, bb, n_eval=n_final)
        return [(c_.P, c_.omega) for c_ in e.comps if c_.index < s.n_created]

    return components_at


def _integrate(f: Callable[[float], float], a: float, b: float, points: Sequence[float]) -> float:
    """Integral of f over [a, b] by adaptive quadrature, split at the given break points."""
    if b <= a:
        return 0.0
    edges = [a] + sorted(p for p in points if a < p < b) + [b]
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        val, _ = quad(lambda x: float(f(x)), lo, hi, epsabs=0.0, epsrel=1e-13, limit=200)
        total += val
    return total
