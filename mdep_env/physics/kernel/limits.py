"""How far the next step may go: the history's piece ends and kinks, the fronts, the control changes, M_DE's band edge.

A step stops exactly on every event that makes the right-hand side non-smooth (the Runge-Kutta
pair assumes a smooth one), and on the history's piece boundaries where the light read from it
has a slope jump the quadrature would feel. The sail's own band edge is found after the step
(:func:`mdep_env.physics.kernel.step.try_step`): it depends on where the step takes the sail.
"""

from __future__ import annotations

import math

import numba

from mdep_env.physics.kernel.called import f_up_called, mirror_ra_called
from mdep_env.physics.kernel.history import find_piece, lagrange4, lagrange4_slope, lookup_W, piece_value
from mdep_env.physics.kernel.layout import (
    EPS_SIDE,
    I_ARR,
    IB,
    INSIDE,
    IQ,
    LEFT,
    P_B,
    P_DDE,
    P_DELAY,
    P_DIFF,
    P_DS,
    P_HMAX,
    P_PHI,
    P_RTOL,
    PIECE,
    RIGHT,
    S_FRHEAD,
    S_H,
    S_NFR,
    SMALL_PIECE,
)
from mdep_env.physics.kernel.rhs import in_band
from mdep_env.physics.kernel.tableau import kink_quadrature_error

SNAP_MIN = 0.7  # end a step on a history piece boundary if that keeps >= 70 % of it (smaller: the grid never coarsens)


@numba.njit(**PIECE)
def kink_stop(v, h, y, n0, rtol, par, ctrl, ci, sk, sp, stab, gk, gp, gtab, pc_g, pc_n, pc_X, pc_Y, pc_W, npc, hint, bst,
              nbst):
    """The step (s) from ``v`` to the first history kink inside [v, v + h] the step must not straddle.

    Every force jump at the sail puts a slope jump into the light reflected there, and its images
    travel up the component chain; only the first link is a tracked front. Inside a step they
    are slope jumps at history piece boundaries. The trajectory's error estimate sees the ones
    that carry force; nothing sees the energies the sail absorbs, transmits or spills, nor the
    light lost at the ground, which are integrated by the same quadrature (a transmitted
    out-of-band component carries large power and no force). A boundary whose slope jumps of
    those powers would cost that quadrature more than ``rtol`` times the energy arrived so far
    ends the step. Returns ``h`` when there is none.
    """
    j = find_piece(v, RIGHT, pc_g, npc, hint[0])
    if j < 0:
        return h
    tol = rtol * max(y[I_ARR], 1e-300)
    beta = y[IB]
    sD = math.sqrt((1.0 - beta) / (1.0 + beta))
    b = par[P_B]
    mode = int(par[P_DIFF])
    scut = max(ctrl[2, ci], 1e-300)
    focus = ctrl[3, ci]
    tiny = 1e-10 * max(1.0, abs(v))
    while j + 1 < npc:
        gb = pc_g[j + 1, 0]
        if gb >= v + h:
            break
        # (a piece shorter than ``tiny``, between coincident stops, has no usable slope)
        if gb > v + tiny and pc_g[j, 3] - pc_g[j, 0] > tiny and pc_g[j + 1, 3] - pc_g[j + 1, 0] > tiny:
            wl = lagrange4_slope(pc_g[j, 0], pc_g[j, 1], pc_g[j, 2], pc_g[j, 3], gb)
            wr = lagrange4_slope(pc_g[j + 1, 0], pc_g[j + 1, 1], pc_g[j + 1, 2], pc_g[j + 1, 3], gb)
            jump = 0.0  # W/s
            for m in range(min(min(pc_n[j], pc_n[j + 1]), n0 - 1)):
                dY = 0.0
                dX = 0.0
                for k in range(4):
                    dY += wr[k] * pc_Y[j + 1, m, k] - wl[k] * pc_Y[j, m, k]
                    dX += wr[k] * pc_X[j + 1, m, k] - wl[k] * pc_X[j, m, k]
                W = pc_W[j, m, 3]
                rg = b * mirror_ra_called(gk, gp, gtab, W / scut)[0]
                i = m + 1
                if i < nbst:
                    rs = sp[2] if bst[i] == 1 else sp[4]
                else:
                    rs = mirror_ra_called(sk, sp, stab, sD * W)[0]
                fup = f_up_called(mode, y[IQ], W, par[P_DS], par[P_DDE], par[P_PHI], focus)
                jump += abs(dY) * rg * (1.0 - rs * fup) + abs(dX - rg * dY)
            if jump * h * h * kink_quadrature_error((gb - v) / h) > tol:
                return gb - v
        j += 1
    return h


@numba.njit(**SMALL_PIECE)
def snap_to_piece(v, h, pc_g, npc, hint):
    """``h`` shortened to end on the start of the piece that holds ``v + h``, if that keeps >= SNAP_MIN of it.

    The history is a cubic per piece, only continuous across piece boundaries: a step that ends on
    one sees a smooth integrand instead of a kink at a random place.
    """
    jb = find_piece(v + h, LEFT, pc_g, npc, hint[0])
    if jb >= 0:
        gb = pc_g[jb, 0]
        if v + SNAP_MIN * h < gb < v + h:
            h = gb - v
    return h


@numba.njit(**PIECE)
def ground_edge_stop(v, h, stop, stop_g, n0, ci, ctrl, mir, hist, npc, hint):
    """The first crossing of M_DE's band edge (with the cut-off in force) by a component in [v, v + h].

    Each component's lab frequency at the ground is read from the history at both ends of the step;
    where its in-band status differs the crossing is bisected to the last digit. Returns
    ``(h, stop, stop_g, edge_j)``: updated (``stop`` 3, ``edge_j`` the component at the sail) if
    a crossing comes first, else as given (``edge_j`` -1).
    """
    _sk, _sp, _stab, _gk, gp, _gtab = mir
    pc_g, _pc_t, pc_n, _pc_X, _pc_Y, pc_W, _pc_lo, _pc_hi, _pc_tl, _pc_cum, _pc_E = hist
    edge_j = -1
    g1 = v + h
    scut = max(ctrl[2, ci], 1e-300)
    # the pieces and weights at the two ends are the same for every component (lookup_W, hoisted)
    j0 = find_piece(v, RIGHT, pc_g, npc, hint[0])
    j1 = find_piece(g1, LEFT, pc_g, npc, hint[0])
    n_j0 = pc_n[j0] if j0 >= 0 else 0
    n_j1 = pc_n[j1] if j1 >= 0 else 0
    wa = lagrange4(pc_g[j0, 0], pc_g[j0, 1], pc_g[j0, 2], pc_g[j0, 3], v) if n_j0 > 0 else (0.0, 0.0, 0.0, 0.0)
    wb = lagrange4(pc_g[j1, 0], pc_g[j1, 1], pc_g[j1, 2], pc_g[j1, 3], g1) if n_j1 > 0 else (0.0, 0.0, 0.0, 0.0)
    for m in range(min(n0 - 1, min(n_j0, n_j1))):
        w0 = piece_value(wa, pc_W, j0, m)
        w1 = piece_value(wb, pc_W, j1, m)
        if w0 < 0.0 or w1 < 0.0:
            continue
        s0 = in_band(w0 * (1.0 - EPS_SIDE) / scut, gp)
        s1 = in_band(w1 * (1.0 + EPS_SIDE) / scut, gp)
        if s0 != s1:
            lo = v
            hi = g1
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if mid <= lo or mid >= hi:
                    break
                wm = lookup_W(mid, INSIDE, m, pc_g, pc_n, pc_W, npc, hint)
                if in_band(wm / scut, gp) == s0:
                    lo = mid
                else:
                    hi = mid
            if hi - v <= h:
                h = hi - v
                stop = 3
                stop_g = hi
                edge_j = m + 1
    return h, stop, stop_g, edge_j


@numba.njit(**PIECE)
def step_limits(v, y, st, n0, ci, par, ctrl, nctrl, mir, hist, fronts, npc, hint, bst, nbst, ground_band):
    """The longest step from ``v`` (s of ground time) the events allow, and the event it ends on.

    Returns ``(h, snapped, stop, stop_g, edge_j)``: ``snapped`` if it ends on a history kink,
    ``stop`` 0 (none), 1 (a front), 2 (a control change) or 3 (M_DE's band edge) at ground time
    ``stop_g``, ``edge_j`` the component whose edge it is (-1: none).
    """
    pc_g = hist[0]
    fr_g = fronts[0]
    h = min(st[S_H], par[P_HMAX])
    snapped = False
    stop = 0
    stop_g = 0.0
    if npc > 0:
        h = min(h, pc_g[npc - 1, 3] - v)
        if par[P_DELAY] < 0.5:
            h = snap_to_piece(v, h, pc_g, npc, hint)
            sk, sp, stab, gk, gp, gtab = mir
            hk = kink_stop(v, h, y, n0, par[P_RTOL], par, ctrl, ci, sk, sp, stab, gk, gp, gtab, pc_g, hist[2], hist[3],
                           hist[4], hist[5], npc, hint, bst, nbst)
            if hk < h:
                h = hk
                snapped = True
    head = int(st[S_FRHEAD])
    if head < int(st[S_NFR]) and fr_g[head] - v <= h:
        h = fr_g[head] - v
        stop = 1
        stop_g = fr_g[head]
    if ci + 1 < nctrl and ctrl[0, ci + 1] - v <= h:
        h = ctrl[0, ci + 1] - v
        stop = 2
        stop_g = ctrl[0, ci + 1]
    edge_j = -1
    if ground_band and npc > 0:
        h, stop, stop_g, edge_j = ground_edge_stop(v, h, stop, stop_g, n0, ci, ctrl, mir, hist, npc, hint)
    return h, snapped, stop, stop_g, edge_j


@numba.njit(**SMALL_PIECE)
def aim_at_target(h, t_now, t_target, beta, dbeta_dv):
    """``(h, final)``: the step shortened to end at the sail time ``t_target`` (s) if ``h`` would pass it.

    Sail time is ``v + q/c``, so dt/dv = 1/(1 - beta); the step to the target is the root of its
    quadratic Taylor model (three Newton iterations); :func:`mdep_env.physics.kernel.step.try_step`
    corrects the remainder after the step.
    """
    final = False
    dvdt = 1.0 - beta
    t_pred = t_now + h / dvdt + 0.5 * h * h * dbeta_dv / (dvdt * dvdt)
    if t_pred >= t_target:
        a2 = 0.5 * dbeta_dv / (dvdt * dvdt)
        a1 = 1.0 / dvdt
        rem = t_target - t_now
        hh = rem / a1
        for _ in range(3):
            hh = hh - (a1 * hh + a2 * hh * hh - rem) / (a1 + 2 * a2 * hh)
        if hh < h:
            h = hh
            final = True
    return h, final
