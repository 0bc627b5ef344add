"""The lumped tail: the oldest components of a piece merged into one where no mirror tells them apart (issue 13).

See docs/solver.md, "Lumped tail", and :func:`mdep_env.physics.kernel.rhs.responses_alike`.
"""

from __future__ import annotations

import math

import numba

from mdep_env.core.constants import C_M_S as C
from mdep_env.physics.kernel.layout import P_B, P_DOPP, P_PTOL, P_RTOL, P_TF, PIECE, S_NMERGE
from mdep_env.physics.kernel.rhs import responses_alike

LUMP_PAYS = 4.0  # lump only components whose power outlives merge_after round trips this many times over


@numba.njit(**PIECE)
def lump_tail(npc, n, mcap, target, sst, scut_ratio, focus, par, sk, sp, stab, gk, gp, gtab, pc_X, pc_Y, pc_W,
              pc_lo, pc_hi, st):
    """Lump the newest slots of piece ``npc`` (``n`` of them) into one tail, down to ``mcap`` slots.

    ``target`` > 0: the decision was taken at the first piece since the last front, and this piece
    lumps down to ``target`` slots without testing again (a refusal holds likewise: the caller
    does not call). The pieces between two fronts then have
    the same slots, so the light read from them never changes its components inside a step; where
    the tail's members have drifted apart since, the straddling power books into the error bound
    (``S_MERR``). A decision tested afresh on every piece flipped from piece to piece as the
    commanded cut-off moved: components then appeared inside a step with no front to stop on, and
    the step controller stalled there.

    Slot ``n - 1`` (the oldest light, possibly a tail already, its lowest member's frequency in
    ``pc_lo[npc]``, its highest in ``pc_hi[npc]``) absorbs slot ``n - 2`` while there are more than
    ``mcap`` and the newcomer is alike (:func:`responses_alike`, tolerance rtol, at each of the four
    samples) to the tail's mean frequency, to its lowest member, and to where that member will be
    after the round trips it can still make (to the launch's end, or until a power loss of ``b``
    per trip takes it below ``power_tol``): a tail never forms from members that will meet an edge
    (the cut-off, a band edge) while they matter. Where a loss of ``b`` per trip ends the newcomer
    within ``LUMP_PAYS x mcap`` round trips, the live components stay few anyway and nothing is
    lumped: a front that reaches a tail comes back on it every round trip while the tail lives, so
    lumping short-lived components costs more steps than it saves. Powers add (so the ledger's sums
    are unchanged), the frequency becomes the power-weighted mean. Returns the slots left.
    """
    tol = par[P_RTOL]
    scut = max(scut_ratio, 1e-300)
    b = par[P_B]
    dopp = par[P_DOPP] > 0.5
    while n > (target if target > 0 else mcap):
        i = n - 2
        t = n - 1
        for s in range(4 if target == 0 else 0):
            # (a slot without power at a sample has no frequency there to compare)
            if pc_X[npc, i, s] <= 0.0 or pc_X[npc, t, s] <= 0.0:
                continue
            sD = math.sqrt((1.0 - sst[s, 2]) / (1.0 + sst[s, 2]))
            wi = pc_W[npc, i, s]
            wlo = min(pc_lo[npc, s], wi)
            life = math.inf  # round trips before a loss of b per trip takes the newcomer below power_tol
            if b < 1.0 and par[P_PTOL] > 0.0:
                life = max(math.log(par[P_PTOL] / pc_X[npc, i, s]) / math.log(b), 0.0)
            if life < LUMP_PAYS * mcap:
                return n
            if dopp:
                q = sst[s, 1]
                trips = min(max(par[P_TF] - (sst[s, 0] + q / C), 0.0) * C / (2.0 * q), life)
                wlo *= math.exp(trips * math.log(sD * sD))
            if not (responses_alike(wi, pc_W[npc, t, s], sD, sst[s, 1], focus, scut, par, sk, sp, stab, gk, gp,
                                    gtab, tol)
                    and responses_alike(wi, pc_lo[npc, s], sD, sst[s, 1], focus, scut, par, sk, sp, stab, gk,
                                        gp, gtab, tol)
                    and responses_alike(wi, wlo, sD, sst[s, 1], focus, scut, par, sk, sp, stab, gk, gp, gtab, tol)):
                return n
        for s in range(4):
            xi = pc_X[npc, i, s]
            xt = pc_X[npc, t, s]
            wi = pc_W[npc, i, s]
            if xt <= 0.0:
                pc_lo[npc, s] = wi
                pc_hi[npc, s] = wi
            elif xi > 0.0:
                pc_W[npc, i, s] = (xi * wi + xt * pc_W[npc, t, s]) / (xi + xt)
                pc_lo[npc, s] = min(pc_lo[npc, s], wi)
                pc_hi[npc, s] = max(pc_hi[npc, s], wi)
            else:
                pc_W[npc, i, s] = pc_W[npc, t, s]
            pc_X[npc, i, s] = xi + xt
            pc_Y[npc, i, s] += pc_Y[npc, t, s]
        st[S_NMERGE] += 1
        n -= 1
    return n
