"""A scenario, its controls and its optics as the reference solver sees them, and the side-by-side check.

:func:`mdep_env.physics.reference.reference_launch` takes the physics as plain
callables. This module builds those callables from a validated scenario and a
control schedule, *written again from model.md* rather than taken from the
fast path: the capture fractions of section 4 (:func:`capture_fraction`,
:func:`beam_radius_m`, :class:`Optics`), the mirrors of section 5 for the
kinds the fast path models in closed form (perfect, constant and band sails;
high-pass, constant and absent ground mirrors), and the piecewise-constant
ground controls (laser power fraction, cut-off, focus). Nothing here imports
``diffraction``, ``mirrors``, ``kernel`` or ``cavity``, except
:func:`compare_with_fast`, which runs the fast path through its public API
(``Simulator``) and returns both results side by side. Tabulated multilayer
mirrors are not covered (the fast path reads them from a resampled table).
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from mdep_env.physics.reference import ReferenceResult, reference_launch
from mdep_env.scenario import Scenario

C = 299_792_458.0
"""Speed of light, m/s (written here too: nothing numeric is shared with the fast path)."""

ControlStep = tuple[float, Mapping[str, float]]
"""(ground time s, {"power_fraction": ..., "cutoff_ratio": ..., "focus_ratio": ...}) from then on."""


# --------------------------------------------------------------------------- section 4


def capture_fraction(d_rx_m: float, radius_m: float) -> float:
    """Fraction of a Gaussian beam of 1/e^2 intensity radius ``radius_m`` on a disc of diameter ``d_rx_m``.

    The intensity is I(r) = I0 exp(-2 r^2 / w^2); its integral over r < d/2,
    normalised, is 1 - exp(-(1/2) (d / w)^2).
    """
    return 1.0 - math.exp(-0.5 * (d_rx_m / radius_m) ** 2)


def beam_radius_m(z_m: float, omega_rad_s: float, d_tx_m: float, phi: float, z_focus_m: float) -> float:
    """1/e^2 radius at distance ``z_m`` of the beam of an emitter of diameter ``d_tx_m`` focused at ``z_focus_m``.

    Waist radius W = d_tx / (2 phi), Rayleigh range z_R = omega W^2 / (2 c),
    w(z) = W sqrt((1 - z/z_f)^2 + (z/z_R)^2); ``z_focus_m = inf`` is an unfocused emitter.
    """
    waist = d_tx_m / (2.0 * phi)
    z_rayleigh = omega_rad_s * waist**2 / (2.0 * C)
    defocus = 0.0 if z_focus_m == z_m else 1.0 - z_m / z_focus_m
    return waist * math.hypot(defocus, z_m / z_rayleigh)


@dataclass(frozen=True)
class Optics:
    """Capture fractions F_up (array or M_DE -> sail) and F_down (sail -> M_DE), model.md section 4.

    Attributes
    ----------
    mode : "none", "gaussian" (optimal focus z_f = z, both ways), "gaussian_focus"
        (the array and M_DE focus at z_f = focus_ratio * q, the flat sail re-emits
        unfocused), or "kulkarni" (min{(d_DE d_S omega / (4 pi 1.22 c q))^2, 1}).
    d_sail_m, d_array_m : mirror diameters, m.
    phi : truncation ratio of the emitter (W = d_tx / (2 phi)).
    focus_ratio : z_f / q as a function of the ground time the light leaves x = 0 (s).
    """

    mode: str
    d_sail_m: float
    d_array_m: float
    phi: float
    focus_ratio: Callable[[float], float]

    def __post_init__(self) -> None:
        if self.mode not in ("none", "gaussian", "gaussian_focus", "kulkarni"):
            raise ValueError(f"diffraction = {self.mode!r} is not allowed; allowed none, gaussian, "
                             "gaussian_focus, kulkarni")

    def f_up(self, q_m: float, omega_rad_s: float, t_ground_s: float) -> float:
        """Fraction of the light leaving x = 0 at ``t_ground_s`` that lands on the sail at ``q_m``."""
        if self.mode == "none":
            return 1.0
        if self.mode == "gaussian":
            # z_f = z: w(z) = W z / z_R = 2 c z / (omega W)
            radius = 2.0 * C * q_m / (omega_rad_s * self.d_array_m / (2.0 * self.phi))
            return capture_fraction(self.d_sail_m, radius)
        if self.mode == "gaussian_focus":
            z_f = self.focus_ratio(t_ground_s) * q_m
            return capture_fraction(self.d_sail_m, beam_radius_m(q_m, omega_rad_s, self.d_array_m, self.phi, z_f))
        return self._kulkarni(q_m, omega_rad_s)

    def f_down(self, q_m: float, omega_rad_s: float) -> float:
        """Fraction of the light the sail reflects at ``q_m`` (lab frequency ``omega_rad_s``) that lands on M_DE."""
        if self.mode == "none":
            return 1.0
        if self.mode == "gaussian":
            radius = 2.0 * C * q_m / (omega_rad_s * self.d_sail_m / (2.0 * self.phi))
            return capture_fraction(self.d_array_m, radius)
        if self.mode == "gaussian_focus":
            radius = beam_radius_m(q_m, omega_rad_s, self.d_sail_m, self.phi, math.inf)
            return capture_fraction(self.d_array_m, radius)
        return self._kulkarni(q_m, omega_rad_s)

    def _kulkarni(self, q_m: float, omega_rad_s: float) -> float:
        x = self.d_array_m * self.d_sail_m * omega_rad_s / (4.0 * math.pi * 1.22 * C * q_m)
        return min(x * x, 1.0)


# --------------------------------------------------------------------------- controls


class GroundControls:
    """Piecewise-constant ground controls: the value set at ground time g holds from g on.

    Parameters
    ----------
    t0_s : ground time the laser is switched on (-q0/c), s.
    initial : the launch's controls {"power_fraction", "cutoff_ratio", "focus_ratio"}.
    schedule : later changes [(ground time s, {name: value}), ...] in time order.
    """

    NAMES = ("power_fraction", "cutoff_ratio", "focus_ratio")

    def __init__(self, t0_s: float, initial: Mapping[str, float], schedule: Sequence[ControlStep] = ()) -> None:
        self.times_s = [float(t0_s)]
        self.values = [{n: float(initial[n]) for n in self.NAMES}]
        for g, change in schedule:
            unknown = set(change) - set(self.NAMES)
            if unknown:
                raise ValueError(f"control {sorted(unknown)} is not allowed; allowed {list(self.NAMES)}")
            if g < self.times_s[-1]:
                raise ValueError(f"control time {g!r} s is before {self.times_s[-1]!r} s; allowed in time order")
            new = dict(self.values[-1])
            new.update({n: float(v) for n, v in change.items()})
            self.times_s.append(float(g))
            self.values.append(new)

    def value(self, name: str, t_ground_s: float) -> float:
        """Control ``name`` in force at ground time ``t_ground_s``."""
        i = bisect.bisect_right(self.times_s, t_ground_s) - 1
        return self.values[max(i, 0)][name]

    @property
    def breaks_s(self) -> list[float]:
        """Ground times at which some control changes."""
        return self.times_s[1:]


# --------------------------------------------------------------------------- section 5


def sail_response(s: Scenario) -> Callable[[float], tuple[float, float]]:
    """(R_S, A_S) of the sail at a sail-frame angular frequency (rad/s)."""
    sail = s.sail
    w_l = 2.0 * math.pi * C / s.laser.wavelength_m
    if sail.mirror == "perfect":
        return lambda w: (1.0, 0.0)
    if sail.mirror == "constant":
        r, a = float(sail.reflectance), float(sail.absorptance)
        return lambda w: (r, a)
    if sail.mirror == "band":
        lo, hi = sail.band_lo_ratio * w_l, sail.band_hi_ratio * w_l
        r, a = float(sail.reflectance), float(sail.absorptance)
        # outside its band the ideal band sail neither reflects nor absorbs
        return lambda w: (r, a) if lo <= w < hi else (0.0, 0.0)
    raise ValueError(f"sail.mirror = {sail.mirror!r} is not covered by the reference; allowed perfect, "
                     "constant, band")


def ground_response(s: Scenario, controls: GroundControls) -> Callable[[float, float], float]:
    """R_DE(omega_lab, t_m) = b r_DE(omega) of M_DE when the light meets it at ground time t_m (s)."""
    g = s.ground_mirror
    w_l = 2.0 * math.pi * C / s.laser.wavelength_m
    b = float(g.fill_factor)
    if g.mirror == "none":
        return lambda w, t_m: 0.0
    if g.mirror == "constant":
        r = b * float(g.reflectance)
        return lambda w, t_m: r
    if g.mirror == "highpass":
        return lambda w, t_m: b if w >= controls.value("cutoff_ratio", t_m) * w_l else 0.0
    raise ValueError(f"ground_mirror.mirror = {g.mirror!r} is not covered by the reference; allowed none, "
                     "constant, highpass")


# --------------------------------------------------------------------------- the launch


def reference_for_scenario(s: Scenario, schedule: Sequence[ControlStep] = (), *,
                           round_trip_fraction: float = 0.05, dt_max_s: float = math.inf) -> ReferenceResult:
    """Run the reference solver on scenario ``s`` with ground controls changing per ``schedule``.

    The step at sail distance q is min(dt_max_s, round_trip_fraction * 2 q / c)
    (prescribed, halved for the convergence check). Mass, sail diameter and laser
    frequency are recomputed from the scenario's fields (model.md section 1).
    """
    if not s.model.recursion_doppler:
        raise ValueError("model.recursion_doppler = False is not covered by the reference; allowed True")
    m_sail = s.sail.mass_kg
    mass = m_sail * (1.0 + s.sail.payload_ratio)
    d_sail = 2.0 * math.sqrt(m_sail / (s.sail.areal_density_kg_m2 * math.pi))
    w_l = 2.0 * math.pi * C / s.laser.wavelength_m
    q0 = s.launch.q0_m
    p0 = s.laser.power_W
    controls = GroundControls(-q0 / C, {"power_fraction": s.launch.power_fraction,
                                        "cutoff_ratio": s.ground_mirror.cutoff_ratio,
                                        "focus_ratio": s.launch.focus_ratio}, schedule)
    optics = Optics(s.model.diffraction, d_sail, s.laser.array_diameter_m, s.laser.truncation_phi,
                    lambda t_g: controls.value("focus_ratio", t_g))
    k = {"einstein": 2, "seed": 1}[s.model.convention]
    return reference_launch(
        mass_kg=mass, q0_m=q0, t_final_s=s.launch.t_final_s, omega_L_rad_s=w_l,
        laser_power_W=lambda t_e: p0 * controls.value("power_fraction", t_e),
        sail_RA=sail_response(s), ground_R=ground_response(s, controls), f_up=optics.f_up,
        f_down=optics.f_down, k=k, delay=s.model.delay, dt_s=dt_max_s, round_trip_fraction=round_trip_fraction,
        power_tol=s.solver.power_tol, ground_breaks_s=controls.breaks_s, laser_power_max_W=p0,
    )


# --------------------------------------------------------------------------- the check


LEDGER_TERMS = ("emitted", "kinetic", "absorbed", "transmitted", "spilled_sail", "lost_ground", "left_cavity",
                "dropped", "in_flight_up", "in_flight_down", "in_flight")
"""Ledger terms compared, J. in_flight_up: laser light and M_DE's reflection on the way to the sail."""


@dataclass
class Comparison:
    """The fast path and the reference on one launch.

    Attributes
    ----------
    delta_v_fast, delta_v_reference : final beta of each.
    ledger_fast, ledger_reference : {term: J} for :data:`LEDGER_TERMS`.
    alive_fast, alive_reference, created_fast, created_reference : component counts at t_final.
    spectrum_fast, spectrum_reference : [(index, lab beam power W, sail-frame omega rad/s)] of the
        live components at t_final (left limit).
    wall_fast_s, wall_reference_s : wall times, s.
    reference : the full reference result.
    """

    delta_v_fast: float
    delta_v_reference: float
    ledger_fast: dict[str, float]
    ledger_reference: dict[str, float]
    alive_fast: int
    alive_reference: int
    created_fast: int
    created_reference: int
    spectrum_fast: list[tuple[int, float, float]]
    spectrum_reference: list[tuple[int, float, float]]
    wall_fast_s: float
    wall_reference_s: float
    reference: ReferenceResult

    @property
    def delta_v_rel_diff(self) -> float:
        """|Delta v fast - Delta v reference| / Delta v reference."""
        return abs(self.delta_v_fast - self.delta_v_reference) / abs(self.delta_v_reference)

    def ledger_diff(self) -> dict[str, float]:
        """|fast - reference| / emitted energy, per ledger term."""
        em = self.ledger_reference["emitted"]
        return {n: abs(self.ledger_fast[n] - self.ledger_reference[n]) / em for n in LEDGER_TERMS}

    def spectrum_diff(self) -> tuple[float, float]:
        """Largest relative differences (power, frequency) over the live components; inf if the sets differ."""
        if [c[0] for c in self.spectrum_fast] != [c[0] for c in self.spectrum_reference]:
            return math.inf, math.inf
        pairs = list(zip(self.spectrum_fast, self.spectrum_reference, strict=True))
        dp = max((abs(a[1] - b[1]) / b[1] for a, b in pairs), default=0.0)
        dw = max((abs(a[2] - b[2]) / b[2] for a, b in pairs), default=0.0)
        return dp, dw


def reference_ledger(r: ReferenceResult) -> dict[str, float]:
    """The reference's ledger under the names of :data:`LEDGER_TERMS`, J."""
    lost = r.left_ground_J
    return {
        "emitted": r.emitted_J, "kinetic": r.kinetic_J, "absorbed": r.absorbed_J, "transmitted": r.transmitted_J,
        "spilled_sail": r.spilled_sail_J, "lost_ground": lost,
        "left_cavity": r.transmitted_J + r.spilled_sail_J + lost, "dropped": r.dropped_J,
        "in_flight_up": r.in_flight_laser_J + r.in_flight_up_J, "in_flight_down": r.in_flight_down_J,
        "in_flight": r.in_flight_J,
    }


def compare_with_fast(s: Scenario, control_steps: Sequence[tuple[float, Mapping[str, float]]] = (), *,
                      round_trip_fraction: float = 0.05) -> Comparison:
    """Run the fast path (``Simulator``, controls set over intervals) and the reference on one launch.

    ``control_steps`` are [(t_s, {control: value}), ...]: the fast path is advanced
    to sail time t_s and given ``set_controls(ground_time_s=t_s, ...)`` there, as an
    agent would; the reference gets the same changes at the same ground times.
    """
    from mdep_env.physics.cavity import Simulator  # the path under test, only here

    sim = Simulator(s, record=None)
    wall = time.perf_counter()
    for t_s, change in control_steps:
        sim.advance_to(t_s)
        sim.set_controls(ground_time_s=t_s, **dict(change))
    sim.advance_to(s.launch.t_final_s)
    wall_fast = time.perf_counter() - wall
    res = sim.result()
    led = res.ledger
    ledger_fast = {
        "emitted": led.emitted_J, "kinetic": led.kinetic_J, "absorbed": led.absorbed_J,
        "transmitted": led.sail_transmitted_J, "spilled_sail": led.sail_spill_J, "lost_ground": led.ground_lost_J,
        "left_cavity": led.left_cavity_J, "dropped": led.dropped_J, "in_flight_up": led.in_flight_up_J,
        "in_flight_down": led.in_flight_down_J, "in_flight": led.in_flight_J,
    }
    spec = sim.spectrum()
    spectrum_fast = [(i, float(p), float(w))
                     for i, (p, w) in enumerate(zip(spec["power_W"], spec["omega_sail_rad_s"], strict=True)) if p > 0.0]

    ref = reference_for_scenario(s, [(t, dict(c)) for t, c in control_steps], round_trip_fraction=round_trip_fraction)
    beta_t = float(ref.beta[-1])
    sqrt_d = math.sqrt((1.0 - beta_t) / (1.0 + beta_t))
    spectrum_ref = [(i, p, sqrt_d * w) for i, (p, w) in enumerate(ref.components[-1]) if p > 0.0]
    return Comparison(
        delta_v_fast=res.delta_v_over_c, delta_v_reference=beta_t, ledger_fast=ledger_fast,
        ledger_reference=reference_ledger(ref), alive_fast=res.final.components_alive, alive_reference=ref.n_alive,
        created_fast=res.final.components_created, created_reference=ref.n_created, spectrum_fast=spectrum_fast,
        spectrum_reference=spectrum_ref, wall_fast_s=wall_fast, wall_reference_s=ref.runtime_s, reference=ref,
    )


# --------------------------------------------------------------------------- the scenario family


RANDOMISED_KINDS = (
    ("einstein", "exact", "band", "highpass", "gaussian_focus"),
    ("seed", "exact", "constant", "constant", "gaussian"),
    ("einstein", "approx", "constant", "highpass", "gaussian_focus"),
    ("seed", "approx", "band", "highpass", "gaussian"),
    ("einstein", "exact", "constant", "constant", "none"),
)
"""(convention, delay, sail, ground mirror, diffraction) of :func:`randomised_launch`, cycled by seed."""


def randomised_launch(seed: int) -> tuple[Scenario, list[tuple[float, dict[str, float]]]]:
    """A small relativistic launch with random mirror, optics and schedule parameters.

    The kinds (convention, delay, sail, M_DE, diffraction) cycle through
    :data:`RANDOMISED_KINDS` with ``seed``; the numbers are drawn from ``seed``:
    a 1 g sail of 0.1..0.3 g/m^2 (d_S 2.1..3.6 m) under 1e11 W (t_rel 900 s) from
    q0 = 2e7..5e7 m for 3..5 s (13..37 first round trips, beta reaches ~0.01-0.05);
    lossy sails R 0.9..0.99, A 0..0.02, band sails from 0.85..0.95 w_L (sail frame) to
    1.05 w_L; M_DE with b 0.8..0.95, a high-pass cut-off at 0.85..0.95 w_L (components die
    within the run) or r_DE 0.8..0.95; d_DE = 30 m, so z_R ~ 1.7e8 m > q and the commanded
    focus (0.9..1.2 q) matters; 2..3 control changes (laser power 0.3..1, cut-off, focus)
    at random lab times. Returns the scenario and ``[(t_s, {control: value}), ...]`` for
    :func:`compare_with_fast`.
    """
    import numpy as np

    from mdep_env.scenario import load_scenario

    convention, delay, sail, ground, diffraction = RANDOMISED_KINDS[seed % len(RANDOMISED_KINDS)]
    rng = np.random.default_rng(seed)
    t_final = float(rng.uniform(3.0, 5.0))
    ov: dict[str, object] = {
        "sail.mass_kg": 1e-3, "sail.areal_density_kg_m2": float(rng.uniform(1e-4, 3e-4)), "laser.power_W": 1e11,
        "laser.array_diameter_m": 30.0, "launch.q0_m": float(rng.uniform(2e7, 5e7)), "launch.t_final_s": t_final,
        "model.convention": convention, "model.delay": delay, "model.diffraction": diffraction,
        "solver.power_tol": 0.0, "sail.mirror": sail, "ground_mirror.mirror": ground,
        "ground_mirror.fill_factor": float(rng.uniform(0.8, 0.95)),
    }
    if sail != "perfect":
        ov["sail.reflectance"] = float(rng.uniform(0.9, 0.99))
        ov["sail.absorptance"] = float(rng.uniform(0.0, 0.02))
    if sail == "band":
        ov["sail.band_lo_ratio"] = float(rng.uniform(0.85, 0.95))
        ov["sail.band_hi_ratio"] = 1.05
    if ground == "highpass":
        ov["ground_mirror.cutoff_ratio"] = float(rng.uniform(0.85, 0.95))
    if ground == "constant":
        ov["ground_mirror.reflectance"] = float(rng.uniform(0.8, 0.95))
    if diffraction == "gaussian_focus":
        ov["launch.focus_ratio"] = float(rng.uniform(0.9, 1.2))
    steps = []
    for t_s in np.sort(rng.uniform(0.3, t_final - 0.3, size=int(rng.integers(2, 4)))):
        change = {"power_fraction": float(rng.uniform(0.3, 1.0))}
        if ground == "highpass":
            change["cutoff_ratio"] = float(rng.uniform(0.85, 0.95))
        if diffraction == "gaussian_focus":
            change["focus_ratio"] = float(rng.uniform(0.9, 1.2))
        steps.append((float(t_s), change))
    return load_scenario("seed", ov), steps
