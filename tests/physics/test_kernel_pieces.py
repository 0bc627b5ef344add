"""The stepper's pieces one by one (mdep_env.physics.kernel.step, limits, store, tableau, history), on hand-built arrays.

Each piece is called as the stepper calls it, with the bundles it is given there (tuples of the
Simulator's arrays); what it must do is checked against a closed form: a crossing bisected onto
the analytic edge, a step aimed at a sail time, a front list kept sorted, a piece's energy exact
on cubics. The whole stepper's output is checked bit for bit by tests/physics/test_kernel_digest.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mdep_env.core.mirrors import KIND_BAND, KIND_CONSTANT
from mdep_env.physics import kernel as K
from mdep_env.physics.kernel import limits, step, store
from mdep_env.physics.kernel.layout import python_entry

NCAP = 6

# pieces only compiled code calls (no Python entry in the kernel): Python-callable copies of the same source
ground_edge_stop = python_entry(limits.ground_edge_stop)
step_limits = python_entry(limits.step_limits)
band_crossing = python_entry(step.band_crossing)
locate_crossing = python_entry(step.locate_crossing)


def _hist(npc: int):
    """An empty history bundle of ``npc`` pieces (the Simulator's arrays, its order)."""
    return (np.zeros((npc, 4)), np.zeros((npc, 4)), np.zeros(npc, np.int64), np.zeros((npc, NCAP, 4)),
            np.zeros((npc, NCAP, 4)), np.zeros((npc, NCAP, 4)), np.zeros((npc, 4)), np.zeros((npc, 4)),
            np.zeros(npc, np.int64), np.zeros(npc), np.zeros(npc))


def _samples():
    return (np.zeros((K.NSMP, 5, NCAP)), np.zeros((5, K.NAUX)), np.zeros((4, 3)), np.zeros(4, np.int64),
            np.zeros(NCAP, np.int64))


def _lobatto(a: float, b: float) -> np.ndarray:
    return a + (b - a) * np.array([0.0, K.L1, K.L2, 1.0])


def _mirrors(ground_cut: float = 0.5):
    sail = (KIND_CONSTANT, np.array([1.0, 0.0]), np.zeros((2, 1)))
    ground = (KIND_BAND, np.array([ground_cut, math.inf, 1.0, 0.0, 0.0, 0.0]), np.zeros((2, 1)))
    return (*sail, *ground)


def _ks(slope: np.ndarray):
    return tuple(slope.copy() for _ in range(7))


def test_rk_error_is_zero_on_a_linear_solution_and_names_its_cause():
    y = np.zeros(K.NY)
    y[K.IQ], y[K.IB], y[K.I_ARR] = 1e7, 0.01, 1.0
    slope = np.full(K.NY, 3.0)
    slope[K.IB] = 0.01
    ks = _ks(slope)
    ynew = y + 0.5 * slope
    assert step.rk_error(0.5, y, ynew, ks, 1e-9)[0] == pytest.approx(0.0, abs=1e-6)
    ks[6][K.IB] += 1.0  # a stage that disagrees in beta: E7 h / (rtol beta)
    err, cause = step.rk_error(0.5, y, ynew, ks, 1e-9)
    assert cause == K.S_REJ_B and err == pytest.approx(K.E7 * 0.5 / (1e-9 * ynew[K.IB]), rel=1e-9)
    ks[6][K.I_GDEP] += 1e3  # the ground's energy quadrature, relative to the energy arrived
    assert step.rk_error(0.5, y, ynew, ks, 1e-9)[1] == K.S_REJ_E
    ynew[K.IB] = 1.0
    assert step.rk_error(0.5, y, ynew, ks, 1e-9) == (1e10, K.S_REJ_B)


def test_aim_at_target_lands_on_the_sail_time_at_constant_beta():
    beta, t_now, t_target = 0.1, 2.0, 2.5
    h, final = limits.aim_at_target(10.0, t_now, t_target, beta, 0.0)
    assert final and h == pytest.approx((t_target - t_now) * (1.0 - beta), rel=1e-15)
    assert limits.aim_at_target(0.1, t_now, t_target, beta, 0.0) == (0.1, False)


def test_snap_to_piece_ends_on_a_boundary_only_if_it_keeps_most_of_the_step():
    pc_g = np.array([_lobatto(0.0, 1.0), _lobatto(1.0, 2.0)])
    hint = np.zeros(1, np.int64)
    assert limits.snap_to_piece(0.0, 1.2, pc_g, 2, hint) == 1.0  # 1.0 >= 0.7 * 1.2
    assert limits.snap_to_piece(0.0, 1.6, pc_g, 2, hint) == 1.6  # 1.0 < 0.7 * 1.6: no
    assert limits.snap_to_piece(0.0, 0.5, pc_g, 2, hint) == 0.5  # inside the first piece


def test_ground_edge_stop_bisects_a_component_onto_the_cut_off():
    """A history component whose lab frequency falls linearly through M_DE's edge: the stop is the analytic crossing."""
    hist = _hist(1)
    pc_g, pc_n, pc_W = hist[0], hist[2], hist[5]
    pc_g[0] = _lobatto(0.0, 1.0)
    pc_n[0] = 1
    w0, slope, scut, edge = 2.0, 1.8, 0.8, 0.5
    pc_W[0, 0] = w0 - slope * pc_g[0]
    ctrl = np.array([[0.0], [1.0], [scut], [1.0]])
    g_cross = (w0 - edge * scut) / slope
    h, stop, stop_g, edge_j = ground_edge_stop(0.1, 0.9, 0, 0.0, 2, 0, ctrl, _mirrors(edge), hist, 1,
                                                      np.zeros(1, np.int64))
    assert (stop, edge_j) == (3, 1)
    assert stop_g == pytest.approx(g_cross, rel=1e-14) and h == stop_g - 0.1
    # a step that ends before the crossing is left alone
    assert ground_edge_stop(0.1, 0.5, 0, 0.0, 2, 0, ctrl, _mirrors(edge), hist, 1,
                                   np.zeros(1, np.int64)) == (0.5, 0, 0.0, -1)


def test_step_limits_stop_on_the_first_event():
    hist = _hist(1)
    hist[0][0] = _lobatto(0.0, 100.0)
    fronts = (np.array([3.0, 7.0, 0.0, 0.0]), np.zeros(4, np.int64))
    st = np.zeros(K.NS)
    st[K.S_H], st[K.S_NFR] = 50.0, 2
    par = np.zeros(K.NPAR)
    par[K.P_HMAX], par[K.P_DELAY], par[K.P_RTOL] = 20.0, 1.0, 1e-9  # (approximate delay: no kink scan)
    y = np.zeros(K.NY)
    ctrl = np.array([[0.0, 2.0], [1.0, 0.5], [0.5, 0.5], [1.0, 1.0]])
    args = (y, st, 1, 0, par, ctrl, 2, _mirrors(), hist, fronts, 1, np.zeros(1, np.int64), np.zeros(NCAP, np.int64),
            0, False)
    assert step_limits(0.5, *args) == (1.5, False, 2, 2.0, -1)  # the control change at 2.0
    assert step_limits(2.0, *args[:2], 1, 1, *args[4:]) == (1.0, False, 1, 3.0, -1)  # the front at 3.0
    st[K.S_FRHEAD] = 2  # no front left
    assert step_limits(2.0, *args[:2], 1, 1, *args[4:]) == (20.0, False, 0, 0.0, -1)  # max_step


def test_fronts_stay_sorted_merge_near_duplicates_and_compact():
    fr_g, fr_j, st = np.zeros(8), np.zeros(8, np.int64), np.zeros(K.NS)
    for g, j in ((5.0, 3), (1.0, 2), (3.0, 4), (3.0 + 1e-13, 1)):
        K.insert_front(g, j, fr_g, fr_j, st)
    assert st[K.S_NFR] == 3 and list(fr_g[:3]) == [1.0, 3.0, 5.0] and list(fr_j[:3]) == [2, 1, 3]
    st[K.S_FRHEAD] = 2
    K.compact_fronts(fr_g, fr_j, st)
    assert (st[K.S_FRHEAD], st[K.S_NFR], fr_g[0], fr_j[0]) == (0, 1, 5.0, 3)


def test_room_reports_the_full_array_or_the_target():
    hist = _hist(2)
    fronts = (np.zeros(8), np.zeros(8, np.int64))
    st, y, rec, hint = np.zeros(K.NS), np.zeros(K.NY), np.zeros((4, 10)), np.zeros(1, np.int64)
    assert step.room(1.0, y, st, hist, fronts, rec, 1, hint) == K.GO_ON
    assert step.room(0.0, y, st, hist, fronts, rec, 1, hint) == K.ST_DONE
    st[K.S_NPC] = 2
    assert step.room(1.0, y, st, hist, fronts, rec, 1, hint) == K.ST_GROW_PIECES
    st[K.S_NPC], st[K.S_NFR] = 0, 5
    assert step.room(1.0, y, st, hist, fronts, rec, 1, hint) == K.ST_GROW_FRONTS
    st[K.S_FRHEAD] = 3  # three consumed fronts make room
    assert step.room(1.0, y, st, hist, fronts, rec, 1, hint) == K.GO_ON and st[K.S_NFR] == 2
    st[K.S_NREC] = 4
    assert step.room(1.0, y, st, hist, fronts, rec, 1, hint) == K.ST_GROW_REC
    assert step.room(1.0, y, st, hist, fronts, rec, 0, hint) == K.GO_ON  # nothing recorded


def test_next_step_size_grows_at_most_twice_and_not_after_a_rejection():
    st = np.zeros(K.NS)
    st[K.S_ERRPREV] = 1.0
    step.next_step_size(1.0, 1e-12, 0, False, False, st)
    assert st[K.S_H] == K.GROW_MAX and st[K.S_ERRPREV] == 1e-12
    st[K.S_REJFLAG] = 1.0
    step.next_step_size(1.0, 1e-12, 0, False, False, st)
    assert st[K.S_H] == 1.0 and st[K.S_REJFLAG] == 0.0
    st[K.S_ERRPREV] = 0.5
    step.next_step_size(1.0, 0.5, 0, False, False, st)
    fac = K.SAFETY * 0.5 ** (-0.2 + 0.75 * K.PI_BETA) * 0.5**K.PI_BETA
    assert st[K.S_H] == pytest.approx(fac, rel=1e-15)
    st[K.S_H] = 8.0  # a step cut short by an event keeps the longer proposal
    step.next_step_size(1.0, 0.1, 1, False, False, st)
    assert st[K.S_H] == 8.0


def test_band_crossing_is_bisected_on_the_dense_output():
    """The laser's sail-frame frequency falls as beta grows linearly over the step: the analytic band-edge fraction."""
    par = np.zeros(K.NPAR)
    par[K.P_WL] = 1.0
    lo = 0.95
    sp = np.array([lo, 2.0, 1.0, 0.0, 0.5, 0.0])
    beta0, h, dbeta = 0.0, 1.0, 0.2
    y = np.zeros(K.NY)
    y[K.IQ], y[K.IB] = 1e7, beta0
    slope = np.zeros(K.NY)
    slope[K.IB] = dbeta
    ks = _ks(slope)
    work = (y + h * slope, np.zeros(K.NY), np.zeros(K.NY))
    samples = _samples()
    smp, bst = samples[0], samples[4]
    smp[3, 0, 0] = smp[3, 3, 0] = 1.0  # the component carries power
    smp[4, 0, 0] = 1.0
    smp[4, 3, 0] = math.sqrt((1.0 - 0.2) / 1.2)  # below the band at the end
    bst[0] = K.in_band(1.0, sp)
    samples[3][3] = 1
    cross, at_end = band_crossing(samples, 1, sp)
    assert (cross, at_end) == (0, -1)
    frac = locate_crossing(0.0, h, 0, bst[0], y, par, sp, _hist(1), 0, np.zeros(1, np.int64), ks, work)
    d = lo * lo
    assert frac == pytest.approx((1.0 - d) / (1.0 + d) / dbeta, rel=1e-12)


def test_a_piece_keeps_its_powered_components_and_books_the_energy_of_the_rest():
    hist, samples = _hist(1), _samples()
    smp, sst, ncs = samples[0], samples[2], samples[3]
    sst[:, 0] = _lobatto(0.0, 2.0)  # v at the four samples, q = 0: the ground times are the same
    ncs[:] = 3
    x = sst[:, 0]
    smp[0, :4, 0] = 1.0 + x**3  # a cubic in ground time: its integral over [0, 2] is 2 + 4 = 6
    smp[0, :, 1] = 0.5
    smp[0, :, 2] = 1e-3  # below the power tolerance everywhere: dropped
    nn, keep = store.piece_keys(0, 1e-2, samples, hist)
    assert (nn, keep) == (3, 2) and hist[2][0] == 2
    e_keep, e_drop = store.piece_values(0, nn, keep, samples, hist, np.zeros(4))
    assert e_keep == pytest.approx(6.0 + 1.0, rel=1e-14) and e_drop == pytest.approx(2e-3, rel=1e-13)
    assert np.array_equal(hist[3][0, 0], smp[0, :4, 0])


def test_history_error_vanishes_when_the_samples_lie_on_a_cubic():
    samples, work = _samples(), (np.zeros(K.NY), np.zeros(K.NY), np.zeros(K.NY))
    smp, sst, ncs = samples[0], samples[2], samples[3]
    v, h = 0.0, 1.0
    g = _lobatto(v, v + h)
    y = np.zeros(K.NY)
    y[K.IB] = work[0][K.IB] = 0.01
    k1 = np.zeros(K.NY)
    k1[K.IB] = 1e-3
    sst[1:3, 0] = g[1:3]
    ncs[:] = 1
    smp[0, :4, 0] = 2.0 + g**3
    smp[0, 4, 0] = 2.0 + 0.5**3
    assert step.history_error(v, h, v + h, 1, 1e-9, y, k1, samples, work, np.zeros(4), np.zeros(4)) < 1e-3
    smp[0, 4, 0] *= 1.01  # a midpoint off the cubic
    assert step.history_error(v, h, v + h, 1, 1e-9, y, k1, samples, work, np.zeros(4), np.zeros(4)) > 1.0
