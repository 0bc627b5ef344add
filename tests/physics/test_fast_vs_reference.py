"""The fast path (cavity.Simulator) against the independent reference solver, on the real protocol.

The reference (mdep_env.physics.reference, lab time, fixed-fraction RK4, exact delay by
root finding, components by recursing the chain) gets its capture fractions, mirrors and
controls from mdep_env.physics.reference_scenario, written again from model.md. Compared:
Delta v / c, every ledger term, the component counts and the final spectrum.

Bars (see docs/verification.md for the measured margins):
* Delta v / c to 1e-8 relative;
* each ledger term to 1e-8 of the emitted energy (with the approximate delay the two codes
  book the delay's non-conservation in different terms: there the M_DE loss may differ by at
  most the fast path's own ledger residual);
* component counts (alive and created at t_final) equal;
* the live components' sail-frame frequencies to 1e-8 relative, their powers to 1e-8 of the
  total power at the sail. (Per component, the weakest ones differ by up to ~3e-6 relative at
  the default rtol: the fast path's step controller watches the sum of the powers, and its
  weak components converge to the reference's as its step shrinks; see the docs.)

The default run has a shortened seed protocol (3 s of the 500 s launch, both conventions) and
two randomised launches; the full seed protocol and all randomised launches are benchmarks.
"""

from __future__ import annotations

import math

import pytest

from mdep_env.physics.reference_scenario import LEDGER_TERMS, Comparison, compare_with_fast, randomised_launch
from mdep_env.scenario import load_scenario

BAR = 1e-8


def fast_residual(c: Comparison) -> float:
    """The fast path's ledger residual, J."""
    f = c.ledger_fast
    return f["emitted"] - (f["kinetic"] + f["absorbed"] + f["left_cavity"] + f["dropped"] + f["in_flight"])


def report(name: str, c: Comparison) -> None:
    dp, dw = c.spectrum_diff()
    worst = max(c.ledger_diff().items(), key=lambda kv: kv[1])
    print(f"\n{name}: Delta v fast {c.delta_v_fast:.12g} reference {c.delta_v_reference:.12g} "
          f"rel diff {c.delta_v_rel_diff:.2e}; worst ledger term {worst[0]} {worst[1]:.2e} of emitted; "
          f"alive {c.alive_fast}/{c.alive_reference}, created {c.created_fast}/{c.created_reference}; "
          f"spectrum per-component rel diff P {dp:.2e}, omega {dw:.2e}; "
          f"wall fast {c.wall_fast_s:.3f} s, reference {c.wall_reference_s:.1f} s")


def assert_agree(c: Comparison, approx_delay: bool) -> None:
    assert c.delta_v_rel_diff < BAR
    diff = c.ledger_diff()
    emitted = c.ledger_reference["emitted"]
    for term in LEDGER_TERMS:
        if approx_delay and term in ("lost_ground", "left_cavity"):
            lost_diff = abs(c.ledger_fast[term] - c.ledger_reference[term])
            assert lost_diff <= abs(fast_residual(c)) + BAR * emitted, term
            continue
        assert diff[term] < BAR, term
    assert c.alive_fast == c.alive_reference
    assert c.created_fast == c.created_reference
    assert [i for i, _, _ in c.spectrum_fast] == [i for i, _, _ in c.spectrum_reference]
    total = sum(p for _, p, _ in c.spectrum_reference)
    for (_, pf, wf), (_, pr, wr) in zip(c.spectrum_fast, c.spectrum_reference, strict=True):
        assert abs(wf - wr) < BAR * wr
        assert abs(pf - pr) < BAR * total


def seed_comparison(convention: str, t_final_s: float, round_trip_fraction: float) -> Comparison:
    s = load_scenario("seed", {"model.convention": convention, "launch.t_final_s": t_final_s})
    return compare_with_fast(s, round_trip_fraction=round_trip_fraction)


@pytest.mark.parametrize("convention", ["einstein", "seed"])
def test_shortened_seed_protocol(convention):
    """The seed protocol's first 3 s (13 round trips, 13 components), exact delay."""
    c = seed_comparison(convention, 3.0, 0.2)
    report(f"seed protocol, 3 s, {convention}", c)
    assert c.created_reference >= 12
    assert_agree(c, approx_delay=False)
    # with D^2 the reference's own ledger closes; with D the excess is the kinetic energy
    r = c.reference
    if convention == "einstein":
        assert abs(r.ledger_residual_J) < 1e-11 * r.emitted_J
    else:
        assert r.ledger_residual_J == pytest.approx(-r.kinetic_J, rel=1e-8)


@pytest.mark.parametrize("seed", [3, 4])
def test_randomised_launch(seed):
    """Seed 3: approximate delay, band sail, cut-off schedule; seed 4: lossy mirrors, laser schedule."""
    s, steps = randomised_launch(seed)
    c = compare_with_fast(s, steps, round_trip_fraction=0.1)
    report(f"randomised launch {seed} ({s.model.convention}, {s.model.delay}, {s.sail.mirror} sail, "
           f"{s.ground_mirror.mirror} M_DE, {s.model.diffraction})", c)
    assert_agree(c, approx_delay=s.model.delay == "approx")


# ------------------------------------------------------------------ benchmarks (minutes each)


@pytest.mark.benchmark
@pytest.mark.parametrize("convention", ["einstein", "seed"])
def test_full_seed_protocol(convention):
    """t_F = 500 s, 50 GW, exact delay: about 60 components created."""
    # r = 0.1: at 0.2 the reference's own step leaves 2.3e-8 of the seed convention's in-flight energy
    # (the 1e-8 bar); at 0.1 4.5e-11 (docs/verification.md, finding 5)
    c = seed_comparison(convention, 500.0, 0.1)
    report(f"seed protocol, 500 s, {convention}", c)
    assert c.created_reference > 50
    assert_agree(c, approx_delay=False)


@pytest.mark.benchmark
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_randomised_launch_benchmark(seed):
    s, steps = randomised_launch(seed)
    c = compare_with_fast(s, steps, round_trip_fraction=0.1)
    report(f"randomised launch {seed}", c)
    assert not math.isnan(c.delta_v_fast)
    assert_agree(c, approx_delay=s.model.delay == "approx")
