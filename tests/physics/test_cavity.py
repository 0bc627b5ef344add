"""The cavity simulator against physics: closed forms, limits, the ledger, convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mdep_env.physics import closed_form as cf
from mdep_env.physics.cavity import Simulator, simulate
from mdep_env.physics.constants import C_M_S
from mdep_env.scenario import ScenarioError, load_scenario

SHORT = {"launch.t_final_s": 60.0}


def test_single_reflection_matches_closed_form():
    s = load_scenario("seed", {"ground_mirror.mirror": "none", "model.diffraction": "none",
                               "launch.t_final_s": 400.0})
    sim = Simulator(s, record=None)
    for t in (1.0, 10.0, 100.0, 400.0):
        st_ = sim.advance_to(t)
        exact = cf.dep_beta_of_time(t, s.laser.power_W, s.total_mass_kg)
        assert st_.beta == pytest.approx(exact, rel=1e-9)
        q_exact = cf.dep_position_of_time(t, s.launch.q0_m, s.laser.power_W, s.total_mass_kg)
        assert st_.q_m == pytest.approx(q_exact, rel=1e-9)


def test_single_reflection_lossy_sail_matches_closed_form():
    s = load_scenario("seed", {"ground_mirror.mirror": "none", "model.diffraction": "none",
                               "sail.mirror": "constant", "sail.reflectance": 0.8, "sail.absorptance": 0.1})
    r = Simulator(s, record=None).run()
    exact = cf.dep_beta_of_time(500.0, s.laser.power_W, s.total_mass_kg, reflect=0.8, absorb=0.1)
    assert r.delta_v_over_c == pytest.approx(exact, rel=1e-9)
    assert abs(r.ledger.relative_residual) < 1e-10


def test_instantaneous_limit_delta_to_zero():
    """No Doppler in the recursion, constant round-trip reflectance r: Delta -> 0 gives P0/(1-r).

    The deficit against the instantaneous closed form must shrink in proportion to q0 (the delay).
    """
    r_rt = 0.5
    base = {"ground_mirror.mirror": "constant", "ground_mirror.reflectance": r_rt, "ground_mirror.fill_factor": 1.0,
            "model.diffraction": "none", "model.recursion_doppler": False, "sail.mass_kg": 1.0,
            "sail.areal_density_kg_m2": 1.0, "laser.power_W": 1e9, "launch.t_final_s": 1.0,
            "solver.power_tol": 1e-14}
    exact = cf.instantaneous_beta_of_time(1.0, 1e9, r_rt, 1.0)
    deficits = []
    for q0 in (1e6, 1e5):
        res = simulate("seed", {**base, "launch.q0_m": q0}, record=None)
        deficits.append(1.0 - res.delta_v_over_c / exact)
    print("instantaneous-limit deficits", deficits)
    assert 0 < deficits[1] < deficits[0]
    assert deficits[0] / deficits[1] == pytest.approx(10.0, rel=0.1)


def test_ideal_seed_convention_power_tracks_frequency():
    """Convention 'seed', lossless ideal mirrors: P_i / P0 = w_i / w_L for every component at every node."""
    s = load_scenario("seed", {"model.convention": "seed", "ground_mirror.fill_factor": 1.0,
                               "ground_mirror.cutoff_ratio": 0.0, "model.diffraction": "none",
                               "launch.t_final_s": 20.0, "launch.q0_m": 3.5e8, "solver.power_tol": 0.0})
    r = Simulator(s, record="spectrum").run()
    D = (1 - r.beta) / (1 + r.beta)
    p = r.spectrum_power_W
    w_lab = r.spectrum_omega_sail_rad_s / np.sqrt(D)[:, None]
    mask = p > 0
    assert mask.sum(axis=1).max() >= 8  # many components alive
    ratio = (p[mask] / s.laser.power_W) / (w_lab[mask] / s.omega_L_rad_s)
    assert np.max(np.abs(ratio - 1.0)) < 1e-10


def test_arrival_times_follow_the_exact_delay():
    """Component 1 arrives at t_1 with c t_1 = q(0) + q(t_1), q from the closed-form DEP motion before it."""
    s = load_scenario("seed", {"ground_mirror.cutoff_ratio": 0.0, "model.diffraction": "none",
                               "launch.t_final_s": 2.0, "solver.power_tol": 0.0})
    P, M, q0 = s.laser.power_W, s.total_mass_kg, s.launch.q0_m
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if C_M_S * mid - q0 - cf.dep_position_of_time(mid, q0, P, M) < 0:
            lo = mid
        else:
            hi = mid
    t1 = 0.5 * (lo + hi)
    assert t1 > 2 * q0 / C_M_S  # the sail receded meanwhile
    sim = Simulator(s, record=None)
    sim.advance_to(t1 * (1 - 1e-9))
    assert len(sim.spectrum()["power_W"]) == 1
    sim.advance_to(t1 * (1 + 1e-9))
    assert len(sim.spectrum()["power_W"]) == 2


@st.composite
def ledger_case(draw):
    sail = draw(st.sampled_from(["perfect", "constant", "band"]))
    ground = draw(st.sampled_from(["highpass", "constant", "none"]))
    diff = draw(st.sampled_from(["none", "gaussian", "gaussian_focus"]))
    ov = {"sail.mirror": sail, "ground_mirror.mirror": ground, "model.diffraction": diff,
          "launch.t_final_s": draw(st.sampled_from([30.0, 80.0])),
          "launch.q0_m": draw(st.sampled_from([3.5e7, 1e8])),
          "laser.array_diameter_m": draw(st.sampled_from([3e4, 3e2]))}
    # only the fields the chosen ground mirror reads (the others are refused by the scenario)
    if ground != "none":
        ov["ground_mirror.fill_factor"] = draw(st.floats(0.5, 1.0))
    if ground == "highpass":
        ov["ground_mirror.cutoff_ratio"] = draw(st.sampled_from([0.0, 0.5, 0.8]))
    if ground == "constant":
        ov["ground_mirror.reflectance"] = draw(st.floats(0.3, 1.0))
    if sail == "constant":
        r = draw(st.floats(0.3, 0.99))
        ov["sail.reflectance"] = r
        ov["sail.absorptance"] = draw(st.floats(0.0, 1.0 - r))
    if sail == "band":
        ov["sail.band_lo_ratio"] = draw(st.sampled_from([0.5, 0.9]))
        ov["sail.reflectance"] = 0.95
        ov["sail.absorptance"] = 0.01
    n = draw(st.integers(1, 6))
    times = sorted(draw(st.lists(st.floats(0.5, 60.0), min_size=n, max_size=n, unique=True)))
    sched = [(t, {"power_fraction": draw(st.floats(0.0, 1.0)), "cutoff_ratio": draw(st.floats(0.3, 1.0)),
                  "focus_ratio": draw(st.floats(0.5, 2.0))}) for t in times]
    return ov, sched


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ledger_case())
def test_ledger_closes_einstein(case):
    ov, sched = case
    res = simulate("seed", ov, schedule=sched, record=None)
    led = res.ledger
    assert led.emitted_J > 0
    assert abs(led.relative_residual) < 1e-8, (ov, sched, led)
    for v in (led.kinetic_J, led.absorbed_J, led.sail_transmitted_J, led.sail_spill_J, led.ground_lost_J,
              led.dropped_J, led.in_flight_up_J, led.in_flight_down_J):
        assert v >= -1e-9 * led.emitted_J


# A band sail whose components leave the band one after the other (0.9-1 w_L, no cut-off, b = 1) and a
# laser cut: out-of-band components carry most of the power through the sail and no force. On the
# main before this test the ledger closed only to 2.2e-8 at rtol 1e-9 and 1.2e-8 at rtol 1e-10: stage 6
# of a step ending on an edge landed past it, and the transmitted power's kinks were straddled. The
# same launch with a perfect sail closes to ~1e-10 at rtol 1e-10; the bar is 10 x rtol.
BAND_EDGES = {"sail.mirror": "band", "sail.reflectance": 0.95, "sail.absorptance": 0.01,
              "sail.band_lo_ratio": 0.9, "ground_mirror.mirror": "highpass", "ground_mirror.fill_factor": 1.0,
              "ground_mirror.cutoff_ratio": 0.0, "model.diffraction": "none", "launch.t_final_s": 30.0}


@pytest.mark.parametrize("rtol", [1e-9, 1e-10])
@pytest.mark.parametrize("cut", [None, 14.0])
def test_ledger_closes_across_band_edges(rtol, cut):
    sched = None if cut is None else [(cut, {"power_fraction": 0.0})]
    res = simulate("seed", {**BAND_EDGES, "solver.rtol": rtol}, schedule=sched, record=None)
    led = res.ledger
    assert led.sail_transmitted_J > 0.5 * led.emitted_J  # the out-of-band light is most of the books
    assert abs(led.relative_residual) < 10 * rtol, (rtol, cut, led)


def test_control_changes_an_ulp_apart():
    """Two control changes one ulp apart are one stop (was a division by zero on a piece of zero length)."""
    ov = {"sail.mirror": "perfect", "ground_mirror.mirror": "highpass", "model.diffraction": "none",
          "launch.t_final_s": 30.0, "ground_mirror.fill_factor": 1.0, "ground_mirror.cutoff_ratio": 0.0}
    sched = [(0.5, {"power_fraction": 0.0, "cutoff_ratio": 1.0, "focus_ratio": 1.0}),
             (math.nextafter(0.5, 1.0), {"power_fraction": 0.0, "cutoff_ratio": 1.0, "focus_ratio": 0.5})]
    res = simulate("seed", ov, schedule=sched, record=None)
    assert abs(res.ledger.relative_residual) < 1e-10


def test_ledger_tightens_with_tolerance():
    res = [abs(simulate("seed", {"solver.rtol": rt}, record=None).ledger.relative_residual)
           for rt in (1e-7, 1e-12)]
    print("ledger residual at rtol 1e-7, 1e-12:", res)
    assert res[1] < res[0] / 10


def test_seed_convention_overcounts_by_the_kinetic_energy():
    led = simulate("seed", {"model.convention": "seed"}, record=None).ledger
    # the D law reflects all the energy the sail receives: the books show the kinetic energy twice
    assert led.residual_J < 0
    assert -led.residual_J == pytest.approx(led.kinetic_J, rel=1e-6)


def test_convergence_order_of_delta_v():
    ref = simulate("seed", {"solver.rtol": 1e-13}, record=None).delta_v_over_c
    rtols = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
    errs, evals = [], []
    for rt in rtols:
        r = simulate("seed", {"solver.rtol": rt}, record=None)
        errs.append(abs(r.delta_v_over_c / ref - 1))
        evals.append(r.n_evaluations)
    slope = -np.polyfit(np.log(evals), np.log(errs), 1)[0]
    print("rtol", rtols, "errors", [f"{e:.2e}" for e in errs], "evaluations", evals,
          f"observed order (error vs evaluations) {slope:.2f}; claimed 4")
    assert errs[-1] < errs[0] / 100
    assert slope > 3.0


def test_control_intervals_match_one_call():
    s = load_scenario("seed", SHORT)
    one = Simulator(s, record=None)
    one.run()
    chunked = Simulator(s, record=None)
    for k in range(1, 13):
        chunked.set_controls(power_fraction=1.0, cutoff_ratio=0.5)
        chunked.advance_to(5.0 * k)
    assert chunked.state.beta == pytest.approx(one.state.beta, rel=1e-8)
    # global agreement at the default tolerance (a missed front would show at 1e-6)
    assert chunked.state.q_m == pytest.approx(one.state.q_m, rel=1e-9)


def test_schedule_or_intervals_with_changes_agree():
    s = load_scenario("seed", SHORT)
    sched = [(5.0 * k, {"power_fraction": 0.3 + 0.05 * k}) for k in range(1, 12)]
    one = Simulator(s, record=None).run(sched)
    sim = Simulator(s, record=None)
    for k in range(1, 13):
        if k < 12:
            sim.advance_to(5.0 * k)
            sim.set_controls(power_fraction=0.3 + 0.05 * k)
        else:
            sim.advance_to(60.0)
    assert sim.state.beta == pytest.approx(one.final.beta, rel=1e-8)


def test_exact_and_approximate_delay_differ_measurably():
    ex = simulate("seed", record=None)
    ap = simulate("seed", {"model.delay": "approx"}, record=None)
    diff = ap.delta_v_over_c / ex.delta_v_over_c - 1
    print(f"approx - exact delay: relative Delta v difference {diff:.3e}; "
          f"approx ledger residual {ap.ledger.relative_residual:.3e}")
    assert 1e-6 < abs(diff) < 1e-2
    assert 1e-5 < abs(ap.ledger.relative_residual) < 1e-2


def test_latency_laser_cut_reaches_sail_after_light_time():
    """A laser cut at lab time 20 s changes nothing at the sail before the light time q/c has passed."""
    s = load_scenario("seed", {"launch.t_final_s": 40.0})
    ref = Simulator(s, record=None)
    cut = Simulator(s, record=None)
    for sim in (ref, cut):
        sim.advance_to(20.0)
    q_cut = cut.state.q_m
    cut.set_controls(power_fraction=0.0)
    # the front leaves x = 0 at t = 20 s and meets the sail at t_a = 20 + q(t_a)/c > 20 + q(20)/c
    t_a = 20.0 + q_cut / C_M_S
    for sim in (ref, cut):
        sim.advance_to(t_a - 1e-6)
    assert cut.state.beta == ref.state.beta
    assert cut.spectrum()["power_W"][0] == pytest.approx(s.laser.power_W, rel=1e-6)
    for sim in (ref, cut):
        sim.advance_to(t_a + 0.5)
    assert cut.spectrum()["power_W"][0] == 0.0
    assert ref.spectrum()["power_W"][0] > 0.0
    assert cut.state.beta < ref.state.beta


def test_bad_inputs_name_the_field():
    with pytest.raises(ScenarioError, match=r"laser\.power_W.*allowed"):
        load_scenario("seed", {"laser.power_W": -1})
    with pytest.raises(ScenarioError, match=r"model\.convention.*allowed"):
        load_scenario("seed", {"model.convention": "newton"})
    with pytest.raises(ScenarioError, match="unknown scenario key"):
        load_scenario("seed", {"laser.powr_W": 1})
    sim = Simulator(load_scenario("seed", SHORT), record=None)
    with pytest.raises(ValueError, match="power_fraction.*allowed"):
        sim.set_controls(power_fraction=1.5)
    sim.advance_to(10.0)
    with pytest.raises(ValueError, match="ground_time_s.*allowed"):
        sim.set_controls(power_fraction=0.5, ground_time_s=0.0)
    with pytest.raises(ValueError, match="power_fraction"):
        sim.set_controls(power_fraction=math.nan)
