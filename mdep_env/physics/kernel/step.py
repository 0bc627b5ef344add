"""The stepper: one accepted Dormand-Prince step from node to node, in pieces, and :func:`advance`, the loop of them.

A step (one pass of :func:`advance`'s loop) is

1. :func:`room`: done, or an array is full (the caller grows it and calls again);
2. :func:`start_values`: the derivative at the node (first same as last: the previous step's end);
3. :func:`mdep_env.physics.kernel.limits.step_limits` and ``aim_at_target``: how far it may go;
4. :func:`try_step`: the stages (:func:`rk_stages`), the error (:func:`~mdep_env.physics.kernel.tableau.rk_error`),
   rejections, the sail-time target and the sail's band edge (:func:`band_crossing`, :func:`locate_crossing`);
5. :func:`interior_samples` and :func:`history_error`: the two inner Lobatto samples of the new
   history piece from the dense output, and the check of the piece's interpolant at the midpoint;
6. :func:`~mdep_env.physics.kernel.store.store_piece`: the history piece of the light reflected during
   the step (and its lumped tail);
7. :func:`take_node`, :func:`next_step_size`, :func:`node_fronts` (or :func:`carry_end_samples`),
   :func:`record_node`: the new node, the next step size, the fronts a discontinuity starts, the record.

The arrays travel in bundles (tuples, unpacked where used): ``mir = (sk, sp, stab, gk, gp, gtab)``
(the sail's and M_DE's mirrors), ``hist = (pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl,
pc_cum, pc_E)`` (the pieces), ``fronts = (fr_g, fr_j)``, ``samples = (smp, aux, sst, ncs, bst)``
(the step's samples: slot 0 its start, 1-2 the inner Lobatto samples or a stage, 3 its end, 4 the
midpoint check), ``ks = (k1, ..., k7)`` (stage derivatives) and ``work = (ynew, ytmp, kd)``.
Every piece allocates nothing and runs without numba's reference counting (``_nrt=False``), and so
does :func:`advance`: its scratch is the caller's (:func:`new_scratch`). The loop is :func:`advance`'s own
body, not a function it calls: numba links a callee's code into its caller and optimises and compiles
the whole again, so a loop of its own held the whole kernel twice (and inlined, numba's inlining of it
cost as much); ``benchmarks/bench_first_run.py``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from mdep_env.core.constants import C_M_S as C
from mdep_env.core.mirrors import KIND_BAND
from mdep_env.physics.kernel.history import (
    compact_fronts,
    control_index,
    insert_front,
    lagrange4,
    lookup_W,
    tail_index,
)
from mdep_env.physics.kernel.layout import (
    EPS_SIDE,
    GO_ON,
    IB,
    INSIDE,
    IQ,
    LEFT,
    NAUX,
    NO,
    NO_BAND,
    NSMP,
    NY,
    P_DELAY,
    P_RTOL,
    P_THERM,
    P_WL,
    PIECE,
    RIGHT,
    S_ERRPREV,
    S_FORCE,
    S_FRHEAD,
    S_FSAL,
    S_H,
    S_HEAT,
    S_HINT,
    S_LUMPN,
    S_NALIVE,
    S_NCOMP0,
    S_NCREATED,
    S_NEVAL,
    S_NFR,
    S_NPC,
    S_NREC,
    S_NREJ,
    S_NSTEP,
    S_NZERO,
    S_PSAIL,
    S_REJ_H,
    S_REJFLAG,
    S_T_NODE,
    S_TMAX,
    S_TPEAK_STEP,
    S_V,
    SLOT_END,
    SLOT_INNER,
    SLOT_MID,
    SLOT_START,
    SMALL_PIECE,
    ST_DONE,
    ST_FAIL,
    ST_GROW_COMPS,
    ST_GROW_FRONTS,
    ST_GROW_PIECES,
    ST_GROW_REC,
    ST_STUCK,
    YES,
    ZERO_STEPS_MAX,
)
from mdep_env.physics.kernel.limits import aim_at_target, step_limits
from mdep_env.physics.kernel.rhs import in_band, rhs
from mdep_env.physics.kernel.store import store_piece
from mdep_env.physics.kernel.tableau import (
    A21,
    A31,
    A32,
    A41,
    A42,
    A43,
    A51,
    A52,
    A53,
    A54,
    A61,
    A62,
    A63,
    A64,
    A65,
    B1,
    B3,
    B4,
    B5,
    B6,
    C2,
    C3,
    C4,
    C5,
    L1,
    L2,
    dense,
    rk_error,
)
from mdep_env.physics.thermal import temperature_from_table

# Step-size control (see docs/solver.md for the measurements behind these choices). The light read
# from the history is a cubic per piece, continuous but with small slope jumps at piece ends and at
# untracked images of past force jumps: the error estimates then grow faster than h^5 and erratically,
# so the controller grows cautiously (PI control, growth <= 2, none right after a rejection) and
# shrinks after a rejection as if the error were ~h^2.
SAFETY = 0.9
GROW_MAX = 2.0
SHRINK_MIN = 0.2
PI_BETA = 0.08  # Gustafsson / Hairer PI controller: h *= SAFETY err^-(0.2 - 0.75 beta) err_prev^beta
REJ_EXP = 0.5
# stops closer than this (relative to the ground time) coincide: a step of a few ulps would store a
# history piece whose sample times round onto each other (a division by zero when read)
H_TINY = 1e-13



@numba.njit(**SMALL_PIECE)
def room(t_target, y, st, hist, fronts, rec, rec_level, hint):
    """``ST_DONE`` at the sail time ``t_target`` (s), ``ST_GROW_*`` if an array is full, else ``GO_ON``."""
    v = st[S_V]
    t_now = v + y[IQ] / C
    if t_now >= t_target - 1e-13 * max(1.0, abs(t_target)):
        st[S_HINT] = hint[0]
        return ST_DONE
    if int(st[S_NPC]) + 1 > hist[0].shape[0]:
        st[S_HINT] = hint[0]
        return ST_GROW_PIECES
    fr_g, fr_j = fronts
    if int(st[S_NFR]) + 4 > fr_g.shape[0]:
        compact_fronts(fr_g, fr_j, st)
        if int(st[S_NFR]) + 4 > fr_g.shape[0]:
            return ST_GROW_FRONTS
    if rec_level > 0 and int(st[S_NREC]) + 1 > rec.shape[0]:
        return ST_GROW_REC
    return GO_ON


@numba.njit(**PIECE)
def start_values(v, ci, y, st, k1, par, ctrl, nctrl, mir, hist, npc, hint, samples):
    """The derivative ``k1`` at the node (right limits; unless the last step's end left it) and its component count."""
    ncs = samples[3]
    if st[S_FSAL] < 0.5:
        ncs[0] = rhs(v, y[IQ], y[IB], RIGHT, ci, par, ctrl, nctrl, mir, hist, npc, hint, k1, YES, SLOT_START,
                     samples, NO_BAND)
        st[S_NEVAL] += 1
        st[S_FSAL] = 1.0
    else:
        ncs[0] = int(st[S_NCOMP0])
    return ncs[0]


@numba.njit(**SMALL_PIECE)
def freeze_band_status(n0, sp, samples):
    """Each component's sail band status at the step's start (right limits), frozen for the whole step; their count."""
    smp, _aux, _sst, _ncs, bst = samples
    for i in range(n0):
        bst[i] = in_band(smp[4, 0, i] * (1.0 - EPS_SIDE), sp)
    return n0


@numba.njit(**SMALL_PIECE)
def hold_step(y, n0, samples, ks, work):
    """A zero-length step (coincident events): the end is the start, nothing integrated."""
    smp, aux, _sst, ncs, _bst = samples
    k1, k7 = ks[0], ks[6]
    ynew = work[0]
    for i in range(NY):
        ynew[i] = y[i]
        k7[i] = k1[i]
    for c in range(NSMP):
        for i in range(n0):
            smp[c, 3, i] = smp[c, 0, i]
    for c in range(NAUX):
        aux[3, c] = aux[0, c]
    ncs[3] = n0


@numba.njit(**PIECE)
def rk_stages(v, h, vend, ci, y, st, par, ctrl, nctrl, mir, hist, npc, hint, samples, ks, work, nbst):
    """The six further Dormand-Prince stages of a step of ``h`` from ``v`` (the last one sampled, slot 3).

    The stages inside the step are interior evaluations; the last two sit at its end ``vend``
    (exactly the stop, where there is one), left limits.
    """
    ncs = samples[3]
    k1, k2, k3, k4, k5, k6, k7 = ks
    ynew, ytmp, _kd = work
    for i in range(NY):
        ytmp[i] = y[i] + h * A21 * k1[i]
    rhs(v + C2 * h, ytmp[IQ], ytmp[IB], INSIDE, ci, par, ctrl, nctrl, mir, hist, npc, hint, k2, NO, SLOT_INNER,
        samples, nbst)
    for i in range(NY):
        ytmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
    rhs(v + C3 * h, ytmp[IQ], ytmp[IB], INSIDE, ci, par, ctrl, nctrl, mir, hist, npc, hint, k3, NO, SLOT_INNER,
        samples, nbst)
    for i in range(NY):
        ytmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
    rhs(v + C4 * h, ytmp[IQ], ytmp[IB], INSIDE, ci, par, ctrl, nctrl, mir, hist, npc, hint, k4, NO, SLOT_INNER,
        samples, nbst)
    for i in range(NY):
        ytmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
    rhs(v + C5 * h, ytmp[IQ], ytmp[IB], INSIDE, ci, par, ctrl, nctrl, mir, hist, npc, hint, k5, NO, SLOT_INNER,
        samples, nbst)
    for i in range(NY):
        ytmp[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
    rhs(vend, ytmp[IQ], ytmp[IB], LEFT, ci, par, ctrl, nctrl, mir, hist, npc, hint, k6, NO, SLOT_INNER, samples, nbst)
    for i in range(NY):
        ynew[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
    ncs[3] = rhs(vend, ynew[IQ], ynew[IB], LEFT, ci, par, ctrl, nctrl, mir, hist, npc, hint, k7, YES, SLOT_END,
                 samples, nbst)
    st[S_NEVAL] += 6


@numba.njit(**PIECE)
def band_crossing(samples, nbst, sp):
    """Components whose sail band status changed over the step: ``(cross, at_end)`` (-1: none).

    ``cross``: the first whose left limit at the step's end is past the edge (it crossed inside);
    ``at_end``: the first whose right limit there is (the crossing sits on the end, within the
    one-sided offset). The step was integrated with the start's statuses (:func:`freeze_band_status`).
    """
    smp, _aux, _sst, ncs, bst = samples
    nchk = min(nbst, ncs[3])
    cross = -1
    at_end = -1
    for m in range(nchk):
        if smp[3, 0, m] <= 0.0 and smp[3, 3, m] <= 0.0:
            continue
        s0 = bst[m]
        if in_band(smp[4, 3, m] * (1.0 + EPS_SIDE), sp) != s0:
            cross = m
            break
        if at_end < 0 and in_band(smp[4, 3, m] * (1.0 - EPS_SIDE), sp) != s0:
            at_end = m
    return cross, at_end


@numba.njit(**PIECE)
def locate_crossing(v, h, cross, s0, y, par, sp, hist, npc, hint, ks, work):
    """The fraction of the step (0..1) at which component ``cross`` leaves band status ``s0``, by bisection.

    Its sail-frame frequency along the step is the dense output's beta applied to its lab
    frequency (the laser's for component 0, else read from the history). Returns 1.0 if it
    never leaves within the bisection's resolution.
    """
    k1, _k2, k3, k4, k5, k6, k7 = ks
    ynew, _ytmp, kd = work
    pc_g, _pc_t, pc_n, _pc_X, _pc_Y, pc_W, _pc_lo, _pc_hi, _pc_tl, _pc_cum, _pc_E = hist
    lo = 0.0
    hi = 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        dense(y, ynew, k1, k3, k4, k5, k6, k7, h, mid, kd, 2)
        gmid = v + mid * h
        if cross == 0:
            wl = par[P_WL]
        else:
            wl = lookup_W(gmid, INSIDE, cross - 1, pc_g, pc_n, pc_W, npc, hint)
        dmid = (1.0 - kd[IB]) / (1.0 + kd[IB])
        if in_band(math.sqrt(dmid) * wl, sp) == s0:
            lo = mid
        else:
            hi = mid
    return hi


@numba.njit(**PIECE)
def try_step(v, h, stop, stop_g, edge_j, snapped, final, t_target, ci, n0, nbst, sail_band, y, st, par, ctrl,
             nctrl, mir, hist, npc, hint, samples, ks, work):
    """Integrate one step of ``h`` from ``v``, shrinking it until it is accepted by the Runge-Kutta error.

    A rejected step shrinks as if the error were ~h^2 and loses its stop; a final step (to the sail
    time ``t_target``) is corrected by up to six secant retries onto the target; a step over which
    a sail band status changes is cut at the crossing (bisected on the dense output), which becomes
    a front (stop 4). Returns ``(status, h, stop, stop_g, edge_j, snapped, final, err)``: ``status``
    ``ST_FAIL`` on a step-size underflow, else ``GO_ON`` with the accepted step in ``work[0]``.
    """
    ynew = work[0]
    rtol = par[P_RTOL]
    n_retry = 0
    while True:
        if h <= 0.0 or (stop > 0 and h <= H_TINY * max(1.0, abs(v))):
            hold_step(y, n0, samples, ks, work)
            return GO_ON, 0.0, stop, stop_g, edge_j, snapped, final, 0.0
        # a step that ends on a stop ends exactly there (v + h may differ by an ulp)
        vend = stop_g if stop > 0 else v + h
        rk_stages(v, h, vend, ci, y, st, par, ctrl, nctrl, mir, hist, npc, hint, samples, ks, work, nbst)
        err, cause = rk_error(h, y, ynew, ks, rtol)
        if err > 1.0:
            st[S_NREJ] += 1
            st[cause] += 1
            st[S_REJFLAG] = 1.0
            h = h * max(SHRINK_MIN, SAFETY * err ** -REJ_EXP)
            stop = 0
            edge_j = -1
            snapped = False
            final = False
            if h < 1e-14 * max(1.0, abs(v)):
                return ST_FAIL, h, stop, stop_g, edge_j, snapped, final, err
            continue
        if final and n_retry < 6:
            r = (v + h) + ynew[IQ] / C - t_target
            if abs(r) > 1e-14 * max(1.0, abs(t_target)):
                h = h - r * (1.0 - ynew[IB])
                n_retry += 1
                continue
        if sail_band:
            cross, at_end = band_crossing(samples, nbst, mir[1])
            if cross >= 0 and h > 1e-12 * max(1.0, abs(v)):
                hi = locate_crossing(v, h, cross, samples[4][cross], y, par, mir[1], hist, npc, hint, ks, work)
                if hi < 1.0:
                    h = hi * h
                    stop = 4
                    stop_g = v + h
                    edge_j = cross
                    final = False
                    continue
            if cross >= 0:
                at_end = cross
            if at_end >= 0:
                # the crossing sits on the step's end: that end is a front
                if stop == 0:
                    stop = 4
                    stop_g = vend
                edge_j = at_end if edge_j < 0 else min(edge_j, at_end)
        return GO_ON, h, stop, stop_g, edge_j, snapped, final, err


@numba.njit(**PIECE)
def interior_samples(v, h, ci, y, st, par, ctrl, nctrl, mir, hist, npc, hint, samples, ks, work, nbst):
    """The inner Lobatto samples (slots 1, 2) and the midpoint (slot 4) of the new piece, from the dense output.

    Returns the component count at the midpoint; ``work[2]`` is left holding the midpoint state.
    """
    _smp, _aux, sst, ncs, _bst = samples
    k1, k2, k3, k4, k5, k6, k7 = ks
    ynew, _ytmp, kd = work
    for s, th_ in ((1, L1), (2, L2)):
        dense(y, ynew, k1, k3, k4, k5, k6, k7, h, th_, kd, 2)
        ncs[s] = rhs(v + th_ * h, kd[IQ], kd[IB], INSIDE, ci, par, ctrl, nctrl, mir, hist, npc, hint, k2, YES, s,
                     samples, nbst)
        sst[s, 0] = v + th_ * h
        sst[s, 1] = kd[IQ]
        sst[s, 2] = kd[IB]
    dense(y, ynew, k1, k3, k4, k5, k6, k7, h, 0.5, kd, 2)
    nm = rhs(v + 0.5 * h, kd[IQ], kd[IB], INSIDE, ci, par, ctrl, nctrl, mir, hist, npc, hint, k2, YES, SLOT_MID,
             samples, nbst)
    st[S_NEVAL] += 3
    return nm


@numba.njit(**SMALL_PIECE)
def history_error(v, h, vend, nm, rtol, y, k1, samples, work, gq, sx):
    """Error norm of the new piece's interpolant: the reflected power's cubic through the four samples at the midpoint.

    Its error feeds the next round trip, and the Runge-Kutta estimate cannot see it; scaled to the
    velocity change it causes over the step, relative to ``rtol``.
    """
    smp, _aux, sst, ncs, _bst = samples
    ynew, _ytmp, kd = work
    sx[:] = 0.0
    for s in range(4):
        qs = y[IQ] if s == 0 else (ynew[IQ] if s == 3 else sst[s, 1])
        vs = v if s == 0 else (vend if s == 3 else sst[s, 0])
        gq[s] = vs + 2.0 * qs / C
        for i in range(ncs[s]):
            sx[s] += smp[0, s, i]
    xm = 0.0
    for i in range(nm):
        xm += smp[0, 4, i]
    wq = lagrange4(gq[0], gq[1], gq[2], gq[3], v + 0.5 * h + 2.0 * kd[IQ] / C)
    xc = wq[0] * sx[0] + wq[1] * sx[1] + wq[2] * sx[2] + wq[3] * sx[3]
    smax = max(max(sx[0], sx[3]), xm)
    err_h = 0.0
    if smax > 0.0 and ynew[IB] > 0.0:
        err_h = abs(xm - xc) / smax * h * abs(k1[IB]) / (rtol * ynew[IB])
    return err_h


@numba.njit(**SMALL_PIECE)
def hold_samples(v, y, n0, samples):
    """The inner samples of a zero-length step: the start's."""
    smp, aux, sst, ncs, _bst = samples
    for s in (1, 2):
        ncs[s] = n0
        for c in range(NSMP):
            for i in range(n0):
                smp[c, s, i] = smp[c, 0, i]
        for c in range(NAUX):
            aux[s, c] = aux[0, c]
        sst[s, 0] = v
        sst[s, 1] = y[IQ]
        sst[s, 2] = y[IB]


@numba.njit(**SMALL_PIECE)
def sample_temperatures(st, aux, th_p, th_c):
    """The sail's temperature at the step's four samples: the peaks, and the new node's."""
    for s in range(4):
        tk = temperature_from_table(aux[s, 2], th_p, th_c)
        if tk > st[S_TMAX]:
            st[S_TMAX] = tk
        if tk > st[S_TPEAK_STEP]:
            st[S_TPEAK_STEP] = tk
    st[S_T_NODE] = temperature_from_table(aux[3, 2], th_p, th_c)


@numba.njit(**SMALL_PIECE)
def take_node(v_end, y, st, samples, ks, work):
    """Move to the step's end: state, derivative (first same as last), node read-outs, components created."""
    smp, aux, _sst, ncs, _bst = samples
    k1, k7 = ks[0], ks[6]
    ynew = work[0]
    for i in range(NY):
        y[i] = ynew[i]
        k1[i] = k7[i]
    st[S_V] = v_end
    st[S_NSTEP] += 1
    st[S_FORCE] = aux[3, 0]
    st[S_PSAIL] = aux[3, 1]
    st[S_HEAT] = aux[3, 2]
    st[S_NALIVE] = aux[3, 3]
    if aux[3, 3] > 0:
        top = 0
        for i in range(ncs[3]):
            if smp[3, 3, i] > 0.0:
                top = i + 1
        if top > st[S_NCREATED]:
            st[S_NCREATED] = top


@numba.njit(**SMALL_PIECE)
def next_step_size(h, err, stop, final, snapped, st):
    """The proposed next step (``st[S_H]``): PI control on the error norm, no growth right after a rejection.

    A step cut short by an event keeps the longer proposal unless its error was large.
    """
    gmax = 1.0 if st[S_REJFLAG] > 0.5 else GROW_MAX
    st[S_REJFLAG] = 0.0
    if h > 0.0 and err > 0.0:
        fac = SAFETY * err ** (-0.2 + 0.75 * PI_BETA) * max(st[S_ERRPREV], 1e-4) ** PI_BETA
        st[S_ERRPREV] = err
        fac = min(gmax, max(SHRINK_MIN, fac))
    else:
        fac = gmax
    if stop == 0 and not final and not snapped:
        st[S_H] = h * fac
    else:
        st[S_H] = max(st[S_H], h * fac) if err < 0.5 else h * fac


@numba.njit(**PIECE)
def node_fronts(v_end, stop, edge_j, y, st, k1, par, ctrl, nctrl, mir, hist, fronts, hint, samples):
    """At a discontinuity: the right-limit derivative, the fronts reached, and the front the new light starts.

    A front, control change or band edge changes the light at the sail from component ``jlo`` on;
    if any of those components carries power, the change comes back as a front one round trip
    later (ground time ``v + 2 q / c``), one component up (or as the lumped tail).
    """
    smp, _aux, _sst, ncs, _bst = samples
    pc_n, pc_tl = hist[2], hist[8]
    fr_g, fr_j = fronts
    st[S_LUMPN] = 0.0
    ci2 = control_index(v_end, RIGHT, ctrl[0], nctrl)
    nl = ncs[3]
    for c in range(NSMP):
        for i in range(nl):
            smp[c, 2, i] = smp[c, 3, i]  # keep the left limits for the alive check
    npc2 = int(st[S_NPC])
    nr = rhs(v_end, y[IQ], y[IB], RIGHT, ci2, par, ctrl, nctrl, mir, hist, npc2, hint, k1, YES, SLOT_START, samples, NO_BAND)
    st[S_NEVAL] += 1
    st[S_NCOMP0] = nr
    g_img = v_end + 2.0 * y[IQ] / C
    # collect the fronts reached
    jlos = -1
    head = int(st[S_FRHEAD])
    while head < int(st[S_NFR]) and fr_g[head] <= v_end + 1e-12 * max(1.0, abs(v_end)):
        # a component born since the front was stored may have been lumped into the tail
        jl = min(fr_j[head], tail_index(pc_n, pc_tl, npc2))
        jlos = jl if jlos < 0 else min(jlos, jl)
        head += 1
    st[S_FRHEAD] = head
    if stop == 2:
        jlos = 0
    if edge_j >= 0:
        jlos = edge_j if jlos < 0 else min(jlos, edge_j)
    if jlos >= 0:
        alive = False
        for i in range(jlos, nl):
            if smp[3, 2, i] > 0.0:
                alive = True
        for i in range(jlos, nr):
            if smp[3, 0, i] > 0.0:
                alive = True
        if alive:
            # light reflected by the tail (or lumped into it) comes back as the tail
            insert_front(g_img, min(jlos + 1, tail_index(pc_n, pc_tl, npc2)), fr_g, fr_j, st)


@numba.njit(**SMALL_PIECE)
def carry_end_samples(st, samples):
    """A smooth node: the step's end samples are the next step's start (first same as last)."""
    smp, aux, _sst, ncs, _bst = samples
    nr = ncs[3]
    for c in range(NSMP):
        for i in range(nr):
            smp[c, 0, i] = smp[c, 3, i]
    for c in range(NAUX):
        aux[0, c] = aux[3, c]
    st[S_NCOMP0] = nr


@numba.njit(**SMALL_PIECE)
def record_node(v_end, disc, y, st, samples, rec, rec_c, rec_level):
    """Append the new node to the records (with ``rec_level`` > 1 its spectrum: left limits at a discontinuity)."""
    smp, _aux, _sst, ncs, _bst = samples
    r = int(st[S_NREC])
    rec[r, 0] = v_end + y[IQ] / C
    rec[r, 1] = v_end
    rec[r, 2] = y[IQ]
    rec[r, 3] = y[IB]
    rec[r, 4] = st[S_FORCE]
    rec[r, 5] = st[S_PSAIL]
    rec[r, 6] = st[S_HEAT]
    rec[r, 7] = st[S_T_NODE]
    rec[r, 8] = st[S_NALIVE]
    rec[r, 9] = ncs[3]
    if rec_level > 1:
        nrc = min(ncs[3], rec_c.shape[1])
        for i in range(nrc):
            rec_c[r, i, 0] = smp[3, 3, i] if not disc else smp[3, 2, i]
            rec_c[r, i, 1] = smp[4, 3, i] if not disc else smp[4, 2, i]
        for i in range(nrc, rec_c.shape[1]):
            rec_c[r, i, 0] = 0.0
            rec_c[r, i, 1] = 0.0
    st[S_NREC] = r + 1


@numba.njit(cache=True, nogil=True, _nrt=False)
def advance(t_target, par, y, st, k1, ctrl, nctrl, sk, sp, stab, gk, gp, gtab, th_p, th_c,
            pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, pc_cum, pc_E, fr_g, fr_j,
            smp, aux, rec, rec_c, rec_level, hint, scr, sst, ncs, bst, s4):
    """Integrate until the sail time ``v + q/c`` equals ``t_target`` (s), stepping onto every front.

    Returns a status code: ``ST_DONE``, or ``ST_GROW_*`` when an array is full
    (the caller enlarges it and calls again: the state is consistent at a node),
    or ``ST_FAIL`` (step size underflow or beta -> 1).

    The scratch is the caller's (:data:`SCRATCH`, made by :func:`new_scratch`; ``bst`` at least as
    long as a piece holds components), set here as a fresh one would be, so that nothing in the kernel
    allocates and it runs without numba's reference counting; its contents do not outlive the call.
    """
    hint[0] = int(st[S_HINT])
    for i in range(ncs.shape[0]):
        ncs[i] = 0
    for i in range(bst.shape[0]):
        bst[i] = 0
    for r in range(s4.shape[0]):
        for c in range(s4.shape[1]):
            s4[r, c] = 0.0
    mir = (sk, sp, stab, gk, gp, gtab)
    hist = (pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, pc_cum, pc_E)
    fronts = (fr_g, fr_j)
    samples = (smp, aux, sst, ncs, bst)
    ks = (k1, scr[2], scr[3], scr[4], scr[5], scr[6], scr[7])
    work = (scr[0], scr[1], scr[8])
    gq, sx, vals = s4[0], s4[1], s4[2]
    ncap = hist[3].shape[1]
    rtol = par[P_RTOL]
    sail_band = sk == KIND_BAND
    ground_band = gk == KIND_BAND and par[P_DELAY] < 0.5
    while True:
        status = room(t_target, y, st, hist, fronts, rec, rec_level, hint)
        if status != GO_ON:
            return status
        v = st[S_V]
        t_now = v + y[IQ] / C
        npc = int(st[S_NPC])
        ci = control_index(v, RIGHT, ctrl[0], nctrl)
        n0 = start_values(v, ci, y, st, k1, par, ctrl, nctrl, mir, hist, npc, hint, samples)
        if n0 + 2 > ncap:
            st[S_FSAL] = 0.0
            return ST_GROW_COMPS
        nbst = freeze_band_status(n0, sp, samples) if sail_band else 0
        h, snapped, stop, stop_g, edge_j = step_limits(v, y, st, n0, ci, par, ctrl, nctrl, mir, hist, fronts, npc,
                                                       hint, samples[4], nbst, ground_band)
        if h <= H_TINY * max(1.0, abs(v)) and stop > 0 and h > -1e-9:
            h = 0.0
        elif h <= 0.0:
            return ST_FAIL
        h, final = aim_at_target(h, t_now, t_target, y[IB], k1[IB])
        if final:
            stop = 0
        status, h, stop, stop_g, edge_j, snapped, final, err = try_step(
            v, h, stop, stop_g, edge_j, snapped, final, t_target, ci, n0, nbst, sail_band, y, st, par, ctrl, nctrl,
            mir, hist, npc, hint, samples, ks, work)
        if status != GO_ON:
            return status
        v_end = stop_g if (stop > 0) else v + h
        err_h = 0.0
        if h > 0.0:
            nm = interior_samples(v, h, ci, y, st, par, ctrl, nctrl, mir, hist, npc, hint, samples, ks, work, nbst)
            err_h = history_error(v, h, v_end, nm, rtol, y, k1, samples, work, gq, sx)
            if err_h > 1.0 and h > 1e-9 * max(1.0, abs(v)):
                st[S_NREJ] += 1
                st[S_REJ_H] += 1
                st[S_REJFLAG] = 1.0
                st[S_H] = h * max(SHRINK_MIN, SAFETY * err_h ** -REJ_EXP)
                continue
        else:
            hold_samples(v, y, n0, samples)
        sst, ynew = samples[2], work[0]
        sst[0, 0] = v
        sst[0, 1] = y[IQ]
        sst[0, 2] = y[IB]
        sst[3, 0] = v_end
        sst[3, 1] = ynew[IQ]
        sst[3, 2] = ynew[IB]
        store_piece(npc, h, ci, st, par, ctrl, mir, hist, fronts, samples, vals)
        if par[P_THERM] > 0.5:
            sample_temperatures(st, samples[1], th_p, th_c)
        take_node(v_end, y, st, samples, ks, work)
        next_step_size(h, max(err, err_h), stop, final, snapped, st)
        st[S_NZERO] = st[S_NZERO] + 1.0 if h == 0.0 else 0.0
        if st[S_NZERO] > ZERO_STEPS_MAX:
            return ST_STUCK
        disc = stop > 0
        if disc:
            node_fronts(v_end, stop, edge_j, y, st, k1, par, ctrl, nctrl, mir, hist, fronts, hint, samples)
        else:
            carry_end_samples(st, samples)
        st[S_FSAL] = 1.0
        if rec_level > 0:
            record_node(v_end, disc, y, st, samples, rec, rec_c, rec_level)


SCRATCH = ("hint", "scr", "sst", "ncs", "bst", "s4")
""":func:`advance`'s scratch arguments, in order: the piece-search hint (1, int64), ynew, ytmp, k2..k7
and the dense output (9 x NY), v, q and beta at the step's four samples (4 x 3), the samples' component
counts (4, int64), the sail band status of each component (int64, one per component slot), and the
history check's and the piece build's vectors gq, sx, vals (3 x 4)."""


def new_scratch(ncap: int) -> dict[str, np.ndarray]:
    """A scratch for :func:`advance` of pieces of ``ncap`` component slots (by :data:`SCRATCH` name)."""
    return {"hint": np.zeros(1, dtype=np.int64), "scr": np.zeros((9, NY)), "sst": np.zeros((4, 3)),
            "ncs": np.zeros(4, dtype=np.int64), "bst": np.zeros(ncap, dtype=np.int64), "s4": np.zeros((3, 4))}
