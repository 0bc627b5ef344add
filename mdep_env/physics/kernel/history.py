"""The history of the light on its way down and the fronts it carries: pieces, their interpolation, the ledger window.

One *piece* per accepted step holds, at the step's four Lobatto samples, every component's power
reflected to the ground plane (``pc_X``), the power on M_DE (``pc_Y``) and the lab frequency
(``pc_W``), keyed by the ground time it reaches M_DE (``pc_g``) and the sail time it left (``pc_t``);
the light read back at a ground time is the cubic Lagrange interpolant through one piece's samples.
A *front* is a discontinuity of that light: the ground time ``fr_g`` it reaches the sail again and the
lowest component ``fr_j`` it affects (sorted, consumed from ``S_FRHEAD``).
"""

from __future__ import annotations

import numba
import numpy as np

from mdep_env.physics.kernel.called import mirror_ra_called
from mdep_env.physics.kernel.layout import INSIDE, P_B, PIECE, S_FRHEAD, S_NFR
from mdep_env.physics.kernel.tableau import GL_W, GL_X


@numba.njit(cache=True, inline="always")
def lagrange4(x0, x1, x2, x3, x):
    """Cubic Lagrange weights at ``x`` for nodes x0..x3 (a tuple: no array to allocate in the hot paths)."""
    d0 = x - x0
    d1 = x - x1
    d2 = x - x2
    d3 = x - x3
    return (d1 * d2 * d3 / ((x0 - x1) * (x0 - x2) * (x0 - x3)),
            d0 * d2 * d3 / ((x1 - x0) * (x1 - x2) * (x1 - x3)),
            d0 * d1 * d3 / ((x2 - x0) * (x2 - x1) * (x2 - x3)),
            d0 * d1 * d2 / ((x3 - x0) * (x3 - x1) * (x3 - x2)))


@numba.njit(cache=True)
def lagrange4_slope(x0, x1, x2, x3, x):
    """Derivative at ``x`` of the cubic Lagrange weights for nodes x0..x3 (a tuple)."""
    d0 = x - x0
    d1 = x - x1
    d2 = x - x2
    d3 = x - x3
    return ((d2 * d3 + d1 * d3 + d1 * d2) / ((x0 - x1) * (x0 - x2) * (x0 - x3)),
            (d2 * d3 + d0 * d3 + d0 * d2) / ((x1 - x0) * (x1 - x2) * (x1 - x3)),
            (d1 * d3 + d0 * d3 + d0 * d1) / ((x2 - x0) * (x2 - x1) * (x2 - x3)),
            (d1 * d2 + d0 * d2 + d0 * d1) / ((x3 - x0) * (x3 - x1) * (x3 - x2)))


@numba.njit(**PIECE)
def find_piece(x, side, keys, npc, hint):
    """Index of the piece whose key range [keys[j,0], keys[j,3]] holds ``x``.

    ``side`` = +1 takes right limits at piece boundaries, -1 left limits.
    Returns -1 before the first piece and -2 after the last one.
    """
    if npc == 0:
        return -1
    if x < keys[0, 0] or (x == keys[0, 0] and side < 0):
        return -1
    last = npc - 1
    if x > keys[last, 3] or (x == keys[last, 3] and side > 0):
        if x - keys[last, 3] <= 1e-15 * max(1.0, abs(x)):
            return last
        return -2
    j = min(max(hint, 0), last)
    if x > keys[j, 3] or (x == keys[j, 3] and side > 0 and j < last):
        lo, hi = j + 1, last
    elif x < keys[j, 0] or (x == keys[j, 0] and side < 0 and j > 0):
        lo, hi = 0, j - 1
    else:
        return j
    while lo < hi:
        mid = (lo + hi) // 2
        if x > keys[mid, 3] or (x == keys[mid, 3] and side > 0):
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(**PIECE)
def control_index(g, side, ctrl_g, nctrl):
    """Index of the control segment that holds ground time ``g``."""
    lo, hi = 0, nctrl - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if ctrl_g[mid] < g or (ctrl_g[mid] == g and side > 0):
            lo = mid
        else:
            hi = mid - 1
    return lo


@numba.njit(cache=True, inline="always")
def piece_value(wts, pc, j, m):
    """Component ``m`` of piece ``j`` of a history channel ``pc`` at the point of the Lagrange weights ``wts``."""
    return wts[0] * pc[j, m, 0] + wts[1] * pc[j, m, 1] + wts[2] * pc[j, m, 2] + wts[3] * pc[j, m, 3]


@numba.njit(**PIECE)
def lookup_W(g, side, m, pc_g, pc_n, pc_W, npc, hint):
    """Lab frequency of ground-arrival component ``m`` at ground time ``g`` (-1 if absent)."""
    j = find_piece(g, side, pc_g, npc, hint[0])
    if j < 0 or m >= pc_n[j]:
        return -1.0
    return piece_value(lagrange4(pc_g[j, 0], pc_g[j, 1], pc_g[j, 2], pc_g[j, 3], g), pc_W, j, m)


@numba.njit(**PIECE)
def piece_integral(pg, vals, a, b):
    """Integral over ground time [a, b] of the cubic through (pg[k], vals[k]) (5-point Gauss)."""
    if b <= a:
        return 0.0
    s = 0.0
    for m in range(5):
        x = a + GL_X[m] * (b - a)
        wts = lagrange4(pg[0], pg[1], pg[2], pg[3], x)
        s += GL_W[m] * (wts[0] * vals[0] + wts[1] * vals[1] + wts[2] * vals[2] + wts[3] * vals[3])
    return s * (b - a)


@numba.njit(cache=True)
def insert_front(g, jlo, fr_g, fr_j, st):
    """Insert a front (ground time g, lowest affected component jlo), merging near-duplicates."""
    head = int(st[S_FRHEAD])
    n = int(st[S_NFR])
    tol = 1e-12 * max(1.0, abs(g))
    pos = n
    for m in range(head, n):
        if abs(fr_g[m] - g) <= tol:
            fr_j[m] = min(fr_j[m], jlo)
            return
        if fr_g[m] > g:
            pos = m
            break
    for m in range(n, pos, -1):
        fr_g[m] = fr_g[m - 1]
        fr_j[m] = fr_j[m - 1]
    fr_g[pos] = g
    fr_j[pos] = jlo
    st[S_NFR] = n + 1


@numba.njit(**PIECE)
def tail_index(pc_n, pc_tl, npc):
    """The component index at the sail of the lumped tail in the newest piece (a large number if none)."""
    if npc > 0 and pc_tl[npc - 1] == 1:
        return pc_n[npc - 1]
    return 1 << 40


@numba.njit(cache=True)
def window(v_a, v_b, ctrl, nctrl, gk, gp, gtab, par, pc_g, pc_n, pc_X, pc_Y, pc_W, pc_cum, pc_E, npc):
    """Ground arrivals and M_DE re-emission over ground times (v_a, v_b], and cumulative arrivals.

    Returns (cum_arrivals(v_a) J, arrivals in window J, re-emitted in window J, total stored arrivals J).
    """
    b = par[P_B]
    vals = np.empty(4)
    total = (pc_cum[npc - 1] + pc_E[npc - 1]) if npc > 0 else 0.0
    cum_a = pc_cum[0] if npc > 0 else 0.0
    arr = 0.0
    dep = 0.0
    for jj in range(npc):
        g0 = pc_g[jj, 0]
        g3 = pc_g[jj, 3]
        if g3 <= g0:
            continue
        n = pc_n[jj]
        # cumulative at v_a
        if g3 <= v_a:
            cum_a = pc_cum[jj] + pc_E[jj]
        elif g0 < v_a:
            cum_a = pc_cum[jj]
            for i in range(n):
                for s in range(4):
                    vals[s] = pc_X[jj, i, s]
                cum_a += piece_integral(pc_g[jj], vals, g0, v_a)
        lo = max(g0, v_a)
        hi = min(g3, v_b)
        if hi <= lo:
            continue
        for i in range(n):
            for s in range(4):
                vals[s] = pc_X[jj, i, s]
            arr += piece_integral(pc_g[jj], vals, lo, hi)
        for m in range(5):
            x = lo + GL_X[m] * (hi - lo)
            wts = lagrange4(pc_g[jj, 0], pc_g[jj, 1], pc_g[jj, 2], pc_g[jj, 3], x)
            ci = control_index(x, INSIDE, ctrl[0], nctrl)
            sc = max(ctrl[2, ci], 1e-300)
            acc = 0.0
            for i in range(n):
                Y = wts[0] * pc_Y[jj, i, 0] + wts[1] * pc_Y[jj, i, 1] + wts[2] * pc_Y[jj, i, 2] + wts[3] * pc_Y[jj, i, 3]
                W = wts[0] * pc_W[jj, i, 0] + wts[1] * pc_W[jj, i, 1] + wts[2] * pc_W[jj, i, 2] + wts[3] * pc_W[jj, i, 3]
                if Y > 0.0:
                    acc += b * mirror_ra_called(gk, gp, gtab, W / sc)[0] * Y
            dep += GL_W[m] * acc * (hi - lo)
    return cum_a, arr, dep, total



@numba.njit(cache=True, _nrt=False)
def compact_fronts(fr_g, fr_j, st):
    """Move the pending fronts to the front of their arrays (the consumed ones are never read again)."""
    head = int(st[S_FRHEAD])
    nf = int(st[S_NFR])
    if head > 0:
        for m in range(head, nf):
            fr_g[m - head] = fr_g[m]
            fr_j[m - head] = fr_j[m]
        st[S_NFR] = nf - head
        st[S_FRHEAD] = 0
