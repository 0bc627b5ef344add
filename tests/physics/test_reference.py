"""Tests of the plain reference simulator (mdep_env.physics.reference).

Small, cheap scenarios (a sail of 0.1..1 g, 1e11 W, q0 = 1e8 m: a round trip of
0.67 s, several of them in a few seconds) so that the whole file runs in seconds.
Run with ``pytest -s`` to see the observed convergence orders.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from mdep_env.physics import reference_scenario as rs
from mdep_env.physics.constants import C_M_S as C
from mdep_env.physics.reference import reference_launch
from mdep_env.scenario import load_scenario

W_L = 2.0 * math.pi * C / 1064e-9
P0 = 1e11


def ideal_sail(w):
    return 1.0, 0.0


def ideal_ground(w, t_m):
    return 1.0


def dep_ground(w, t_m):
    return 0.0


def cavity(dt_s, **overrides):
    """A cheap cavity launch: M = 0.1 g, 1e11 W, q0 = 1e8 m, 5 s (about 6 round trips)."""
    kw = dict(mass_kg=1e-4, q0_m=1e8, t_final_s=5.0, omega_L_rad_s=W_L, laser_power_W=lambda te: P0,
              sail_RA=ideal_sail, ground_R=ideal_ground)
    kw.update(overrides)
    return reference_launch(dt_s=dt_s, **kw)


def observed_orders(errors):
    return [math.log2(a / b) for a, b in zip(errors[:-1], errors[1:], strict=True)]


# ---------------------------------------------------------------- (1) DEP


def dep_closed_form_t(beta, mass, power):
    """Kulkarni et al. 2018: time to reach beta under F = 2 P D / c from rest."""
    return mass * C**2 / (6.0 * power) * (math.sqrt(1.0 + beta) * (2.0 - beta) / (1.0 - beta) ** 1.5 - 2.0)


def dep_closed_form_beta(t, mass, power):
    if t == 0.0:
        return 0.0
    return brentq(lambda b: dep_closed_form_t(b, mass, power) - t, 0.0, 1.0 - 1e-12, xtol=1e-16, rtol=1e-15)


def test_dep_matches_closed_form_with_fourth_order():
    # t_rel = M c^2 / P = 900 s; at 300 s beta = 0.39 (relativistic). q0 is so large that
    # nothing comes back within t_final: the force is 2 P D / c throughout.
    mass, T = 1e-3, 300.0
    errors = []
    for n in (8, 16, 32, 64):
        r = reference_launch(mass_kg=mass, q0_m=1e11, t_final_s=T, omega_L_rad_s=W_L,
                             laser_power_W=lambda te: P0, sail_RA=ideal_sail, ground_R=dep_ground,
                             dt_s=T / n)
        exact = np.array([dep_closed_form_beta(t, mass, P0) for t in r.t_s])
        errors.append(float(np.max(np.abs(r.beta - exact))))
        assert r.n_created == 1
    orders = observed_orders(errors)
    print(f"\nDEP closed form: max |beta - beta_exact| = {errors}, observed orders {orders}")
    assert r.beta[-1] == pytest.approx(0.392, abs=1e-3)
    assert errors[-1] < 2e-10
    assert all(3.8 < p < 4.3 for p in orders)


def test_dep_with_round_trips_is_still_single_reflection():
    # Same physics with a short cavity: the returning light is lost at M_DE (R_DE = 0), so
    # component 1 arrives with zero power and is not created; beta(t) is the closed form.
    mass, T = 1e-3, 20.0
    r = reference_launch(mass_kg=mass, q0_m=1e8, t_final_s=T, omega_L_rad_s=W_L,
                         laser_power_W=lambda te: P0, sail_RA=ideal_sail, ground_R=dep_ground, dt_s=0.1)
    assert r.n_created == 1
    i1 = int(np.flatnonzero(r.t_s == r.sink_front_s)[0])  # the front of component 1 is a node
    assert C * r.sink_front_s == pytest.approx(1e8 + r.q_m[i1], rel=1e-15)
    exact = np.array([dep_closed_form_beta(t, mass, P0) for t in r.t_s])
    assert np.max(np.abs(r.beta - exact)) < 1e-13
    # All reflected light left through M_DE or is on its way there.
    assert r.ledger_residual_J == pytest.approx(0.0, abs=1e-11 * r.emitted_J)


# -------------------------------------------------- (2) seed convention k = 1


@pytest.mark.parametrize("k", [1, 2])
def test_ideal_mirrors_power_ratio(k):
    """k = 1: P_i / P_0 = w_i / w_L (seed); k = 2: P_i / P_0 = (w_i / w_L)^2 (Einstein)."""
    r = cavity(0.025, k=k)
    assert r.n_created >= 5
    assert r.beta[-1] > 0.2
    checked = 0
    for comps in r.components:
        P_0, w_0 = comps[0]
        assert w_0 == W_L
        for P_i, w_i in comps[1:]:
            assert P_i / P_0 == pytest.approx((w_i / W_L) ** k, rel=1e-10)
            checked += 1
    assert checked > 500
    # the frequencies really are Doppler shifted (not a trivial check)
    assert r.components[-1][-1][1] / W_L < 0.6


# ------------------------------------------------------------ (3) arrivals


def test_first_arrival_at_rest_is_two_q0_over_c():
    # A sail that does not move (huge mass): t_1 = 2 q0 / c, t_i = i 2 q0 / c.
    r = cavity(0.05, mass_kg=1e20, t_final_s=3.0)
    t_i = r.arrival_times_s
    assert len(t_i) == 5  # 0, 0.667, 1.334, 2.001, 2.668
    assert t_i[0] == 0.0
    np.testing.assert_allclose(t_i, np.arange(5) * 2e8 / C, rtol=1e-14, atol=0)


@pytest.mark.parametrize("delay", ["exact", "approx"])
def test_arrival_times_satisfy_the_delay_equation(delay):
    r = cavity(0.025, delay=delay)
    t_i = r.arrival_times_s
    idx = [int(np.flatnonzero(r.t_s == t)[0]) for t in t_i]  # every arrival is a node
    q, beta = r.q_m[idx], r.beta[idx]
    assert len(t_i) == 6
    if delay == "exact":
        # light leaving the sail at t_{i-1} returns at t_i: c (t_i - t_{i-1}) = q(t_{i-1}) + q(t_i)
        np.testing.assert_allclose(C * np.diff(t_i), q[:-1] + q[1:], rtol=1e-14)
        # starting at rest, t_1 exceeds 2 q0 / c only by the distance the sail moved meanwhile
        assert t_i[1] - 2e8 / C == pytest.approx((q[1] - 1e8) / C, rel=1e-9)
        assert t_i[1] > 2e8 / C
    else:
        np.testing.assert_allclose(np.diff(t_i), 2.0 * q[1:] / (C * (1.0 + beta[1:])), rtol=1e-14)


# ---------------------------------------------- uniform motion: analytic chain


@pytest.mark.parametrize("delay", ["exact", "approx"])
def test_uniform_motion_matches_the_analytic_recursion(delay):
    """A sail coasting at beta = 0.1 (huge mass): the delay chain in closed form.

    With q = q0 + v t, tau(t) = ((c - v) t - 2 q0) / (c + v) for both delay forms, and
    P_i(t) = P_L(t_e) (R_S D^k R_DE)^i with t_e the emission time of the chain.
    """
    beta, q0, k = 0.1, 1e8, 2
    v = beta * C
    D = (1.0 - beta) / (1.0 + beta)
    R_S, R_DE = 0.93, 0.85

    def laser(te):
        return P0 * (1.0 + 0.3 * (te + q0 / C)) * (1.0 + 0.1 * math.sin(5.0 * te))

    r = reference_launch(mass_kg=1e20, q0_m=q0, beta0=beta, t_final_s=5.0, omega_L_rad_s=W_L,
                         laser_power_W=laser, sail_RA=lambda w: (R_S, 0.01),
                         ground_R=lambda w, t: R_DE, k=k, delay=delay, dt_s=0.05)

    def tau(t):
        return ((C - v) * t - 2.0 * q0) / (C + v)

    arrivals = [0.0]
    while True:
        nxt = ((C + v) * arrivals[-1] + 2.0 * q0) / (C - v)
        if nxt > 5.0:
            break
        arrivals.append(nxt)
    np.testing.assert_allclose(r.arrival_times_s, arrivals, rtol=1e-13)

    def analytic(t):
        out, s = [], t
        for i in range(len(arrivals)):
            if t < r.arrival_times_s[i]:  # (equal to `arrivals` to 1e-13; exact at the nodes)
                break
            te = s - (q0 + v * s) / C
            out.append((laser(te) * (R_S * D**k * R_DE) ** i, W_L * D**i))
            s = tau(s)
        return out

    nodes = range(1, len(r.t_s), 7)
    times = [r.t_s[n] for n in nodes] + list(np.linspace(0.01, 4.99, 23))
    values = [r.components[n] for n in nodes] + [r.components_at(t) for t in np.linspace(0.01, 4.99, 23)]
    for t, got in zip(times, values, strict=True):
        want = analytic(t)
        assert len(got) == len(want)
        for (P, w), (P_a, w_a) in zip(got, want, strict=True):
            assert P == pytest.approx(P_a, rel=1e-13)
            assert w == pytest.approx(w_a, rel=1e-14)


# ----------------------------------------------------------- (4) energy


def test_energy_ledger_ideal_mirrors_k2_closes_to_rk4_accuracy():
    """emitted = kinetic + in flight (nothing leaves an ideal cavity), error ~ dt^4."""
    residuals = []
    for dt in (0.1, 0.05, 0.025):
        r = cavity(dt)
        residuals.append(abs(r.ledger_residual_J) / r.emitted_J)
        assert r.absorbed_J == r.transmitted_J == r.spilled_sail_J == r.dropped_J == 0.0
        assert r.left_ground_J == 0.0
    print(f"\nideal cavity, k=2: |ledger residual| / emitted = {residuals}, "
          f"orders {observed_orders(residuals)}")
    assert r.kinetic_J / r.emitted_J > 0.3  # the ledger is far from trivial
    assert r.in_flight_J / r.emitted_J > 0.3
    assert residuals[-1] < 1e-10
    assert residuals[0] / residuals[-1] > 100.0
    # work-energy theorem: integral of F v dt = (gamma - 1) M c^2
    assert r.work_J == pytest.approx(r.kinetic_J, rel=1e-10)


def test_cavity_motion_converges_with_fourth_order():
    betas = [cavity(dt).beta[-1] for dt in (0.1, 0.05, 0.025, 0.0125)]
    diffs = [abs(a - b) for a, b in zip(betas[:-1], betas[1:], strict=True)]
    orders = observed_orders(diffs)
    print(f"\nideal cavity: beta(T) = {betas}, successive differences {diffs}, orders {orders}")
    assert all(3.7 < p < 4.5 for p in orders)


def test_k1_ledger_excess_equals_kinetic_energy():
    """With k = 1 the sail sends back all it receives: the books exceed the emission by KE."""
    r = cavity(0.025, k=1)
    assert r.ledger_residual_J == pytest.approx(-r.kinetic_J, rel=1e-9)


def test_approximate_delay_is_measurable():
    exact, approx = cavity(0.025), cavity(0.025, delay="approx")
    assert abs(approx.beta[-1] - exact.beta[-1]) / exact.beta[-1] > 1e-4
    assert abs(exact.ledger_residual_J) / exact.emitted_J < 1e-10
    assert abs(approx.ledger_residual_J) / approx.emitted_J > 1e-5


def lossy(dt_s, power_tol=0.0, **kw):
    """Every loss channel at once: absorbing, transmitting sail; M_DE with fill factor 0.9 and a
    high-pass cut-off at 0.75 w_L (components die); optimal-focus diffraction both ways; a laser
    step at ground time 1 s."""
    phi, dd = 2.0, 406.0  # phi and d_S * d_DE [m^2]: F_up = 0.989 at q0, 0.245 at 4 q0

    def F(q, w, t_g=0.0):
        return 1.0 - math.exp(-0.5 * (dd * w / (4.0 * phi * C * q)) ** 2)

    return cavity(dt_s, laser_power_W=lambda te: P0 if te < 1.0 else 0.5 * P0, ground_breaks_s=[1.0],
                  sail_RA=lambda w: (0.95, 0.02), ground_R=lambda w, t: 0.9 if w >= 0.75 * W_L else 0.0,
                  f_up=F, f_down=F, power_tol=power_tol, **kw)


def test_energy_ledger_closes_with_every_loss_channel():
    res = [lossy(dt) for dt in (0.05, 0.025)]
    r = res[-1]
    assert len(r.event_times_s) >= 3  # cut-off deaths, located and stepped onto
    assert r.components[-1][-1][0] == 0.0  # the last component is below the cut-off
    for name in ("absorbed_J", "transmitted_J", "spilled_sail_J", "left_ground_J", "spilled_ground_J",
                 "in_flight_laser_J", "in_flight_up_J", "in_flight_down_J"):
        assert getattr(r, name) > 1e-3 * r.emitted_J, name
    residuals = [abs(x.ledger_residual_J) / x.emitted_J for x in res]
    print(f"\nlossy cavity: |ledger residual| / emitted = {residuals}")
    assert residuals[-1] < 1e-10
    assert r.work_J == pytest.approx(r.kinetic_J, rel=1e-9)
    # the two step sizes agree on the motion to RK4 accuracy
    assert res[0].beta[-1] == pytest.approx(r.beta[-1], rel=1e-9)


def test_laser_schedule_and_mirror_change_keep_fourth_order():
    """Laser off at ground time 3 s, M_DE reflectance 0.9 -> 0.5 at ground time 2 s (listed)."""

    def run(dt):
        return cavity(dt, laser_power_W=lambda te: P0 if te < 3.0 else 0.0, ground_breaks_s=[2.0, 3.0],
                      ground_R=lambda w, t_m: 0.9 if t_m < 2.0 else 0.5, sail_RA=lambda w: (0.97, 0.01))

    res = [run(dt) for dt in (0.1, 0.05, 0.025, 0.0125)]
    diffs = [abs(a.beta[-1] - b.beta[-1]) for a, b in zip(res[:-1], res[1:], strict=True)]
    orders = observed_orders(diffs)
    residuals = [abs(x.ledger_residual_J) / x.emitted_J for x in res]
    print(f"\nschedule: beta differences {diffs}, orders {orders}; ledger residuals {residuals}")
    assert all(3.5 < p < 4.5 for p in orders)
    assert residuals[-1] < 1e-11
    assert res[-1].emitted_J == pytest.approx(P0 * (3.0 + 1e8 / C), rel=1e-13)


def test_power_tolerance_books_dropped_energy():
    r = lossy(0.025, power_tol=0.2)
    full = lossy(0.025)
    assert r.dropped_J > 1e-3 * r.emitted_J
    assert r.n_created < full.n_created
    assert abs(r.ledger_residual_J) / r.emitted_J < 1e-10
    assert r.beta[-1] < full.beta[-1]


def test_step_larger_than_round_trip_is_refused():
    with pytest.raises(ValueError):
        cavity(1.0)


def test_round_trip_fraction_steps_keep_fourth_order():
    """Steps of a fixed fraction r of the round trip 2q/c (they grow as the sail recedes)."""

    def run(r):
        return lossy(math.inf, round_trip_fraction=r)

    res = [run(r) for r in (0.2, 0.1, 0.05, 0.025)]
    diffs = [abs(a.beta[-1] - b.beta[-1]) for a, b in zip(res[:-1], res[1:], strict=True)]
    orders = observed_orders(diffs)
    steps = [x.n_steps for x in res]
    print(f"\nround-trip-fraction steps: beta differences {diffs}, orders {orders}, steps {steps}")
    assert all(3.5 < p < 4.5 for p in orders)
    assert abs(res[-1].ledger_residual_J) / res[-1].emitted_J < 1e-10
    with pytest.raises(ValueError, match="round_trip_fraction"):
        run(0.6)


# ------------------------------------------- (5) the scenario's optics, mirrors and controls


def test_capture_fraction_closed_forms():
    # a disc of diameter sqrt(2) w catches 1 - 1/e of a Gaussian beam of 1/e^2 radius w
    assert rs.capture_fraction(math.sqrt(2.0), 1.0) == pytest.approx(1.0 - math.exp(-1.0), rel=1e-15)
    # an unfocused emitter: the radius is sqrt(2) W at the Rayleigh range
    d_tx, phi = 30.0, 2.0
    waist = d_tx / (2 * phi)
    z_r = W_L * waist**2 / (2 * C)
    assert rs.beam_radius_m(z_r, W_L, d_tx, phi, math.inf) == pytest.approx(math.sqrt(2.0) * waist, rel=1e-14)
    # focused at the sail the radius is W z / z_R: commanded focus 1 = the seed's optimal focus
    opt = rs.Optics("gaussian", 2.0, d_tx, phi, lambda t: 1.0)
    foc = rs.Optics("gaussian_focus", 2.0, d_tx, phi, lambda t: 1.0)
    for q in (1e7, 3e7, 1e8):
        x = 2.0 * d_tx * W_L / (4.0 * phi * C * q)  # model.md section 4, written out once more
        assert opt.f_up(q, W_L, 0.0) == pytest.approx(1.0 - math.exp(-0.5 * x * x), rel=1e-13)
        assert opt.f_down(q, W_L) == pytest.approx(opt.f_up(q, W_L, 0.0), rel=1e-13)
        assert foc.f_up(q, W_L, 0.0) == pytest.approx(opt.f_up(q, W_L, 0.0), rel=1e-13)
    # defocusing loses light; the flat sail re-emits unfocused, so F_down < the optimal one
    defoc = rs.Optics("gaussian_focus", 2.0, d_tx, phi, lambda t: 0.9 if t < 1.0 else 1.2)
    assert defoc.f_up(3e7, W_L, 0.5) < foc.f_up(3e7, W_L, 0.5)
    assert defoc.f_up(3e7, W_L, 0.5) != defoc.f_up(3e7, W_L, 1.5)
    assert foc.f_down(3e7, W_L) < opt.f_down(3e7, W_L)
    kul = rs.Optics("kulkarni", 2.0, d_tx, phi, lambda t: 1.0)
    q1 = 2.0 * d_tx * W_L / (4.0 * math.pi * 1.22 * C)  # where the two regimes meet
    assert kul.f_up(0.5 * q1, W_L, 0.0) == 1.0
    assert kul.f_up(2.0 * q1, W_L, 0.0) == pytest.approx(0.25, rel=1e-13)


def test_controls_hold_from_their_ground_time():
    c = rs.GroundControls(-0.1, {"power_fraction": 1.0, "cutoff_ratio": 0.5, "focus_ratio": 1.0},
                          [(1.0, {"power_fraction": 0.5}), (2.0, {"cutoff_ratio": 0.8})])
    assert c.value("power_fraction", 0.999) == 1.0
    assert c.value("power_fraction", 1.0) == 0.5
    assert c.value("power_fraction", 5.0) == 0.5
    assert c.value("cutoff_ratio", 1.5) == 0.5 and c.value("cutoff_ratio", 2.0) == 0.8
    assert c.breaks_s == [1.0, 2.0]
    with pytest.raises(ValueError, match="time order"):
        rs.GroundControls(0.0, {"power_fraction": 1, "cutoff_ratio": 1, "focus_ratio": 1}, [(2.0, {}), (1.0, {})])
    with pytest.raises(ValueError, match="allowed"):
        rs.GroundControls(0.0, {"power_fraction": 1, "cutoff_ratio": 1, "focus_ratio": 1}, [(1.0, {"power": 1})])


def test_mirrors_from_the_scenario():
    base = {"sail.mirror": "band", "sail.reflectance": 0.9, "sail.absorptance": 0.05, "sail.band_lo_ratio": 0.8,
            "sail.band_hi_ratio": 1.05, "ground_mirror.fill_factor": 0.9}
    s = load_scenario("seed", base)
    sail = rs.sail_response(s)
    assert sail(0.9 * W_L) == (0.9, 0.05) and sail(0.79 * W_L) == (0.0, 0.0) and sail(1.05 * W_L) == (0.0, 0.0)
    c = rs.GroundControls(-0.1, {"power_fraction": 1.0, "cutoff_ratio": 0.5, "focus_ratio": 1.0},
                          [(1.0, {"cutoff_ratio": 0.7})])
    ground = rs.ground_response(s, c)
    assert ground(0.6 * W_L, 0.5) == 0.9 and ground(0.6 * W_L, 1.0) == 0.0 and ground(0.4 * W_L, 0.5) == 0.0
    lossy_de = rs.ground_response(load_scenario("seed", {"ground_mirror.mirror": "constant",
                                                         "ground_mirror.reflectance": 0.8}), c)
    assert lossy_de(0.1 * W_L, 0.0) == pytest.approx(0.72, rel=1e-15)
    with pytest.raises(ValueError, match="sail.mirror"):
        rs.reference_for_scenario(load_scenario("seed", {"sail.mirror": "M_S1"}))


def test_laser_step_after_the_last_creation_keeps_the_order():
    """A laser step whose wave reaches the highest components after they died (seed 0's kinds,
    perfect sail, the power changes only): the kinks it leaves must still be stepped onto.
    Pruning each successor chain one level after the last live component cost 1.3e-8 here."""
    s0, steps0 = rs.randomised_launch(0)
    perfect = {"sail.mirror": "perfect", "sail.reflectance": 1.0, "sail.absorptance": 0.0}
    perfect.update({"sail.band_lo_ratio": 0.5, "sail.band_hi_ratio": 1.0})  # the fields a perfect sail does not read
    s = s0.replace({**perfect, "launch.t_final_s": 2.3})
    steps = [(t, {"power_fraction": c["power_fraction"]}) for t, c in steps0 if t < 2.3]
    coarse, fine = (rs.reference_for_scenario(s, steps, round_trip_fraction=r) for r in (0.4, 0.2))
    assert fine.sink_front_s < 2.0  # no component is created after ~1.9 s
    change = abs(coarse.beta[-1] - fine.beta[-1]) / fine.beta[-1]
    print(f"\nlaser step after the last creation: Delta v change per halving {change:.2e}")
    assert change < 1e-10
    assert abs(fine.ledger_residual_J) < 1e-10 * fine.emitted_J
