"""The estimator (a grid posterior on the ground view) and the robust MPC on it (issue 22)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401
from agents.controllers import thermostat
from agents.controllers.estimator import GridPosterior
from agents.controllers.ground import GroundPolicy, decode, run_ground_episode, setup_of
from agents.controllers.mpc import fork
from agents.controllers.robust_mpc import RobustMPC, fork_lean, lookahead
from mdep_env.envs.config import _randomization
from mdep_env.envs.tasks import TASKS

# how the env draws each declared unknown: randomisation key and distribution kind
_DRAWN_AS = {
    "absorptance_in_band": ("absorptance", "log"),
    "payload_ratio": ("payload_ratio", "abs"),
    "sail_reflectance_factor": ("reflectance", "rel"),
    "ground_reflectance_factor": ("reflectance", "rel"),
    "q0_factor": ("q0", "rel"),
}


@pytest.mark.parametrize("env_id", list(TASKS))
def test_declared_prior_is_the_randomisation(env_id):
    t = TASKS[env_id]
    env = gym.make(env_id).unwrapped
    rand = _randomization(t.randomization, env.scenario) if t.randomization is not None else {}
    declared = {u.name: u for u in t.prior}
    assert {_DRAWN_AS[n][0] for n in declared} == set(rand)
    for name, u in declared.items():
        key, kind = _DRAWN_AS[name]
        k, lo, hi = rand[key]
        assert k == kind and (u.low, u.high) == pytest.approx((lo, hi), rel=1e-12)
        assert u.distribution == ("log_uniform" if kind == "log" else "uniform")
    assert setup_of(gym.make(env_id), env_id).prior == t.prior


class _Watch(GroundPolicy):
    """The predictive thermostat, with an estimator watching the ground view it gets."""

    def __init__(self, env_id: str, **est_kwargs) -> None:
        super().__init__()
        self.inner = thermostat.tuned(env_id, "predictive_thermostat")
        self.est_kwargs = est_kwargs
        self.log: list[dict] = []

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self.inner.reset(setup)
        self.est = GridPosterior(self.setup, **self.est_kwargs)
        self.log = []

    def controls(self, view):
        self.est.update(view)
        self.log.append({"t": view.t_s, "lt": view.light_time_seen_s, "n_lit": self.est.n_lit, "est": self.est.estimates()})
        return self.inner.controls(view)


def _truth(rec, setup) -> dict[str, float]:
    p = rec.parameters
    names = ("absorptance_in_band", "payload_ratio", "sail_reflectance_factor", "ground_reflectance_factor")
    out = {k: float(p[k]) for k in names}
    out["q0_factor"] = float(p["q0_m"]) / setup.scenario.launch.q0_m
    return out


@pytest.mark.slow
def test_credible_intervals_cover_the_truth_after_the_first_lit_round_trip():
    """On launches drawn from the prior (tuning seeds), the 90 % intervals cover the truth in most launches.

    One round trip after the first lit telemetry, for every unknown. 12 launches: at a true coverage
    of 0.9, 4 or more misses of 12 have probability 0.026 (binomial); an interval as wide as the prior, which
    always covers, fails the width bound, and an over-confident one the coverage.
    """
    env_id = "MDEP-Identify-v0"
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    covered: dict[str, int] = {}
    width: dict[str, list[float]] = {}
    prior = {u.name: u for u in setup.prior}
    seeds = range(200, 212)
    n_checked = 0
    for s in seeds:
        pol = _Watch(env_id)
        rec = run_ground_episode(env, pol, s, env_id, setup)
        truth = _truth(rec, setup)
        lit = [r for r in pol.log if r["n_lit"] > 0]
        assert lit, "no lit telemetry in a launch"
        t_check = lit[0]["t"] + 2.0 * lit[0]["lt"]
        row = next((r for r in pol.log if r["t"] >= t_check), None)
        if row is None:  # the driving thermostat overheated the sail to failure before then
            continue
        n_checked += 1
        for name, e in row["est"].items():
            covered[name] = covered.get(name, 0) + int(e.covers(truth[name]))
            u = prior[name]
            span = math.log(u.high / u.low) if u.distribution == "log_uniform" else u.high - u.low
            w = math.log(e.high / e.low) if u.distribution == "log_uniform" else e.high - e.low
            width.setdefault(name, []).append(w / span)
    assert n_checked >= 10
    for name in prior:
        assert covered[name] >= n_checked - 3, (name, covered[name], n_checked)
    # informative: the mass, A and q0 narrow. Only the mirrors' product (the loop gain) is told by the
    # telemetry: the M_DE factor's interval is narrower than the prior's own 90 % (0.9 of its range), the
    # sail's barely (half its prior clips to one reflectance, R = 1 - A), and never wider
    for name in ("payload_ratio", "absorptance_in_band", "q0_factor"):
        assert np.median(width[name]) < 0.5, (name, np.median(width[name]))
    assert np.median(width["ground_reflectance_factor"]) < 0.85
    assert np.median(width["sail_reflectance_factor"]) <= 0.9 + 1e-3


def test_lean_fork_runs_to_the_same_peaks_as_the_full_fork():
    """The look-ahead's lean fork (records shared, stored pieces only) against mpc.fork, bit for bit."""
    env_id = "MDEP-Identify-v0"
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    pol = RobustMPC()
    run_ground_episode_steps = 8

    obs, info = env.reset(seed=3)
    from agents.controllers.ground import decode

    pol.reset(setup)
    cmds, t = [], 0.0
    for k in range(run_ground_episode_steps):
        view = decode(obs, setup, t, k, list(cmds))
        a = pol.act(view)
        cmds.append((t, setup.to_controls(np.asarray(a, dtype=np.float64))))
        obs, _, _, _, info = env.step(a)
        t = float(info["t_s"])
    view = decode(obs, setup, t, run_ground_episode_steps, list(cmds))
    pol.est.update(view)
    sim = pol.est.plausible()[0].sim
    n_rec = len(sim.node_records()[0])
    rows_before = sim.node_records()[0].copy()
    dt = setup.control_interval_s
    t_end = t + 2.0 * view.light_time_seen_s + 2.0 * dt
    dark, full = lookahead(sim, t, 0.51, t_end, dt, horizon=3.0)
    # the reference: full copies, one run each
    ref = []
    for p in (0.0, 1.0):
        f = fork(sim)
        f.set_controls(ground_time_s=t, power_fraction=p, cutoff_ratio=0.51, focus_ratio=1.0)
        f.set_controls(ground_time_s=t + dt, power_fraction=0.0)
        f.pop_peak_temperature_K()
        out = []
        for tt in [*np.arange(t + dt, t_end - 1e-9, dt), t_end]:
            f.advance_to(tt)
            out.append(f.pop_peak_temperature_K())
        ref.append(np.asarray(out))
    np.testing.assert_array_equal(dark, ref[0])
    np.testing.assert_array_equal(full, ref[1])
    # the original's records are untouched by its forks
    assert len(sim.node_records()[0]) == n_rec
    np.testing.assert_array_equal(sim.node_records()[0], rows_before)
    assert fork_lean(sim) is not sim


def test_grid_bigger_than_its_bound_is_refused():
    env_id = "MDEP-Identify-v0"
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    obs, _ = env.reset(seed=0)
    from agents.controllers.ground import decode

    est = GridPosterior(setup, max_cells=10)
    with pytest.raises(ValueError, match="max_cells"):
        est.update(decode(obs, setup, 0.0, 0, []))


def test_delayed_absorptance_is_read_from_one_lit_sample():
    """On MDEP-Delayed-v0 only A is drawn: one cell, and the equilibrium temperature gives A within a few %."""
    env_id = "MDEP-Delayed-v0"
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    pol = _Watch(env_id)
    rec = run_ground_episode(env, pol, 7, env_id, setup)
    a_true = float(rec.parameters["absorptance_in_band"])
    assert len(pol.est.cells) == 1
    lit = [r["est"]["absorptance_in_band"] for r in pol.log if r["n_lit"] > 2]
    assert lit and all(e.covers(a_true) for e in lit)
    assert max(e.high / e.low for e in lit) < 1.2
    before = pol.log[0]["est"]["absorptance_in_band"]  # the prior's interval before any telemetry
    assert before.low < 1.2e-6 and before.high > 8e-6


def test_distill_config_takes_the_robust_mpc_as_teacher():
    from pathlib import Path

    from agents.distill import load_distill_config, make_teacher

    cfg = Path(__file__).resolve().parents[2] / "configs" / "distill" / "identify_robust.yaml"
    env_id, _, _, s = load_distill_config(cfg)
    teacher = make_teacher(env_id, s)
    assert isinstance(teacher, RobustMPC) and not teacher.privileged


def test_refinement_children_partition_their_parent_and_replay_the_launch():
    """A refinement's children hold their parent's prior mass, and a child replayed from t = 0 with the
    commands sent is the launch the parent's simulator was driven through one decision at a time."""
    env_id = "MDEP-Identify-v0"
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    pol = _Watch(env_id, refine=1)
    run_ground_episode(env, pol, 201, env_id, setup)
    assert pol.est.n_refined == 1  # an estimator allowed one refinement makes it on a launch like this one
    est = GridPosterior(setup, refine=0)
    rec = run_ground_episode(env, _Driven(env_id, est), 201, env_id, setup)
    t_end = rec.t_s[-2]  # the last decision
    parents = [h for h in est.cells if h.alive]
    assert 1 <= len(parents) <= 8
    p = parents[0]
    twin = est._replayed(p.edges, t_end)
    np.testing.assert_allclose(twin.sim.node_records()[0], p.sim.node_records()[0], rtol=1e-9, atol=0.0)
    np.testing.assert_allclose(twin.sq, p.sq, rtol=1e-6, atol=1e-9)
    before = {id(h): h for h in est.cells}
    est._subdivide(t_end)
    children = [h for h in est.cells if id(h) not in before]
    assert not any(h.alive for h in parents)
    for h in parents:
        mine = [c for c in children
                if all(h.edges[k][0] <= c.edges[k][0] and c.edges[k][1] <= h.edges[k][1] for k in h.edges)]
        assert 1 <= len(mine) <= 9
        assert sum(math.exp(c.log_prior) for c in mine) == pytest.approx(math.exp(h.log_prior), rel=1e-9)


class _Driven(GroundPolicy):
    """The predictive thermostat at the controls, a given estimator updated at each decision."""

    def __init__(self, env_id: str, est: GridPosterior) -> None:
        super().__init__()
        self.inner = thermostat.tuned(env_id, "predictive_thermostat")
        self.est = est

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self.inner.reset(setup)

    def controls(self, view):
        self.est.update(view)
        return self.inner.controls(view)


def _started_on_identify():
    """The ground setup of MDEP-Identify-v0 and a grid posterior started on launch 0's first observation."""
    env_id = "MDEP-Identify-v0"
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    obs, _ = env.reset(seed=0)
    est = GridPosterior(setup)
    est.start(decode(obs, setup, 0.0, 0, []))
    return setup, est


def test_power_is_not_limited_by_a_step_the_command_cannot_reach(monkeypatch):
    """A step already past the set point before the light sent now arrives does not force the power to 0
    (its heat is in flight); the first version's rule (``all_steps``) did."""
    from agents.controllers import robust_mpc

    setup, est = _started_on_identify()
    dark_K, full_K = np.array([980.0, 900.0, 900.0]), np.array([980.0, 990.0, 900.0])
    monkeypatch.setattr(robust_mpc, "lookahead", lambda *a, **k: (dark_K, full_K))
    sails = [(est.cells[0], est.a_ref)]  # the reference absorptance: the peaks are the sail's own
    cap, dark, full = (float(est.absorbed_power_W(x)) for x in (0.975 * setup.T_limit_K, 900.0, 990.0))
    for all_steps, expect in ((False, (cap - dark) / (full - dark)), (True, 0.0)):
        pol = RobustMPC(target=0.975, all_steps=all_steps)
        pol.reset(setup)
        pol.est = est
        p, excess = pol._power(sails, 0.0, 0.5, 15.0, setup.control_interval_s)
        assert p == pytest.approx(expect, rel=1e-9)
        assert excess == pytest.approx(float(est.absorbed_power_W(980.0)) - cap, rel=1e-9)
    assert 0.5 < (cap - dark) / (full - dark) < 1.0


def test_fit_beta_takes_beta_about_the_offset_the_cell_explains():
    """With ``fit_beta`` a cell's beta residuals count about the ln beta offset its own extent explains
    (a heavier sail inside the cell is slower: a negative offset), clipped to that span; without it,
    about the centre."""
    from agents.controllers.ground import decode

    env_id = "MDEP-Identify-v0"
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    obs, _ = env.reset(seed=0)
    fit, plain = GridPosterior(setup, fit_beta=True), GridPosterior(setup)
    for est in (fit, plain):
        est.start(decode(obs, setup, 0.0, 0, []))
    h = next(c for c in fit.cells if c.edges["payload_ratio"][0] > 0.25)
    lo, hi = h.beta_span
    eta_lo, eta_hi = h.edges["payload_ratio"]
    assert lo < 0.0 < hi
    # at least the payload's share of the span: beta ~ (1 + payload)^(-1/2) at the same range
    assert lo <= 0.5 * math.log((1 + h.centre["payload_ratio"]) / (1 + eta_hi)) + 1e-12
    assert hi >= 0.5 * math.log((1 + h.centre["payload_ratio"]) / (1 + eta_lo)) - 1e-12
    sb = fit.sigma_beta
    for x, expect_fit in ((0.5 * hi, 0.0), (hi + 2.0 * sb, 4.0), (lo - 1.0 * sb, 1.0)):
        h.r_beta, h.e_rest, h.sq = [x] * 5, [0.5] * 5, [min((x / sb) ** 2, 9.0) + 0.5] * 5
        assert fit.misfit(h) == pytest.approx(expect_fit + 0.5, rel=1e-9)
        assert plain.misfit(h) == pytest.approx(min((x / sb) ** 2, 9.0) + 0.5, rel=1e-9)


def test_the_look_ahead_runs_past_the_episodes_end_by_the_guard(monkeypatch):
    """With ``end_guard_s`` the look-ahead runs past the end, so a command whose light the model lands just
    after the end (free there) is limited like any other; without it, that command goes at full power."""
    from agents.controllers import robust_mpc
    from agents.controllers.ground import decode

    env_id = "MDEP-Identify-v0"
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    obs, _ = env.reset(seed=0)
    dt, t_final = setup.control_interval_s, setup.t_final_s
    t = t_final - dt  # the last decision
    seen: list[float] = []

    def fake_lookahead(sim, t0, cut, t_end, dt_s, horizon):
        seen.append(t_end)
        ends = np.append(np.arange(t0 + dt_s, t_end - 1e-9, dt_s), t_end)
        dark = np.full(ends.size, 900.0)
        full = np.where(ends > t_final + 1e-9, 1100.0, dark)  # the full-power light lands after the end
        return dark, full

    monkeypatch.setattr(robust_mpc, "lookahead", fake_lookahead)
    p = {}
    for guard in (0.0, 5.0):
        est = GridPosterior(setup)
        est.start(decode(obs, setup, 0.0, 0, []))
        est.update = lambda view: None  # the cells stay at t = 0: only the look-ahead's window is under test
        pol = RobustMPC(target=0.975, end_guard_s=guard)
        pol.reset(setup)
        pol.est = est
        view = decode(obs, setup, t, int(t / dt), [])
        p[guard] = pol.controls(view)["power_fraction"]
        assert seen[-1] == pytest.approx(min(t_final + guard, t + 2.0 * view.light_time_seen_s + 2.0 * dt))
    assert p[0.0] == 1.0
    assert 0.0 <= p[5.0] < 0.9


def test_neighbours_join_the_look_ahead_only_until_the_refinement():
    """``neighbours_until_refine``: the best cell's hotter neighbours join the look-ahead while the estimator has
    not refined, and not after; plain ``neighbours`` keeps them either way. The other tasks keep the defaults."""
    from agents.controllers import robust_mpc

    setup, est = _started_on_identify()
    est.n_lit = 1  # as after a lit sample: the look-ahead takes the plausible cells, not the prior's hottest
    sizes = {}
    for until in (False, True):
        for refined in (0, 1):
            pol = RobustMPC(neighbours=True, neighbours_until_refine=until)
            pol.reset(setup)
            pol.est = est
            est.n_refined = refined
            sizes[until, refined] = len(pol.lookahead_set())
    assert sizes[False, 0] == sizes[False, 1] == sizes[True, 0] > pol.max_lookahead
    assert sizes[True, 1] == pol.max_lookahead
    for other in ("MDEP-v0", "MDEP-Delayed-v0"):
        kw = robust_mpc.tuned_settings(other)
        assert not {"neighbours", "end_guard_s", "estimator"} & set(kw)
