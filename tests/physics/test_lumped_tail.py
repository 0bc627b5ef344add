"""The lumped tail: old components that no mirror tells apart are integrated as one (issue 13).

Where none of the light ever leaves the cavity the live components grow by one per round trip and
the work like the square of the round trips. Components that both mirrors and the capture
fractions treat alike within rtol gain the same factors every round trip, so their sum (power)
and power-weighted mean frequency carry them: the run must be the unlumped one to rounding, the
ledger must close, and where lumped members straddle a mirror edge the error must stay within
the bound the solver reports.
"""

from __future__ import annotations

import pytest

from mdep_env.physics import kernel as K
from mdep_env.physics.budget import estimate_work
from mdep_env.physics.cavity import Simulator, simulate
from mdep_env.scenario import ScenarioError, load_scenario

NO_DEATH = {"laser.power_W": 1e9, "sail.mass_kg": 10.0, "launch.q0_m": 1e5, "ground_mirror.fill_factor": 0.999,
            "ground_mirror.cutoff_ratio": 0.05, "launch.t_final_s": 0.25}
LUMPED = {"solver.merge_after": 64}  # lumping is opt-in (off by default)


def _run(ov):
    return simulate("seed", ov, record=None)


def _run_ungated(ov):
    """The kernel's lumping on a scenario the simulator would not lump (it lumps only where
    :func:`mdep_env.physics.budget.tail_lumping_expected` says so): the kernel's own refusals
    and its error bound are tested here, not the gate."""
    sim = Simulator(load_scenario("seed", ov), record=None)
    assert not sim.lumping
    sim._par[K.P_MERGE] = float(sim.scenario.solver.merge_after)
    return sim.run()


def test_lumping_indistinguishable_components_changes_nothing_but_the_cost():
    """Perfect sail, flat M_DE above the cut-off, capture fractions of 1: lumping is exact."""
    full = _run({**NO_DEATH, "solver.merge_after": 0})
    lumped = _run({**NO_DEATH, "solver.merge_after": 16})
    assert full.final.components_alive > 300 and full.components_merged == 0
    assert lumped.final.components_alive <= 17
    assert lumped.components_merged >= full.final.components_alive - 17
    assert lumped.delta_v_over_c == pytest.approx(full.delta_v_over_c, rel=1e-12)
    assert lumped.merge_error_bound_J == 0.0
    assert abs(lumped.ledger.relative_residual) < 1e-11
    # the energy in flight is the same sum, split differently
    for name in ("kinetic_J", "ground_lost_J", "in_flight_up_J", "in_flight_down_J", "dropped_J"):
        a, b = getattr(full.ledger, name), getattr(lumped.ledger, name)
        assert a == pytest.approx(b, rel=1e-9, abs=1e-9 * full.ledger.emitted_J), name
    # one step per front as before; each evaluates 17 components instead of up to 376
    assert lumped.n_steps == full.n_steps


def test_lumping_is_refused_where_a_mirror_tells_components_apart():
    """A tabulated sail (M_S1, slope ~0.07 per omega_L near omega_L): no merge, the same run to the bit."""
    ov = {"sail.mirror": "M_S1", "launch.t_final_s": 100.0}
    full = _run({**ov, "solver.merge_after": 0})
    lumped = _run_ungated({**ov, "solver.merge_after": 2})
    assert full.final.components_created > 2
    assert lumped.components_merged == 0
    assert lumped.delta_v_over_c == full.delta_v_over_c
    assert lumped.n_steps == full.n_steps


@pytest.mark.parametrize("merge_after", [40, 16])
def test_no_tail_forms_from_components_that_will_meet_the_cut_off(merge_after):
    """Seed protocol: every component dies at the cut-off within the launch (60 ever live), so the
    look-ahead refuses every lump: the same run to the bit."""
    full = _run({"solver.merge_after": 0})
    lumped = _run_ungated({"solver.merge_after": merge_after})
    assert full.final.components_created > merge_after
    assert lumped.components_merged == 0
    assert lumped.delta_v_over_c == full.delta_v_over_c and lumped.n_steps == full.n_steps


def test_straddling_error_is_within_the_reported_bound():
    """Seed protocol, tail after 4 components: the few lumps the look-ahead lets through early (at
    beta ~ 0 the cut-off is out of reach) straddle the cut-off later.

    The energy the tail misplaces (light the cut-off should have removed, or kept) moves between the
    ground losses and the sail; both differences from the unlumped run must be within the bound,
    and the ledger still closes (lumping moves energy, never creates it).
    """
    full = _run({"solver.merge_after": 0})
    lumped = _run_ungated({"solver.merge_after": 4})
    assert lumped.components_merged > 0 and lumped.merge_error_bound_J > 0.0
    bound = lumped.merge_error_bound_J
    for name in ("kinetic_J", "ground_lost_J"):
        assert abs(getattr(lumped.ledger, name) - getattr(full.ledger, name)) <= bound, name
    assert abs(lumped.ledger.relative_residual) < 1e-9


def test_short_lived_components_are_not_lumped():
    """q0 = 3.5e6 m: 167 components, more than merge_after, but a fill factor of 0.9 ends each within
    ~180 round trips (< 4 x 64): lumping would cost more than it saves, so nothing is lumped."""
    ov = {"launch.q0_m": 3.5e6, "launch.t_final_s": 100.0}
    full = _run({**ov, "solver.merge_after": 0})
    lumped = _run_ungated({**ov, "solver.merge_after": 64})
    assert full.final.components_created > 64
    assert lumped.components_merged == 0
    assert lumped.delta_v_over_c == full.delta_v_over_c and lumped.n_steps == full.n_steps


def test_lumping_is_off_by_default_and_the_refusal_names_the_knob():
    assert load_scenario("seed").solver.merge_after == 0
    with pytest.raises(ScenarioError, match=r"set solver\.merge_after = 64"):
        Simulator(load_scenario("seed", {**NO_DEATH, "launch.t_final_s": 10.0}), record=None)


def test_budget_counts_the_tail_and_the_long_no_death_launch_fits():
    """The estimate caps the live components at merge_after + 1 where lumping is expected: linear growth."""
    s10 = load_scenario("seed", {**NO_DEATH, **LUMPED, "launch.t_final_s": 10.0})
    s1 = load_scenario("seed", {**NO_DEATH, **LUMPED, "launch.t_final_s": 1.0})
    e10, e1 = estimate_work(s10), estimate_work(s1)
    assert e10.live_components_max == s10.solver.merge_after + 1
    assert e10.work <= s10.solver.max_work
    assert e10.work / e1.work < 12  # ~10 x the round trips (was ~100 x without the tail)
    # a frequency-dependent sail: no lumping assumed, the 10 s launch is refused as before
    with pytest.raises(ScenarioError, match="solver.max_work"):
        Simulator(s10.replace({"sail.mirror": "M_S1"}), record=None)


@pytest.mark.parametrize("value, words", [(2.5, "whole number"), (-1, "out of range"), (1e6, "out of range")])
def test_merge_after_is_validated(value, words):
    with pytest.raises(ScenarioError, match=rf"solver\.merge_after = .*{words}.*allowed \[0, 100000\]"):
        load_scenario("seed", {"solver.merge_after": value})


def test_the_simulator_lumps_only_where_the_scenario_expects_it():
    """The seed protocol (light dies at the cut-off) never lumps, whatever merge_after says; the
    no-death launch does, and its estimate says so."""
    seed = Simulator(load_scenario("seed", {"solver.merge_after": 4}), record=None)
    assert not seed.lumping and not seed.work_estimate.tail_lumping
    assert seed.run().components_merged == 0
    nd = Simulator(load_scenario("seed", {**NO_DEATH, **LUMPED}), record=None)
    assert nd.lumping and nd.work_estimate.tail_lumping


def test_a_lumped_launch_keeps_its_cut_off_and_focus():
    sim = Simulator(load_scenario("seed", {**NO_DEATH, **LUMPED}), record=None)
    sim.advance_to(0.01)
    sim.set_controls(power_fraction=0.5)  # power is free: it changes no mirror's response
    with pytest.raises(ValueError, match=r"cutoff_ratio / focus_ratio: .*solver\.merge_after = 64.*allowed cutoff_ratio"):
        sim.set_controls(cutoff_ratio=0.2)


def test_an_env_whose_actions_move_the_cut_off_refuses_a_lumped_tail():
    gym = pytest.importorskip("gymnasium")
    import mdep_env  # noqa: F401  (registers the ids)

    with pytest.raises(ScenarioError, match=r"solver\.merge_after = 64: .*moves? cutoff_ratio.*allowed 0"):
        gym.make("MDEP-v0", overrides=LUMPED)

