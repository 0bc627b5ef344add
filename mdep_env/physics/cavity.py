"""The cavity simulator: a lightsail driven by a laser array with a recycling ground mirror.

This is the facade of the physics core (no Gymnasium here). It integrates the
state-dependent delay-differential model of ``model.md`` sections 1-4 and
keeps the energy ledger of section 7.

Method
------
The independent variable is the ground time ``v = t - q(t)/c`` at which the
light now reaching the sail left the array (x = 0). Light reflected by the
sail at ``v'`` is back at M_DE at ground time ``u(v') = v' + 2 q(v')/c``, so
``c Delta = q(t - Delta) + q(t)`` holds by construction and every control
change, every component arrival ``t_i`` and every image of a discontinuity is
a fixed point in ``v``: the integrator steps onto each of them (discontinuity
tracking as in DelayDiffEq.jl), as well as onto cut-off deaths and sail
band-edge crossings, found by bisection on the history. Between those stops
the state (q, beta and the ledger's energy accumulators) is integrated with the
Dormand-Prince 5(4) pair; the light spectrum of each past step is stored as a
cubic in ground time (four Lobatto samples), from which the light now leaving
M_DE is read. Nominal global order: 4 (the history interpolant); the observed order of
Delta v against evaluations is printed by ``tests/physics/test_cavity.py::test_convergence_order_of_delta_v``
(6.1 measured, rtol 1e-6..1e-10: a noisy fit). Step control and work budget: ``docs/solver.md``.

Usage
-----
>>> from mdep_env.scenario import load_scenario
>>> sim = Simulator(load_scenario("seed"))
>>> result = sim.run()                        # a whole launch
>>> sim.reset(); sim.advance_to(5.0)          # or control intervals:
>>> sim.set_controls(power_fraction=0.5)     # acts on light leaving the ground now
>>> sim.advance(5.0)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, fields
from typing import NamedTuple

import numpy as np

from mdep_env.core.constants import C_M_S
from mdep_env.core.mirrors import BandMirror, ConstantMirror, Mirror
from mdep_env.physics import kernel as K
from mdep_env.physics.budget import check_budget, max_reflectance, piecewise_constant
from mdep_env.physics.diffraction import MODES
from mdep_env.physics.first_compile import compile_notice
from mdep_env.physics.progress import Progress, ProgressWatcher
from mdep_env.scenario import Scenario, load_scenario

RECORD_LEVELS = {None: 0, "none": 0, "nodes": 1, "spectrum": 2}

KERNEL_COMPILE_ABOUT = "20-40 s"
"""How long the kernel's first compile takes on 2 cores: 19-29 s of CPU (the quiet machine's wall time; the more, the
busier the other core), 21-34 s of wall time with other jobs on the cores (``benchmarks/bench_first_run.py``,
2026-12-22, docs/speed.md "The first run")."""


def kernel_compile_notice():
    """The first run's one line for the kernel (a context manager, :func:`compile_notice`): printed on entry
    when the kernel's cache is cold. A command entered with it (``mdep simulate``) announces the compile
    before the thermal model's smaller kernels compile too; the Simulator inside then prints nothing more."""
    return compile_notice(K.advance, "the cavity simulator's kernel", KERNEL_COMPILE_ABOUT)


_FIRST_CALL_S: list[float] = []
"""Time the first Simulator of this process spent loading (or compiling) the kernel, s."""


def _checked_control(name: str, value: float, lo: float, hi: float) -> float:
    """``value`` as a float if finite and in [lo, hi]; else a one-line ValueError naming the control."""
    value = float(value)
    if not (lo <= value <= hi) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} is out of range; allowed [{lo}, {hi}]")
    return value


def first_call_s() -> float:
    """The kernel's one-time load (JIT cache) or compile time in this process, s (0 before any Simulator).

    Paid by the first :class:`Simulator` built, outside every ``wall_time_s``.
    """
    return _FIRST_CALL_S[0] if _FIRST_CALL_S else 0.0


class SailState(NamedTuple):
    """The sail at one instant of lab (sail) time (immutable).

    A named tuple rather than a frozen dataclass: the env builds one per step, and a frozen
    dataclass's ``__init__`` (one ``object.__setattr__`` per field) cost ~5x as much.

    Attributes
    ----------
    t_s : lab time at the sail, s.
    v_s : ground time at which the light now arriving left the array, s.
    q_m : distance from M_DE, m.
    beta : velocity / c.
    gamma : Lorentz factor.
    power_W : beam power landing on the sail, summed over components, W.
    absorbed_power_W : power absorbed in the sail frame, W.
    force_N : radiation force, N.
    temperature_K : equilibrium temperature (NaN without a thermal model), K.
    components_alive : components carrying power now.
    components_created : components that ever carried power.
    """

    t_s: float
    v_s: float
    q_m: float
    beta: float
    gamma: float
    power_W: float
    absorbed_power_W: float
    force_N: float
    temperature_K: float
    components_alive: int
    components_created: int


@dataclass(frozen=True)
class Ledger:
    """The energy ledger at one lab time (model.md section 7), all in J.

    ``emitted_J`` equals the sum of the other reservoirs up to ``residual_J``;
    with convention "einstein" the residual is at the solver's tolerance, with
    "seed" it equals (minus) the kinetic energy the D law fails to take from the light.
    """

    t_s: float
    emitted_J: float
    kinetic_J: float
    absorbed_J: float
    sail_transmitted_J: float
    sail_spill_J: float
    ground_lost_J: float
    dropped_J: float
    in_flight_up_J: float
    in_flight_down_J: float
    residual_J: float

    @property
    def left_cavity_J(self) -> float:
        """Energy that left the cavity: transmitted, spilled at either mirror, not reflected by M_DE."""
        return self.sail_transmitted_J + self.sail_spill_J + self.ground_lost_J

    @property
    def in_flight_J(self) -> float:
        """Energy in beams between the mirrors."""
        return self.in_flight_up_J + self.in_flight_down_J

    @property
    def relative_residual(self) -> float:
        """Residual as a fraction of the emitted energy."""
        return self.residual_J / self.emitted_J if self.emitted_J > 0 else 0.0

    def as_dict(self) -> dict[str, float]:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["left_cavity_J"] = self.left_cavity_J
        d["in_flight_J"] = self.in_flight_J
        d["relative_residual"] = self.relative_residual
        return d


@dataclass
class SimulationResult:
    """Result of a launch (like scipy's OdeResult, with units in the names).

    Arrays are per accepted solver node. ``spectrum_*`` are filled with
    ``record="spectrum"``: shape (nodes, components), lab-frame beam power (W)
    and sail-frame angular frequency (rad/s) of each component at each node.
    ``wall_time_s`` is the integration alone; the process's one-time kernel load is
    :func:`first_call_s` (in :meth:`summary` with the process's CPU time so far).
    """

    scenario: Scenario
    t_s: np.ndarray
    q_m: np.ndarray
    beta: np.ndarray
    force_N: np.ndarray
    power_W: np.ndarray
    absorbed_power_W: np.ndarray
    temperature_K: np.ndarray
    components_alive: np.ndarray
    final: SailState
    ledger: Ledger
    n_steps: int
    n_rejected: int
    n_evaluations: int
    wall_time_s: float
    peak_temperature_K: float
    spectrum_power_W: np.ndarray | None = None
    spectrum_omega_sail_rad_s: np.ndarray | None = None
    controls: np.ndarray = field(default_factory=lambda: np.zeros((4, 0)))
    #: rejected steps by the estimate that rejected them: Runge-Kutta error of q, of beta, of the
    #: ground-energy quadrature, and the history-interpolant check (docs/solver.md)
    rejected_by: dict[str, int] = field(default_factory=dict)
    #: components absorbed into a lumped tail (``solver.merge_after``; docs/solver.md, "Lumped tail")
    components_merged: int = 0
    #: upper bound on the energy a lumped tail misplaced while its members straddled a mirror edge, J
    merge_error_bound_J: float = 0.0

    @property
    def delta_v_over_c(self) -> float:
        """Final beta (the sail starts at rest)."""
        return self.final.beta

    @property
    def peak_power_W(self) -> float:
        """Largest beam power at the sail over the recorded nodes, W."""
        return float(np.max(self.power_W)) if self.power_W.size else self.final.power_W

    def summary(self) -> dict[str, object]:
        """Figures of merit as a JSON-serialisable dict."""
        return {
            "scenario": self.scenario.name,
            "convention": self.scenario.model.convention,
            "delay": self.scenario.model.delay,
            "delta_v_over_c": self.delta_v_over_c,
            "final_q_m": self.final.q_m,
            "final_t_s": self.final.t_s,
            "peak_power_W": self.peak_power_W,
            "peak_temperature_K": None if math.isnan(self.peak_temperature_K) else self.peak_temperature_K,
            "components_alive": self.final.components_alive,
            "components_created": self.final.components_created,
            "components_merged": self.components_merged,
            "merge_error_bound_J": self.merge_error_bound_J,
            "ledger": self.ledger.as_dict(),
            "n_steps": self.n_steps,
            "n_rejected": self.n_rejected,
            "n_evaluations": self.n_evaluations,
            "rejected_by": dict(self.rejected_by),
            "wall_time_s": self.wall_time_s,
            "first_call_s": first_call_s(),
            "process_cpu_s": time.process_time(),
        }


def kinetic_energy_J(mass_kg: float, beta: float) -> float:
    """``(gamma - 1) M c^2``, J, to full precision at every beta in [0, 1).

    ``gamma - 1 = beta^2 / (s (1 + s))`` with ``s = sqrt(1 - beta^2)`` has no cancellation; the
    form ``1/s - 1`` loses ~eps M c^2 (200 J for a 10 kg sail, a 1e-7 saw-tooth in the ledger of a
    1e9 J launch: docs/solver.md).
    """
    s_b = math.sqrt(1.0 - beta * beta)
    return beta * beta / (s_b * (1.0 + s_b)) * mass_kg * C_M_S**2


def sail_mirror(s: Scenario) -> Mirror:
    """The sail's frequency response (sail frame) for a scenario."""
    m = s.sail.mirror
    wl = s.omega_L_rad_s
    if m == "perfect":
        return ConstantMirror(1.0, 0.0)
    if m == "constant":
        return ConstantMirror(s.sail.reflectance, s.sail.absorptance)
    if m == "band":
        return BandMirror(s.sail.band_lo_ratio * wl, s.sail.band_hi_ratio * wl, s.sail.reflectance,
                          s.sail.absorptance, 0.0, 0.0)
    from mdep_env.optics.stacks import load_mirror

    return load_mirror(m, 0.2 * wl, 1.2 * wl)


def ground_mirror(s: Scenario) -> tuple[Mirror, float, float]:
    """(r_DE response at unit cut-off scale, fill factor b, cut-off ratio of the design).

    The commanded cut-off ratio w_c/w_L scales the response in frequency:
    R_DE(w) = b r_DE(w / scale) with scale = commanded / design ratio.
    """
    m = s.ground_mirror.mirror
    wl = s.omega_L_rad_s
    b = s.ground_mirror.fill_factor
    if m == "highpass":
        return BandMirror(wl, math.inf, 1.0, 0.0, 0.0, 0.0), b, 1.0
    if m == "none":
        return ConstantMirror(0.0, 0.0), 0.0, 1.0
    if m == "constant":
        return ConstantMirror(s.ground_mirror.reflectance, 0.0), b, 1.0
    from mdep_env.optics.stacks import load_mirror

    return load_mirror(m, 0.2 * wl, 1.2 * wl), b, 0.5


_BUFFERS = ("_pc_g", "_pc_t", "_pc_n", "_pc_X", "_pc_Y", "_pc_W", "_pc_lo", "_pc_hi", "_pc_tl", "_pc_cum", "_pc_E",
            "_fr_g", "_fr_j", "_smp", "_aux", "_rec", "_rec_c", *(f"_{name}" for name in K.SCRATCH))
"""The simulator's work buffers that survive a reset (allocated by its first ``reset``, grown by the kernel's statuses)."""


class Simulator:
    """Integrator of one launch, advanceable in control intervals.

    Parameters
    ----------
    scenario : Scenario, str or mapping
        The launch (see :mod:`mdep_env.scenario`).
    record : {"nodes", "spectrum", None}
        Keep per-node time series ("nodes"), also every component's power and
        frequency ("spectrum"), or nothing (fastest; the state and ledger remain).
    thermal : mdep_env.physics.thermal.ThermalTable, optional
        Equilibrium temperature of the sail from its sail-frame absorbed power
        (model.md section 6), evaluated at every solver sample. None: NaN.
    sail : Mirror, optional
        Override the sail response (sail frame) built from the scenario.
    ground : (Mirror, fill_factor, design_cutoff_ratio), optional
        Override the ground mirror built from the scenario.
    reuse : Simulator, optional
        A simulator this one replaces (an env's previous episode): its history, front and record
        buffers (~13 MB, some grown) are taken over instead of allocated anew, as one simulator
        keeps them across its own resets (the kernel overwrites every entry before reading it).
        It must not be advanced or read again. Ignored if its ``record`` level differs.

    Raises
    ------
    ScenarioError
        If the estimated work or memory of the launch exceeds ``solver.max_work`` or
        ``solver.max_memory_MB`` (see :mod:`mdep_env.physics.budget`).
    """

    def __init__(self, scenario: Scenario | str | Mapping = "seed", record: str | None = "nodes",
                 thermal=None, sail: Mirror | None = None,
                 ground: tuple[Mirror, float, float] | None = None, reuse: Simulator | None = None) -> None:
        self.scenario = load_scenario(scenario) if not isinstance(scenario, Scenario) else scenario
        if record not in RECORD_LEVELS:
            raise ValueError(f"record = {record!r} is not allowed; allowed one of 'nodes', 'spectrum', None")
        self.record = record
        s = self.scenario
        #: the a-priori cost of the launch; past solver.max_work / max_memory_MB this raises ScenarioError
        self.work_estimate = check_budget(s, record, max_reflectance(sail) if sail is not None else None,
                                          piecewise_constant(sail) if sail is not None else None)
        self._sail = sail if sail is not None else sail_mirror(s)
        g, b, design = ground if ground is not None else ground_mirror(s)
        self._ground, self._b, self._cut_design = g, b, design
        self._thermal = thermal
        sk = self._sail.kernel()
        gk = self._ground.kernel()
        self._sk = (sk.kind, sk.params, sk.table)
        self._gk = (gk.kind, gk.params, gk.table)
        if thermal is not None:
            self._th_p, self._th_c = thermal.kernel_arrays()
        else:
            self._th_p, self._th_c = np.zeros(1), np.zeros((1, 1))
        par = np.zeros(K.NPAR)
        par[K.P_M] = s.total_mass_kg
        par[K.P_WL] = s.omega_L_rad_s
        par[K.P_K] = float(s.k)
        par[K.P_DELAY] = 0.0 if s.model.delay == "exact" else 1.0
        par[K.P_DIFF] = MODES[s.model.diffraction]
        par[K.P_DS] = s.sail_diameter_m
        par[K.P_DDE] = s.laser.array_diameter_m
        par[K.P_PHI] = s.laser.truncation_phi
        par[K.P_B] = b
        par[K.P_RTOL] = s.solver.rtol
        par[K.P_PTOL] = s.solver.power_tol * s.laser.power_W
        par[K.P_HMAX] = s.solver.max_step_s
        par[K.P_DOPP] = 1.0 if s.model.recursion_doppler else 0.0
        par[K.P_P0] = s.laser.power_W
        par[K.P_THERM] = 1.0 if thermal is not None else 0.0
        # the kernel lumps only where the scenario says no component meets an edge while it matters:
        # where light dies at the cut-off (and the cut-off moves with the controls) lumping decisions
        # flipped with every piece and a step stalled on components appearing inside it
        #: whether old components are lumped into a tail in this launch (see ``work_estimate``)
        self.lumping = self.work_estimate.tail_lumping
        par[K.P_MERGE] = float(s.solver.merge_after) if self.lumping else 0.0
        par[K.P_TF] = s.launch.t_final_s
        self._par = par
        if reuse is not None and RECORD_LEVELS[reuse.record] == RECORD_LEVELS[record] and hasattr(reuse, "_pc_g"):
            for name in _BUFFERS:
                setattr(self, name, getattr(reuse, name))
        t0 = time.perf_counter()
        if _FIRST_CALL_S:
            self.reset()
            return
        with kernel_compile_notice():
            self.reset()
            # load the compiled kernel now (reset loaded a part), so that no wall_time_s includes it
            self._kernel_advance(-math.inf, 0)  # returns at once: t_s = -inf is reached
            self.ledger()
        _FIRST_CALL_S.append(time.perf_counter() - t0)

    # ------------------------------------------------------------------ set-up
    def reset(self) -> SailState:
        """Back to t = 0: sail at q0 at rest, laser switched on at ground time -q0/c."""
        s = self.scenario
        q0 = s.launch.q0_m
        self._v0 = -q0 / C_M_S
        self._y = np.zeros(K.NY)
        self._y[K.IQ] = q0
        self._st = np.zeros(K.NS)
        self._st[K.S_V] = self._v0
        self._st[K.S_H] = min(0.1 * 2 * q0 / C_M_S, s.solver.max_step_s, s.launch.t_final_s)
        self._st[K.S_TMAX] = -math.inf
        self._st[K.S_TPEAK_STEP] = -math.inf
        self._st[K.S_T_NODE] = math.nan
        if self._thermal is not None:
            self._st[K.S_T_NODE] = float(self._thermal.temperature_K(0.0))
        self._k1 = np.zeros(K.NY)
        self._nctrl = 1
        self._ctrl = np.zeros((4, 64))
        self._ctrl[:, 0] = [self._v0, s.launch.power_fraction,
                            s.ground_mirror.cutoff_ratio / self._cut_design, s.launch.focus_ratio]
        if not hasattr(self, "_pc_g"):
            # buffers survive resets: the kernel overwrites every entry before reading it
            ncap = 64
            pcap = 1024
            self._pc_g = np.zeros((pcap, 4))
            self._pc_t = np.zeros((pcap, 4))
            self._pc_n = np.zeros(pcap, dtype=np.int64)
            self._pc_X = np.zeros((pcap, ncap, 4))
            self._pc_Y = np.zeros((pcap, ncap, 4))
            self._pc_W = np.zeros((pcap, ncap, 4))
            self._pc_lo = np.zeros((pcap, 4))
            self._pc_hi = np.zeros((pcap, 4))
            self._pc_tl = np.zeros(pcap, dtype=np.int64)
            self._pc_cum = np.zeros(pcap)
            self._pc_E = np.zeros(pcap)
            self._fr_g = np.zeros(256)
            self._fr_j = np.zeros(256, dtype=np.int64)
            self._smp = np.zeros((K.NSMP, 5, ncap))
            self._aux = np.zeros((5, K.NAUX))
            level = RECORD_LEVELS[self.record]
            self._rec = np.zeros((4096 if level else 1, 10))
            self._rec_c = np.zeros((4096 if level > 1 else 1, ncap if level > 1 else 1, 2))
            for name, a in K.new_scratch(ncap).items():
                setattr(self, f"_{name}", a)
        # the first reflection's front: component 1 is born when the first light is back
        K.insert_front(self._v0 + 2.0 * q0 / C_M_S, 1, self._fr_g, self._fr_j, self._st)
        self._wall = 0.0
        return self.state

    # ---------------------------------------------------------------- controls
    @property
    def controls(self) -> dict[str, float]:
        """Controls in force at the newest ground time set: power fraction, cut-off ratio, focus ratio."""
        _, power, cutoff, focus = self._ctrl[:, self._nctrl - 1].tolist()
        return {"power_fraction": power, "cutoff_ratio": cutoff * self._cut_design, "focus_ratio": focus}

    def set_controls(self, power_fraction: float | None = None, cutoff_ratio: float | None = None,
                     focus_ratio: float | None = None, ground_time_s: float | None = None) -> None:
        """Change the ground controls from ``ground_time_s`` on (default: the present lab time).

        The laser setting reaches the sail after the light time q/c; the cut-off
        acts on light reflected by M_DE from that ground time on; the focus on
        light leaving the array or M_DE from then on. Unchanged values add nothing.

        Raises
        ------
        ValueError
            For a value out of range, a ground time before light already in flight, or a cut-off or
            focus change in a launch with a lumped tail.
        """
        g = self.state.t_s if ground_time_s is None else float(ground_time_s)
        # the env calls this every step: no dicts on the way (cur: the controls in force, as `controls`)
        last_g, cur_p, cur_c, cur_f = self._ctrl[:, self._nctrl - 1].tolist()
        cur_c *= self._cut_design
        new_p = cur_p if power_fraction is None else _checked_control("power_fraction", power_fraction, 0.0, 1.0)
        new_c = cur_c if cutoff_ratio is None else _checked_control("cutoff_ratio", cutoff_ratio, 0.0, 10.0)
        new_f = cur_f if focus_ratio is None else _checked_control("focus_ratio", focus_ratio, 1e-6, 1e6)
        if new_p == cur_p and new_c == cur_c and new_f == cur_f:
            return
        if self.lumping and (new_c != cur_c or new_f != cur_f):
            raise ValueError(
                f"cutoff_ratio / focus_ratio: a launch with a lumped tail (solver.merge_after = "
                f"{self.scenario.solver.merge_after}) keeps the cut-off and the focus of its scenario; allowed "
                f"cutoff_ratio = {cur_c!r}, focus_ratio = {cur_f!r} (set "
                "solver.merge_after = 0 to move them)"
            )
        v_now = float(self._st[K.S_V])
        if g < v_now - 1e-12 * max(1.0, abs(v_now)) or g < last_g:
            raise ValueError(
                f"ground_time_s = {g!r} is in the past of light already integrated; "
                f"allowed >= {max(v_now, last_g)!r} s"
            )
        row = [g, new_p, new_c / self._cut_design, new_f]
        if g == last_g:
            self._ctrl[:, self._nctrl - 1] = row
            return
        if self._nctrl == self._ctrl.shape[1]:
            self.grow_controls()
        self._ctrl[:, self._nctrl] = row
        self._nctrl += 1

    def grow_controls(self) -> None:
        """Double the room for control segments (the kernel reads only the first ``control_count``)."""
        self._ctrl = np.concatenate([self._ctrl, np.zeros_like(self._ctrl)], axis=1)

    @property
    def cut_design_ratio(self) -> float:
        """The ground mirror's design cut-off ratio: the control table holds commanded / design."""
        return self._cut_design

    @property
    def control_count(self) -> int:
        """Control segments in force since reset (columns of the control table)."""
        return self._nctrl

    @control_count.setter
    def control_count(self, n: int) -> None:
        # a batched env appends segments to the table in its compiled step and reports their number here
        if not 1 <= n <= self._ctrl.shape[1]:
            raise ValueError(f"control_count = {n!r} is out of range; allowed [1, {self._ctrl.shape[1]}]")
        self._nctrl = int(n)

    def kernel_buffers(self) -> dict[str, np.ndarray | int]:
        """What the kernel's ``advance`` works on, by its parameter names (the arrays are this simulator's own).

        For a caller that runs the kernel itself (the batched env): valid until the next :meth:`reset` or
        :meth:`handle_status` (either may replace an array); ``sk``, ``gk`` (mirror kinds) and
        ``rec_level`` are ints. The control count is :attr:`control_count`.
        """
        return {
            "par": self._par, "y": self._y, "st": self._st, "k1": self._k1, "ctrl": self._ctrl,
            "sk": int(self._sk[0]), "sp": self._sk[1], "stab": self._sk[2],
            "gk": int(self._gk[0]), "gp": self._gk[1], "gtab": self._gk[2], "th_p": self._th_p, "th_c": self._th_c,
            "pc_g": self._pc_g, "pc_t": self._pc_t, "pc_n": self._pc_n, "pc_X": self._pc_X, "pc_Y": self._pc_Y,
            "pc_W": self._pc_W, "pc_lo": self._pc_lo, "pc_hi": self._pc_hi, "pc_tl": self._pc_tl,
            "pc_cum": self._pc_cum, "pc_E": self._pc_E, "fr_g": self._fr_g, "fr_j": self._fr_j,
            "smp": self._smp, "aux": self._aux, "rec": self._rec, "rec_c": self._rec_c,
            "rec_level": RECORD_LEVELS[self.record], **{name: getattr(self, f"_{name}") for name in K.SCRATCH},
        }

    def set_schedule(self, schedule: Iterable[tuple[float, Mapping[str, float]]]) -> None:
        """Add controls ``[(ground_time_s, {"power_fraction": ..., ...}), ...]`` in time order."""
        for g, c in schedule:
            self.set_controls(ground_time_s=g, **dict(c))

    # ---------------------------------------------------------------- stepping
    def advance_to(self, t_s: float, progress: Callable[[Progress], None] | None = None,
                   progress_every_s: float = 2.0) -> SailState:
        """Integrate until the sail's lab time reaches ``t_s`` (s); returns the state there.

        Parameters
        ----------
        t_s : the sail time to reach, s.
        progress : called with a :class:`~mdep_env.physics.progress.Progress` every
            ``progress_every_s`` seconds of wall time while the integration runs (from a watcher
            thread: the kernel's steps are the same with or without it; see
            :mod:`mdep_env.physics.progress`). None: no reports, no thread.
        progress_every_s : wall time between reports, s.
        """
        t_s = float(t_s)
        if not math.isfinite(t_s):
            raise ValueError(f"t_s = {t_s!r} must be finite")
        level = RECORD_LEVELS[self.record]
        t0 = time.perf_counter()
        watcher = None
        if progress is not None:
            watcher = ProgressWatcher(lambda: self._progress(t_s, t0), progress, progress_every_s)
        try:
            self._advance_loop(t_s, level)
        finally:
            if watcher is not None:
                watcher.stop()
        self._wall += time.perf_counter() - t0
        return self.state

    def _progress(self, t_final_s: float, t0: float) -> Progress:
        """A snapshot of the node counters (read while the kernel writes them: a report, not a record)."""
        st = self._st
        return Progress(t_s=float(st[K.S_V] + self._y[K.IQ] / C_M_S), t_final_s=t_final_s,
                        components_alive=int(st[K.S_NALIVE]), steps=int(st[K.S_NSTEP]),
                        elapsed_s=time.perf_counter() - t0)

    def _advance_loop(self, t_s: float, level: int) -> None:
        while self.handle_status(self._kernel_advance(t_s, level)):
            pass

    def handle_status(self, status: int) -> bool:
        """Act on a status of the kernel's ``advance``: False when done; True after enlarging the full array
        (call the kernel again: the state is consistent at a node); raise FloatingPointError on a failure.

        The one place the buffers grow, for this facade and for a batched env that calls the kernel itself.
        """
        if status == K.ST_DONE:
            return False
        if status == K.ST_GROW_PIECES:
            self._compact_or_grow_pieces()
        elif status == K.ST_GROW_COMPS:
            self._grow_components()
        elif status == K.ST_GROW_FRONTS:
            self._fr_g = np.concatenate([self._fr_g, np.zeros_like(self._fr_g)])
            self._fr_j = np.concatenate([self._fr_j, np.zeros_like(self._fr_j)])
        elif status == K.ST_GROW_REC:
            self._rec = np.concatenate([self._rec, np.zeros_like(self._rec)])
            if RECORD_LEVELS[self.record] > 1:
                self._rec_c = np.concatenate([self._rec_c, np.zeros_like(self._rec_c)])
        elif status == K.ST_STUCK:
            raise FloatingPointError(
                f"integration stalled at ground time {self._st[K.S_V]:.9g} s: more than "
                f"{K.ZERO_STEPS_MAX} zero-length steps there (an event the node never clears; please report "
                f"the scenario)"
            )
        else:
            raise FloatingPointError(
                f"integration failed at ground time {self._st[K.S_V]:.9g} s "
                f"(beta = {self._y[K.IB]:.6g}); the step size underflowed"
            )
        return True

    def _kernel_advance(self, t_s: float, level: int) -> int:
        return K.advance(
            t_s, self._par, self._y, self._st, self._k1, self._ctrl, self._nctrl,
            self._sk[0], self._sk[1], self._sk[2], self._gk[0], self._gk[1], self._gk[2], self._th_p, self._th_c,
            self._pc_g, self._pc_t, self._pc_n, self._pc_X, self._pc_Y, self._pc_W, self._pc_lo, self._pc_hi, self._pc_tl,
            self._pc_cum, self._pc_E, self._fr_g, self._fr_j, self._smp, self._aux, self._rec, self._rec_c, level,
            self._hint, self._scr, self._sst, self._ncs, self._bst, self._s4,
        )

    def advance(self, dt_s: float) -> SailState:
        """Integrate ``dt_s`` (s) of sail time."""
        if not dt_s > 0:
            raise ValueError(f"dt_s = {dt_s!r} is out of range; allowed (0, inf) s")
        return self.advance_to(self.state.t_s + dt_s)

    def run(self, schedule: Iterable[tuple[float, Mapping[str, float]]] | None = None,
            progress: Callable[[Progress], None] | None = None, progress_every_s: float = 2.0) -> SimulationResult:
        """Run the whole launch to ``t_final_s`` from a reset, with an optional control schedule.

        ``progress`` and ``progress_every_s``: reports while it runs, as in :meth:`advance_to`.
        """
        self.reset()
        if schedule is not None:
            self.set_schedule(schedule)
        self.advance_to(self.scenario.launch.t_final_s, progress, progress_every_s)
        return self.result()

    def _compact_or_grow_pieces(self) -> None:
        npc = int(self._st[K.S_NPC])
        v = self._st[K.S_V]
        # pieces wholly before the present ground time are never read again
        first_needed = int(np.searchsorted(self._pc_g[:npc, 3], v, side="left"))
        drop = max(0, first_needed - 2)
        if drop > npc // 4:
            for a in (self._pc_g, self._pc_t, self._pc_n, self._pc_X, self._pc_Y, self._pc_W, self._pc_lo, self._pc_hi,
                      self._pc_tl, self._pc_cum, self._pc_E):
                a[: npc - drop] = a[drop:npc]
            self._st[K.S_NPC] = npc - drop
            self._st[K.S_HINT] = 0
            return
        for name in ("_pc_g", "_pc_t", "_pc_n", "_pc_X", "_pc_Y", "_pc_W", "_pc_lo", "_pc_hi", "_pc_tl", "_pc_cum", "_pc_E"):
            a = getattr(self, name)
            setattr(self, name, np.concatenate([a, np.zeros_like(a)], axis=0))

    def _grow_components(self) -> None:
        for name in ("_pc_X", "_pc_Y", "_pc_W"):
            a = getattr(self, name)
            setattr(self, name, np.concatenate([a, np.zeros_like(a)], axis=1))
        self._smp = np.concatenate([self._smp, np.zeros_like(self._smp)], axis=2)
        self._bst = K.new_scratch(self._pc_X.shape[1])["bst"]
        if RECORD_LEVELS[self.record] > 1:
            self._rec_c = np.concatenate([self._rec_c, np.zeros_like(self._rec_c)], axis=1)

    # ------------------------------------------------------------- read-outs
    @property
    def state(self) -> SailState:
        """The sail at the present node."""
        # one tolist() per array: reading numpy scalars one by one costs more than the rest
        y = self._y.tolist()
        st = self._st.tolist()
        q, beta = y[K.IQ], y[K.IB]
        stepped = st[K.S_NSTEP] > 0
        # (positional: the field order of SailState)
        return SailState(
            st[K.S_V] + q / C_M_S, st[K.S_V], q, beta, 1.0 / math.sqrt(1.0 - beta * beta),
            st[K.S_PSAIL] if stepped else self._first_power(), st[K.S_HEAT], st[K.S_FORCE], st[K.S_T_NODE],
            int(st[K.S_NALIVE]) if stepped else 1, max(int(st[K.S_NCREATED]), 1),
        )

    def _first_power(self) -> float:
        return float(self._par[K.P_P0] * self._ctrl[1, 0])

    @property
    def sail_mirror(self) -> Mirror:
        """The sail's response (sail frame) the cavity uses."""
        return self._sail

    @property
    def peak_temperature_K(self) -> float:
        """Highest temperature since reset (at any solver sample), K."""
        return float(self._st[K.S_TMAX])

    def pop_peak_temperature_K(self) -> float:
        """Highest temperature since the last call (at any solver sample), K; restarts the watch."""
        t = float(self._st[K.S_TPEAK_STEP])
        node = float(self._st[K.S_T_NODE])
        self._st[K.S_TPEAK_STEP] = node if math.isfinite(node) else -math.inf
        return t if math.isfinite(t) else node

    def emitted_J(self, ground_time_s: float) -> float:
        """Laser energy emitted up to ``ground_time_s``, J (closed form over the control segments)."""
        g = self._ctrl[0, : self._nctrl]
        p = self._ctrl[1, : self._nctrl] * self.scenario.laser.power_W
        ends = np.append(g[1:], math.inf)
        span = np.clip(np.minimum(ends, ground_time_s) - g, 0.0, None)
        return float(np.sum(p * span))

    def ledger(self) -> Ledger:
        """The energy ledger at the present node (lab time ``state.t_s``)."""
        y, st = self._y, self._st
        v = float(st[K.S_V])
        t = v + y[K.IQ] / C_M_S
        npc = int(st[K.S_NPC])
        cum_v, arr_w, dep_w, total = K.window(v, t, self._ctrl, self._nctrl, self._gk[0], self._gk[1],
                                              self._gk[2], self._par, self._pc_g, self._pc_n, self._pc_X,
                                              self._pc_Y, self._pc_W, self._pc_cum, self._pc_E, npc)
        beta = y[K.IB]
        kin = kinetic_energy_J(self._par[K.P_M], beta)
        em_t = self.emitted_J(t)
        em_v = self.emitted_J(v)
        up = em_t - em_v + dep_w
        down = total - (cum_v + arr_w)
        # losses at M_DE are booked as the light meets it (the solver's quadrature up to ground
        # time v, the stored history for the window (v, t]); the light the sail receives is booked
        # separately, so an inconsistent delay (the approximate one) shows up in the residual
        lost = y[K.I_GLOST] + (arr_w - dep_w)
        parts = kin + y[K.I_ABS] + y[K.I_TRANS] + y[K.I_SPILL] + lost + st[K.S_DROP] + up + down
        return Ledger(
            t_s=float(t), emitted_J=em_t, kinetic_J=float(kin), absorbed_J=float(y[K.I_ABS]),
            sail_transmitted_J=float(y[K.I_TRANS]), sail_spill_J=float(y[K.I_SPILL]),
            ground_lost_J=float(lost), dropped_J=float(st[K.S_DROP]), in_flight_up_J=float(up),
            in_flight_down_J=float(down), residual_J=float(em_t - parts),
        )

    def spectrum(self, copy: bool = True) -> dict[str, np.ndarray]:
        """Components at the sail now (left limits): lab beam power W, sail-frame frequency rad/s.

        ``copy=False`` returns views, valid until the next advance or reset (the env bins them at once).
        """
        n = int(self._st[K.S_NCOMP0])
        p, w = self._smp[3, 0, :n], self._smp[4, 0, :n]
        return {"power_W": p.copy(), "omega_sail_rad_s": w.copy()} if copy else {"power_W": p, "omega_sail_rad_s": w}

    def node_records(self) -> tuple[np.ndarray, np.ndarray]:
        """Views of the nodes recorded since reset (valid until the next advance or reset).

        Returns ``(rows, spectra)``: ``rows[r]`` = [lab time t s, ground time v s, q m, beta,
        force N, beam power at the sail W, absorbed power W, temperature K, live components,
        components], ``spectra[r, i]`` = [beam power W, sail-frame frequency rad/s] of component
        i (left limits at a discontinuity; only with ``record="spectrum"``, else empty).
        """
        n = int(self._st[K.S_NREC])
        spectra = self._rec_c[:n] if RECORD_LEVELS[self.record] > 1 else self._rec_c[:0]
        return self._rec[:n], spectra

    def result(self) -> SimulationResult:
        """Collect the recorded run into a :class:`SimulationResult`."""
        n = int(self._st[K.S_NREC])
        r = self._rec[:n]
        spec_p = spec_w = None
        if RECORD_LEVELS[self.record] > 1:
            spec_p = self._rec_c[:n, :, 0].copy()
            spec_w = self._rec_c[:n, :, 1].copy()
        tmax = float(self._st[K.S_TMAX])
        return SimulationResult(
            scenario=self.scenario, t_s=r[:, 0].copy(), q_m=r[:, 2].copy(), beta=r[:, 3].copy(),
            force_N=r[:, 4].copy(), power_W=r[:, 5].copy(), absorbed_power_W=r[:, 6].copy(),
            temperature_K=r[:, 7].copy(), components_alive=r[:, 8].astype(int), final=self.state,
            ledger=self.ledger(), n_steps=int(self._st[K.S_NSTEP]), n_rejected=int(self._st[K.S_NREJ]),
            n_evaluations=int(self._st[K.S_NEVAL]), wall_time_s=self._wall,
            peak_temperature_K=tmax if math.isfinite(tmax) else math.nan,
            spectrum_power_W=spec_p, spectrum_omega_sail_rad_s=spec_w,
            controls=self._ctrl[:, : self._nctrl].copy(),
            rejected_by={name: int(self._st[i]) for name, i in (("rk_q", K.S_REJ_Q), ("rk_beta", K.S_REJ_B),
                                                                 ("ledger_quadrature", K.S_REJ_E),
                                                                 ("history", K.S_REJ_H))},
            components_merged=int(self._st[K.S_NMERGE]), merge_error_bound_J=float(self._st[K.S_MERR]),
        )


def simulate(scenario: Scenario | str | Mapping = "seed", overrides: Mapping[str, object] | None = None,
             schedule=None, record: str | None = "nodes", thermal=None) -> SimulationResult:
    """Run one launch: ``simulate("seed", {"laser.power_W": 1e10})``."""
    s = load_scenario(scenario, overrides)
    return Simulator(s, record=record, thermal=thermal).run(schedule)
