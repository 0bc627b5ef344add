"""The right-hand side of the cavity: the state's derivative in ground time from the light now at the sail.

The light at the sail at ground time v is the laser's (component 0) and the history's components
(read from the pieces at v, or at the approximate delay's sail time); each meets the sail's mirror
and capture fraction, and what it reflects is sampled for the next piece (``want``). See
:mod:`mdep_env.physics.kernel` for the variable v and :mod:`mdep_env.physics.kernel.history` for the pieces.
"""

from __future__ import annotations

import math

import numba

from mdep_env.core.constants import C_M_S as C
from mdep_env.core.mirrors import mirror_ra
from mdep_env.physics.diffraction import f_down, f_up
from mdep_env.physics.kernel.called import f_down_called, f_up_called, mirror_ra_called
from mdep_env.physics.kernel.history import control_index, find_piece, lagrange4
from mdep_env.physics.kernel.layout import (
    EPS_SIDE,
    I_ABS,
    I_ARR,
    I_GDEP,
    I_GLOST,
    I_REFL,
    I_SPILL,
    I_TRANS,
    IB,
    IQ,
    P_B,
    P_DDE,
    P_DELAY,
    P_DIFF,
    P_DOPP,
    P_DS,
    P_K,
    P_M,
    P_P0,
    P_PHI,
    P_RTOL,
    P_WL,
    PIECE,
)


@numba.njit(**PIECE)  # allocates nothing: no reference counting of its array arguments
def evaluate(v, q, beta, side, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
             pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, npc, hint, dy, want, slot, smp, aux, bst, nbst):
    """Right-hand side d/dv of the state at ground time ``v`` with the sail at (q, beta).

    The mirrors are ``(sk, sp, stab)`` (the sail's) and ``(gk, gp, gtab)`` (M_DE's), as
    :func:`mdep_env.core.mirrors.mirror_ra` reads them; the history is its first ``npc`` pieces.
    (Flat arrays, not the stepper's bundles: unpacking a bundle inside this hot function, or inside
    ``limits.kink_stop``, cost 2-15 % of the kernel's time; :func:`rhs` unpacks them where inlined.)

    ``side`` selects one-sided limits at a discontinuity (+1 right, -1 left, 0 interior).
    ``ci`` is the control segment in force at ground time v. For a band sail, components
    ``i < nbst`` take the band status ``bst[i]`` (1 in band) instead of reading it from their
    sail-frame frequency: a step freezes the statuses of its start, so every stage, sample and
    quadrature of one step sees the same mirror (the stage states at the step's end differ from
    the end state by more than any one-sided offset, and a crossing located to the last digit
    would otherwise put some stages on the far side of the edge and some not). Writes ``dy`` and
    ``aux[slot] = [force N, beam power at sail W, sail-frame absorbed power W, live count,
    power reaching the ground plane of a lumped tail that straddles a mirror edge W]``;
    with ``want``, ``smp[:, slot, i]`` = [power reflected to the ground plane X (W),
    power on M_DE Y (W), lab frequency after reflection (rad/s), beam power at the
    sail P (W), sail-frame frequency (rad/s), lowest and highest member's lab frequency after
    reflection (rad/s; the frequency itself unless i is a lumped tail; written for the newest
    component only)] of component i. The
    newest history slot of a piece with ``pc_tl`` set is a lumped tail whose lowest and highest
    members' frequencies are ``pc_lo`` and ``pc_hi``. Returns the number of components at the sail (live or not).
    """
    D = (1.0 - beta) / (1.0 + beta)
    sD = math.sqrt(D)
    two = par[P_K] == 2.0
    Dk = D * D if two else D
    Dkm1 = D if two else 1.0
    inv1mb = 1.0 / (1.0 - beta)
    mode = int(par[P_DIFF])
    ds = par[P_DS]
    dde = par[P_DDE]
    phi = par[P_PHI]
    dopp = par[P_DOPP] > 0.5
    b = par[P_B]
    # one-sided limits: frequencies fall in time, so the left limit is a hair higher
    wshift = 1.0 - side * EPS_SIDE
    focus = ctrl[3, ci]

    wts = (0.0, 0.0, 0.0, 0.0)
    n_hist = 0
    j = -1
    cig = ci
    rtol = par[P_RTOL]
    straddle = 0.0
    if par[P_DELAY] < 0.5:
        j = find_piece(v, side, pc_g, npc, hint[0])
        if j >= 0:
            hint[0] = j
            wts = lagrange4(pc_g[j, 0], pc_g[j, 1], pc_g[j, 2], pc_g[j, 3], v)
            n_hist = pc_n[j]
    else:
        tau = v + q / C - 2.0 * q / (C * (1.0 + beta))
        j = find_piece(tau, side, pc_t, npc, hint[0])
        if j == -2:
            j = npc - 1  # the approximate delay may reach a hair past the newest sample
        if j >= 0:
            hint[0] = j
            wts = lagrange4(pc_t[j, 0], pc_t[j, 1], pc_t[j, 2], pc_t[j, 3], tau)
            n_hist = pc_n[j]
            gm = wts[0] * pc_g[j, 0] + wts[1] * pc_g[j, 1] + wts[2] * pc_g[j, 2] + wts[3] * pc_g[j, 3]
            cig = control_index(gm, side, ctrl[0], nctrl)
    scut = max(ctrl[2, cig], 1e-300)

    force_sum = 0.0
    X = 0.0
    arr = 0.0
    spill = 0.0
    absr = 0.0
    trans = 0.0
    refl = 0.0
    glost = 0.0
    gdep = 0.0
    psail = 0.0
    nalive = 0
    ncomp = 1 + n_hist
    for i in range(ncomp):
        if i == 0:
            U = par[P_P0] * ctrl[1, ci]
            W = par[P_WL]
        else:
            m = i - 1
            X = wts[0] * pc_X[j, m, 0] + wts[1] * pc_X[j, m, 1] + wts[2] * pc_X[j, m, 2] + wts[3] * pc_X[j, m, 3]
            Y = wts[0] * pc_Y[j, m, 0] + wts[1] * pc_Y[j, m, 1] + wts[2] * pc_Y[j, m, 2] + wts[3] * pc_Y[j, m, 3]
            W = wts[0] * pc_W[j, m, 0] + wts[1] * pc_W[j, m, 1] + wts[2] * pc_W[j, m, 2] + wts[3] * pc_W[j, m, 3]
            if X < 0.0:
                X = 0.0
            if Y < 0.0:
                Y = 0.0
            U = b * mirror_ra(gk, gp, gtab, W * wshift / scut)[0] * Y
            glost += X - U
            gdep += U
        P = U * f_up(mode, q, W, ds, dde, phi, focus) if U > 0.0 else 0.0
        ws = sD * W
        if P > 0.0:
            if i < nbst:
                rs, a_s = (sp[2], sp[3]) if bst[i] == 1 else (sp[4], sp[5])
            else:
                rs, a_s = mirror_ra(sk, sp, stab, ws * wshift)
            force_sum += (2.0 * rs + a_s) * P
            spill += U - P
            absr += a_s * P
            trans += (1.0 - rs - a_s) * P
            refl += rs * P
            psail += P
            nalive += 1
        else:
            rs = 0.0
            spill += U
        arr += U
        if want:
            Xo = Dk * rs * P
            Wn = D * W if dopp else W
            smp[0, slot, i] = Xo
            smp[1, slot, i] = Xo * f_down(mode, q, Wn, ds, dde, phi) if Xo > 0.0 else 0.0
            smp[2, slot, i] = Wn
            smp[3, slot, i] = P
            smp[4, slot, i] = ws
    if n_hist > 0 and pc_tl[j] == 1:
        # the newest history slot is a lumped tail: its members span [Wlo, Whi]; where a mirror or a
        # capture fraction tells its lowest or highest member from its mean, the members on the far
        # side are misplaced (at most the whole tail's power). X, W are the tail's (the loop's last).
        Wlo = wts[0] * pc_lo[j, 0] + wts[1] * pc_lo[j, 1] + wts[2] * pc_lo[j, 2] + wts[3] * pc_lo[j, 3]
        Whi = wts[0] * pc_hi[j, 0] + wts[1] * pc_hi[j, 1] + wts[2] * pc_hi[j, 2] + wts[3] * pc_hi[j, 3]
        if X > 0.0 and not (
                responses_alike(Wlo, W, sD, q, focus, scut, par, sk, sp, stab, gk, gp, gtab, rtol)
                and responses_alike(Whi, W, sD, q, focus, scut, par, sk, sp, stab, gk, gp, gtab, rtol)):
            straddle = X
        if want:
            smp[5, slot, n_hist] = D * Wlo if dopp else Wlo
            smp[6, slot, n_hist] = D * Whi if dopp else Whi
    elif want:
        smp[5, slot, n_hist] = smp[2, slot, n_hist]
        smp[6, slot, n_hist] = smp[2, slot, n_hist]
    force = D / C * force_sum
    dy[IQ] = C * beta * inv1mb
    dy[IB] = (1.0 - beta * beta) ** 1.5 * force / (par[P_M] * C) * inv1mb
    dy[I_ARR] = arr
    dy[I_SPILL] = spill
    dy[I_ABS] = absr * D * inv1mb
    dy[I_TRANS] = trans
    dy[I_REFL] = refl * Dkm1
    dy[I_GLOST] = glost
    dy[I_GDEP] = gdep
    aux[slot, 0] = force
    aux[slot, 1] = psail
    aux[slot, 2] = absr * Dkm1
    aux[slot, 3] = nalive
    aux[slot, 4] = straddle
    return ncomp


@numba.njit(**PIECE)
def responses_alike(w1, w2, sD, q, focus, scut, par, sk, sp, stab, gk, gp, gtab, tol):
    """True if light of lab frequencies ``w1`` and ``w2`` (rad/s, on its way to M_DE) is treated alike.

    Alike means within ``tol`` in everything the next round trip applies to a component's power:
    M_DE's reflectance (with the cut-off ``scut``), the capture fractions up and down, and the
    sail's reflectance and absorptance (sail-frame factor ``sD``, the present one). Components that
    are alike in all of these gain the same factors, so their sum and power-weighted mean frequency
    carry them (docs/solver.md, "Lumped tail").
    """
    mode = int(par[P_DIFF])
    ds = par[P_DS]
    dde = par[P_DDE]
    phi = par[P_PHI]
    if abs(mirror_ra_called(gk, gp, gtab, w1 / scut)[0] - mirror_ra_called(gk, gp, gtab, w2 / scut)[0]) > tol:
        return False
    if abs(f_up_called(mode, q, w1, ds, dde, phi, focus) - f_up_called(mode, q, w2, ds, dde, phi, focus)) > tol:
        return False
    r1, a1 = mirror_ra_called(sk, sp, stab, sD * w1)
    r2, a2 = mirror_ra_called(sk, sp, stab, sD * w2)
    if abs(r1 - r2) > tol or abs(a1 - a2) > tol:
        return False
    D = sD * sD
    return abs(f_down_called(mode, q, D * w1, ds, dde, phi) - f_down_called(mode, q, D * w2, ds, dde, phi)) <= tol


@numba.njit(cache=True, inline="always")
def in_band(w, p):
    """1 if ``w`` lies in the band [p[0], p[1]) of a band mirror."""
    return 1 if (p[0] <= w and (w < p[1] or p[1] == math.inf)) else 0


@numba.njit(cache=True, inline="always")
def rhs(v, q, beta, side, ci, par, ctrl, nctrl, mir, hist, npc, hint, dy, want, slot, samples, nbst):
    """:func:`evaluate` on the stepper's bundles (``mir``, ``hist``, ``samples``: see
    :mod:`mdep_env.physics.kernel.step`), inlined where it is called; returns the component count."""
    sk, sp, stab, gk, gp, gtab = mir
    pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, _pc_cum, _pc_E = hist
    smp, aux, _sst, _ncs, bst = samples
    return evaluate(v, q, beta, side, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab, pc_g, pc_t, pc_n, pc_X, pc_Y,
                    pc_W, pc_lo, pc_hi, pc_tl, npc, hint, dy, want, slot, smp, aux, bst, nbst)
