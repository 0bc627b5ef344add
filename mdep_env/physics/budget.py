"""What a launch will cost before it runs: round trips, live components, steps, memory.

The cavity integrator (:mod:`mdep_env.physics.cavity`) steps onto every front, at least once per
round trip while reflected light is alive, and each step costs ~10 evaluations of every live
component; the history it keeps covers one round trip. So the work grows like

    sum over round trips of the live components,

which is small for the seed protocol (a few hundred round trips, <= ~60 components) and
unbounded when q0 is tiny (2 q0 / c of a nanosecond), when nothing ever leaves the cavity
(fill factor near 1, no cut-off in reach), or when ``solver.max_step_s`` is tiny. The estimate
here is made from the scenario alone in a few milliseconds:

* the sail's motion is bounded below by single reflection (DEP, closed form): the recycled
  light only pushes harder, so the round-trip count from it is an upper estimate;
* a component stays alive until its power falls below ``solver.power_tol`` (at most the
  round-trip reflectance ``b R_DE R_S`` per trip) or its frequency falls below the cut-off
  (a factor D ~ 1 - 2 beta per trip).

:func:`check_budget` refuses a scenario whose estimate exceeds ``solver.max_work`` or
``solver.max_memory_MB`` with a one-line :class:`mdep_env.scenario.ScenarioError` saying why and
which knob to turn. The measured cost per unit of work and the calibration are in docs/solver.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mdep_env.core.constants import C_M_S
from mdep_env.core.mirrors import BandMirror, ConstantMirror, Mirror, TabulatedMirror
from mdep_env.physics import closed_form as cf
from mdep_env.physics.kernel import LUMP_PAYS
from mdep_env.scenario import Scenario, ScenarioError

STEPS_PER_ROUND_TRIP = 3.0  # accepted steps per round trip while light is recycled (seed: 2-4)
BASE_STEPS = 800.0  # steps of a launch whose fronts are few (seed protocol at rtol 1e-10: ~720)
EVALS_PER_STEP = 11.0  # accepted and rejected Runge-Kutta stages, history samples, front restarts
NS_PER_COMPONENT_EVAL = 300.0  # one component in one evaluation on one core (measured, docs/solver.md)
BYTES_PER_PIECE_COMPONENT = 3 * 4 * 8 * 2  # X, Y, W at 4 samples, float64, x2 for array doubling
BYTES_PER_RECORD = 10 * 8 * 2
N_GRID = 200


@dataclass(frozen=True)
class WorkEstimate:
    """A-priori cost of one launch (upper estimates, not bounds).

    Attributes
    ----------
    round_trips : light round trips between the mirrors during the launch.
    live_components_max : most components alive at once.
    steps : accepted solver steps.
    work : sum over steps of the live components (the unit of ``solver.max_work``).
    memory_MB : history and node records the solver holds at its peak, MB.
    seconds : expected wall time on one core, s (from the measured cost per component evaluation).
    tail_lumping : whether old components will be lumped into a tail (:func:`tail_lumping_expected`):
        the simulator lumps only then, whatever ``solver.merge_after`` says.
    """

    round_trips: float
    live_components_max: float
    steps: float
    work: float
    memory_MB: float
    seconds: float
    tail_lumping: bool = False


def max_reflectance(m: Mirror) -> float:
    """The highest reflectance of a mirror at any frequency (1 for a type it does not know)."""
    if isinstance(m, ConstantMirror):
        return float(m.R)
    if isinstance(m, BandMirror):
        return float(max(m.R_in, m.R_out))
    if isinstance(m, TabulatedMirror):
        return float(np.max(m.kernel().table[0]))
    return 1.0


def _lifetime_round_trips(s: Scenario, beta: np.ndarray, sail_reflectance: float | None) -> np.ndarray:
    """Round trips a component born now survives before its power or frequency leaves the cavity."""
    g = s.ground_mirror
    if g.mirror == "none":
        return np.ones_like(beta)
    r_ground = g.reflectance if g.mirror == "constant" else 1.0
    if sail_reflectance is not None:
        r_sail = sail_reflectance
    else:
        r_sail = s.sail.reflectance if s.sail.mirror in ("constant", "band") else 1.0
    r_trip = g.fill_factor * r_ground * r_sail
    life = np.full_like(beta, math.inf)
    if s.solver.power_tol > 0.0 and r_trip < 1.0:
        life = np.minimum(life, math.log(s.solver.power_tol) / math.log(max(r_trip, 1e-300)) + 1.0)
    if s.model.recursion_doppler:
        cut = g.cutoff_ratio if g.mirror != "constant" else 0.0
        if s.sail.mirror == "band":
            cut = max(cut, s.sail.band_lo_ratio)
        if 0.0 < cut < 1.0:
            with np.errstate(divide="ignore"):
                life = np.minimum(life, math.log(1.0 / cut) / np.maximum(2.0 * beta, 1e-300) + 1.0)
    return life


def piecewise_constant(m: Mirror) -> bool:
    """True for a mirror whose response is constant between its edges (constant and band mirrors)."""
    return isinstance(m, ConstantMirror | BandMirror)


CAPTURE_Q_MARGIN = 10.0  # the DEP motion is a lower bound of the distance: test the capture this much farther


def tail_lumping_expected(s: Scenario, q_max_m: float, beta_max: float, round_trips: float,
                          sail_flat: bool | None = None) -> bool:
    """Whether the integrator will lump old components into a tail (``solver.merge_after``).

    It lumps components that neither mirror nor the capture fractions tell apart within rtol
    (:func:`mdep_env.physics.kernel.responses_alike`): expected when both mirrors are constant
    between their edges and the capture fractions are 1 to within rtol at every frequency above
    the cut-off out to ``CAPTURE_Q_MARGIN x q_max_m``, when the fill factor lets a component's
    power outlive ``merge_after`` round trips ``LUMP_PAYS`` times over, and when no component reaches
    the cut-off (or a band sail's lower edge) within the launch's ``round_trips`` at ``beta_max``
    (the kernel's look-ahead).
    """
    if s.solver.merge_after <= 0:
        return False
    r_trip = s.ground_mirror.fill_factor if s.ground_mirror.mirror != "none" else 0.0
    life = math.inf
    if s.solver.power_tol > 0.0 and r_trip < 1.0:
        life = math.log(s.solver.power_tol) / math.log(max(r_trip, 1e-300))
        if life < LUMP_PAYS * s.solver.merge_after:
            return False
    if s.model.recursion_doppler and beta_max > 0.0:
        cut = s.ground_mirror.cutoff_ratio if s.ground_mirror.mirror == "highpass" else 0.0
        if s.sail.mirror == "band":
            cut = max(cut, s.sail.band_lo_ratio)
        if 0.0 < cut < 1.0 and math.log(1.0 / cut) / (2.0 * beta_max) < min(round_trips, life):
            return False
    if sail_flat is None:
        sail_flat = s.sail.mirror in ("perfect", "constant", "band")
    if not sail_flat or s.ground_mirror.mirror not in ("highpass", "constant", "none"):
        return False
    mode = s.model.diffraction
    if mode == "none":
        return True
    if mode == "gaussian_focus":
        return False
    w = s.omega_L_rad_s * max(s.ground_mirror.cutoff_ratio, 1e-3)
    q = CAPTURE_Q_MARGIN * q_max_m
    x = s.sail_diameter_m * s.laser.array_diameter_m * w / C_M_S / q
    f = -math.expm1(-0.5 * (x / (4.0 * s.laser.truncation_phi)) ** 2) if mode == "gaussian" else \
        min((x / (4.0 * math.pi * 1.22)) ** 2, 1.0)
    return 1.0 - f <= s.solver.rtol


def estimate_work(s: Scenario, record: str | None = "nodes", sail_reflectance: float | None = None,
                  sail_flat: bool | None = None) -> WorkEstimate:
    """Estimate the cost of integrating scenario ``s`` (see the module docstring); takes ~1 ms.

    Parameters
    ----------
    s : the validated scenario.
    record : the simulator's record level ("nodes", "spectrum" or None): records cost memory.
    sail_reflectance : the sail's highest reflectance when the simulator is given a sail mirror of
        its own (a thermal model's, a randomised one: :func:`max_reflectance`); None: the scenario's.
    sail_flat : whether that mirror is constant between its edges (:func:`piecewise_constant`);
        None: from the scenario.
    """
    tf = s.launch.t_final_s
    q0 = s.launch.q0_m
    power = s.laser.power_W * s.launch.power_fraction
    # geometric near t = 0, where a small q0 packs most round trips
    t0 = max(tf * 1e-15, min(tf, q0 / C_M_S) * 1e-3)
    t = np.concatenate([[0.0], np.geomspace(t0, tf, N_GRID)]) if t0 < tf else np.array([0.0, tf])
    if power > 0.0:
        q = np.asarray(cf.dep_position_of_time(t, q0, power, s.total_mass_kg), dtype=float)
        beta = np.asarray(cf.dep_beta_of_time(t, power, s.total_mass_kg), dtype=float)
    else:
        q = np.full_like(t, q0)
        beta = np.zeros_like(t)
    rate = np.minimum(C_M_S / (2.0 * np.maximum(q, q0)), 1e250)  # round trips per second of sail time
    dt = np.diff(t)
    trips = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * dt)])
    n_trips = float(trips[-1])
    life = _lifetime_round_trips(s, beta, sail_reflectance)
    live = np.minimum(trips + 1.0, life)
    lumping = tail_lumping_expected(s, float(np.max(q)), float(np.max(beta)), n_trips, sail_flat)
    if lumping:
        # old components that no mirror tells apart are lumped into one tail (docs/solver.md)
        live = np.minimum(live, s.solver.merge_after + 1.0)
    # steps: the fronts (a few per round trip), the step-size cap, and the smooth floor
    recycled = 0.0 if s.ground_mirror.mirror == "none" else 1.0
    step_rate = STEPS_PER_ROUND_TRIP * recycled * rate + 1.0 / s.solver.max_step_s
    d_steps = 0.5 * (step_rate[1:] + step_rate[:-1]) * dt
    steps = BASE_STEPS + float(np.sum(d_steps))
    work = BASE_STEPS + float(np.sum(d_steps * 0.5 * (live[1:] + live[:-1])))
    # history: the pieces of the last round trip, one per step, each holding the live components
    pieces = np.minimum(STEPS_PER_ROUND_TRIP + (1.0 / rate) / s.solver.max_step_s, steps)
    hist = float(np.max(pieces * live)) * BYTES_PER_PIECE_COMPONENT
    rec = 0.0
    if record in ("nodes", "spectrum"):
        rec = steps * BYTES_PER_RECORD
        if record == "spectrum":
            rec += steps * float(np.max(live)) * 2 * 8 * 2
    seconds = work * EVALS_PER_STEP * NS_PER_COMPONENT_EVAL * 1e-9
    return WorkEstimate(round_trips=n_trips, live_components_max=float(np.max(live)), steps=steps, work=work,
                        memory_MB=(hist + rec) / 1e6, seconds=seconds, tail_lumping=lumping)


def check_budget(s: Scenario, record: str | None = "nodes", sail_reflectance: float | None = None,
                 sail_flat: bool | None = None) -> WorkEstimate:
    """The estimate of :func:`estimate_work`, or a one-line ScenarioError past the budget.

    Raises
    ------
    ScenarioError
        If the estimated work exceeds ``solver.max_work`` or the memory ``solver.max_memory_MB``;
        the message gives the estimate, its cause and the knobs that change it.
    """
    e = estimate_work(s, record, sail_reflectance, sail_flat)
    why = (f"{e.round_trips:.3g} light round trips (q0 = {s.launch.q0_m:g} m, t_final = {s.launch.t_final_s:g} s) "
           f"with up to {e.live_components_max:.3g} live components, {e.steps:.3g} steps")
    if not e.work <= s.solver.max_work:  # NaN or inf (q0 -> 0) is refused too
        raise ScenarioError(
            f"solver.max_work = {s.solver.max_work:g} is exceeded: estimated work {e.work:.3g} "
            f"(steps x live components, about {e.seconds:.3g} s) from {why}; raise solver.max_work to run it "
            "anyway, or raise launch.q0_m / shorten launch.t_final_s / let light leave the cavity "
            "(lower ground_mirror.fill_factor, raise ground_mirror.cutoff_ratio or solver.power_tol)"
            + (" / raise solver.max_step_s" if e.steps > 10 * (BASE_STEPS + STEPS_PER_ROUND_TRIP * e.round_trips)
               else "")
            + (" / set solver.merge_after = 64 to lump long-lived components no mirror tells apart (docs/solver.md)"
               if s.solver.merge_after == 0 and e.live_components_max > 64 else "")
        )
    if not e.memory_MB <= s.solver.max_memory_MB:
        raise ScenarioError(
            f"solver.max_memory_MB = {s.solver.max_memory_MB:g} is exceeded: estimated {e.memory_MB:.3g} MB "
            f"from {why}; raise solver.max_memory_MB to run it anyway, or raise solver.max_step_s / "
            "launch.q0_m, or shorten launch.t_final_s"
        )
    return e
