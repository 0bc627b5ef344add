"""The history piece a step leaves: the light the sail reflected during it, at the step's four Lobatto samples.

Written by the stepper (:mod:`mdep_env.physics.kernel.step`) once a step is accepted; read back by the
right-hand side one round trip later (:mod:`mdep_env.physics.kernel.history`). Components below the
power tolerance are dropped (their energy booked), the oldest may be lumped into a tail
(:mod:`mdep_env.physics.kernel.tail`), and where the tail's slots change a front is stored.
"""

from __future__ import annotations

import numba

from mdep_env.core.constants import C_M_S as C
from mdep_env.physics.kernel.history import insert_front, piece_integral
from mdep_env.physics.kernel.layout import (
    NSMP,
    P_MERGE,
    P_PTOL,
    PIECE,
    S_DROP,
    S_LUMPN,
    S_MERR,
    S_NPC,
    SMALL_PIECE,
    ZERO,
)
from mdep_env.physics.kernel.tail import lump_tail


@numba.njit(**SMALL_PIECE)
def piece_keys(npc, ptol, samples, hist):
    """Piece ``npc``'s ground and sail times, its samples padded to one count; the components it keeps (power > ptol)."""
    smp, _aux, sst, ncs, _bst = samples
    pc_g, pc_t, pc_n = hist[0], hist[1], hist[2]
    nn = max(max(ncs[0], ncs[1]), max(ncs[2], ncs[3]))
    for s in range(4):
        for i in range(ncs[s], nn):
            for c in range(NSMP):
                smp[c, s, i] = 0.0
    keep = ZERO
    for i in range(nn):
        for s in range(4):
            if smp[0, s, i] > ptol:
                keep = i + 1
                break
    for s in range(4):
        pc_g[npc, s] = sst[s, 0] + 2.0 * sst[s, 1] / C
        pc_t[npc, s] = sst[s, 0] + sst[s, 1] / C
    pc_n[npc] = keep
    return nn, keep


@numba.njit(**SMALL_PIECE)
def piece_values(npc, nn, keep, samples, hist, vals):
    """Copy the kept components' samples into piece ``npc``; ``(energy kept, energy dropped)`` (J, Gauss quadrature)."""
    smp, _aux, _sst, ncs, _bst = samples
    pc_g, _pc_t, _pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, _pc_tl, _pc_cum, _pc_E = hist
    e_keep = 0.0
    e_drop = 0.0
    for i in range(nn):
        for s in range(4):
            vals[s] = smp[0, s, i]
        e = piece_integral(pc_g[npc], vals, pc_g[npc, 0], pc_g[npc, 3])
        if i < keep:
            e_keep += e
            for s in range(4):
                pc_X[npc, i, s] = smp[0, s, i]
                pc_Y[npc, i, s] = smp[1, s, i]
                pc_W[npc, i, s] = smp[2, s, i]
        else:
            e_drop += e
    if keep > 0:
        for s in range(4):
            # (channels 5 and 6 are written for the newest component of each sample only)
            last = keep - 1 == ncs[s] - 1
            pc_lo[npc, s] = smp[5, s, keep - 1] if last else smp[2, s, keep - 1]
            pc_hi[npc, s] = smp[6, s, keep - 1] if last else smp[2, s, keep - 1]
    return e_keep, e_drop


@numba.njit(**SMALL_PIECE)
def piece_tail(npc, keep, ci, st, par, ctrl, mir, hist, fronts, samples):
    """Lump piece ``npc``'s oldest components into a tail where allowed, flag it, and put a front where its slots change."""
    sst = samples[2]
    pc_g, _pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, _pc_cum, _pc_E = hist
    mcap = int(par[P_MERGE])
    target = int(st[S_LUMPN])
    if mcap > 0 and keep > mcap and target >= 0:
        sk, sp, stab, gk, gp, gtab = mir
        pc_n[npc] = lump_tail(npc, keep, mcap, target, sst, ctrl[2, ci], ctrl[3, ci], par, sk, sp, stab, gk, gp, gtab,
                              pc_X, pc_Y, pc_W, pc_lo, pc_hi, st)
        if target == 0:
            st[S_LUMPN] = pc_n[npc] if pc_n[npc] < keep else -1
    nt = pc_n[npc]
    pc_tl[npc] = 0
    if nt > 0:
        for s in range(4):
            if pc_lo[npc, s] < pc_W[npc, nt - 1, s] or pc_hi[npc, s] > pc_W[npc, nt - 1, s]:
                pc_tl[npc] = 1
    if mcap > 0 and target == 0 and npc > 0 and (pc_tl[npc] == 1 or pc_tl[npc - 1] == 1) \
            and pc_n[npc] != pc_n[npc - 1]:
        # the tail changes its slots where this piece starts: where that light returns, a
        # step must end, as on any front
        insert_front(pc_g[npc, 0], max(min(pc_n[npc], pc_n[npc - 1]) - 1, 0), fronts[0], fronts[1], st)


@numba.njit(**PIECE)
def store_piece(npc, h, ci, st, par, ctrl, mir, hist, fronts, samples, vals):
    """The history piece of the light the sail reflected during the step (``h`` 0: an empty piece, not counted)."""
    pc_n, pc_tl, pc_cum, pc_E = hist[2], hist[8], hist[9], hist[10]
    nn, keep = piece_keys(npc, par[P_PTOL], samples, hist)
    e_keep = 0.0
    e_drop = 0.0
    if h > 0.0:
        e_keep, e_drop = piece_values(npc, nn, keep, samples, hist, vals)
        piece_tail(npc, keep, ci, st, par, ctrl, mir, hist, fronts, samples)
    else:
        pc_n[npc] = 0
        pc_tl[npc] = 0
    pc_cum[npc] = (pc_cum[npc - 1] + pc_E[npc - 1]) if npc > 0 else 0.0
    pc_E[npc] = e_keep
    st[S_DROP] += e_drop
    if h > 0.0:
        st[S_NPC] = npc + 1
    if h > 0.0:
        aux = samples[1]
        st[S_MERR] += 0.5 * h * (aux[0, 4] + aux[3, 4])
