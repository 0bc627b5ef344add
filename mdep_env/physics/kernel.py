"""Compiled fast path of the cavity integrator (see :mod:`mdep_env.physics.cavity` for the method).

Everything here is numba ``njit`` code working on flat arrays owned by
:class:`mdep_env.physics.cavity.Simulator`. The independent variable is the
*ground time* ``v`` at which the light now arriving at the sail left x = 0
(``v = t - q(t)/c``). In that variable

* every control change (laser, cut-off, focus) acts at a fixed ``v``;
* light reflected by the sail at parameter ``v'`` meets M_DE at ground time
  ``u(v') = v' + 2 q(v') / c`` and is back at the sail when ``v = u(v')``: the
  exact delay needs no root finding, and every discontinuity ("front") of
  the component spectrum maps to the next one by ``v -> u(v)``;
* the spectrum of light leaving M_DE at ground time ``v`` depends only on the
  past, so it is read from a history of *pieces* (one per accepted step,
  four Lobatto samples each, cubic Lagrange interpolation in ground time).

The state is integrated with the Dormand-Prince 5(4) pair, with steps stopping
on every front, control change, cut-off crossing and sail band-edge crossing.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from mdep_env.core.constants import C_M_S as C
from mdep_env.physics.diffraction import f_down, f_up
from mdep_env.physics.mirrors import KIND_BAND, mirror_ra
from mdep_env.physics.thermal import temperature_from_table

# State vector y ----------------------------------------------------------
IQ = 0  # sail distance q, m
IB = 1  # beta
I_ARR = 2  # energy arriving at the sail plane (before spill), J
I_SPILL = 3  # energy that missed the sail (F_up < 1), J
I_ABS = 4  # energy absorbed by the sail, J
I_TRANS = 5  # energy transmitted through the sail, J
I_REFL = 6  # energy reflected by the sail, J
I_GLOST = 7  # energy lost at the ground (missed M_DE or not reflected), processed up to v, J
I_GDEP = 8  # energy re-emitted by M_DE, processed up to v, J
NY = 9

# Parameters -------------------------------------------------------------
P_M = 0  # total mass, kg
P_WL = 1  # laser angular frequency, rad/s
P_K = 2  # power exponent k
P_DELAY = 3  # 0 exact, 1 approximate
P_DIFF = 4  # diffraction mode
P_DS = 5  # sail diameter, m
P_DDE = 6  # array diameter, m
P_PHI = 7
P_B = 8  # fill factor
P_RTOL = 9
P_PTOL = 10  # absolute drop tolerance, W
P_HMAX = 11  # max step, s
P_DOPP = 12  # 1: Doppler shift in the recursion
P_P0 = 13  # maximum laser power, W
P_THERM = 14  # 1: thermal table present
P_MERGE = 15  # components beyond this many may be lumped into one tail (0: never)
P_TF = 16  # the launch's final sail time, s (the lumping's look-ahead)
NPAR = 17

# Integrator scalars -------------------------------------------------------
S_V = 0  # current ground time v, s
S_H = 1  # proposed step, s
S_DROP = 2  # dropped energy, J
S_TMAX = 3  # peak temperature, K
S_NCREATED = 4  # components that ever carried power
S_NSTEP = 5
S_NREJ = 6
S_NEVAL = 7
S_FSAL = 8  # 1 if k1 holds the right-side derivative at v
S_FRHEAD = 9  # index of the next pending front
S_NFR = 10  # number of fronts stored
S_NPC = 11  # number of pieces stored
S_HINT = 12  # piece search hint
S_NREC = 13  # records stored
S_T_NODE = 14  # temperature at the current node, K
S_HEAT = 15  # absorbed (sail-frame) power at the node, W
S_PSAIL = 16  # beam power at the sail at the node, W
S_NALIVE = 17  # live components at the node
S_FORCE = 18  # force at the node, N
S_NCOMP0 = 19  # components at the sail at the step start (right limit)
S_TPEAK_STEP = 20  # peak temperature since the last reset_peak, K
S_REJ_Q = 21  # rejections decided by the Runge-Kutta estimate of q
S_REJ_B = 22  # ... of beta (or beta >= 1)
S_REJ_E = 23  # ... of the ground-energy quadrature
S_REJ_H = 24  # rejections by the history-interpolant check
S_ERRPREV = 25  # error norm of the previous accepted step
S_REJFLAG = 26  # 1 if the step now being taken followed a rejection
S_MERR = 27  # bound on the energy a lumped tail misplaced at a mirror edge, J
S_NMERGE = 28  # components absorbed into a lumped tail
S_LUMPN = 29  # slots the pieces keep after lumping until the next front (0: decide at the next piece; -1: none)
S_NZERO = 30  # zero-length steps taken in a row at the present node
NS = 31
ZERO_STEPS_MAX = 1000  # more zero-length steps than this at one node: the events never clear, fail

# Per-sample channels of smp (see evaluate) and of aux
NSMP = 7
NAUX = 5

ST_DONE = 0
ST_GROW_PIECES = 1
ST_GROW_COMPS = 2
ST_GROW_FRONTS = 3
ST_GROW_REC = 4
ST_FAIL = 5
ST_STUCK = 6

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
LUMP_PAYS = 4.0  # lump only components whose power outlives merge_after round trips this many times over
SNAP_MIN = 0.7  # end a step on a history piece boundary if that keeps >= 70 % of it (smaller: the grid never coarsens)

EPS_SIDE = 1e-11  # one-sided limits: a relative frequency offset beyond the dense-output error
# stops closer than this (relative to the ground time) coincide: a step of a few ulps would store a
# history piece whose sample times round onto each other (a division by zero when read)
H_TINY = 1e-13

# Dormand-Prince 5(4)
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = -71 / 57600, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40
C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
D1, D3, D4 = -12715105075 / 11282082432, 87487479700 / 32700410799, -10690763975 / 1880347072
D5, D6, D7 = 701980252875 / 199316789632, -1453857185 / 822651844, 69997945 / 29380423

# Lobatto 4-point nodes on [0, 1]
L1 = 0.5 - 0.5 / math.sqrt(5.0)
L2 = 0.5 + 0.5 / math.sqrt(5.0)

# Gauss-Legendre 5-point on [0, 1]
GL_X = np.array([0.04691007703066800, 0.23076534494715845, 0.5, 0.76923465505284155, 0.95308992296933200])
GL_W = np.array([0.11846344252809454, 0.23931433524968324, 0.28444444444444444, 0.23931433524968324,
                 0.11846344252809454])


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


@numba.njit(cache=True)
def kink_quadrature_error(a):
    """Error of the Dormand-Prince 5th-order quadrature over a unit step of max(0, x - a).

    The integrand's slope jumps by 1 at the fraction ``a`` of the step. Multiplied by the slope
    jump (W/s) and h^2 it is the energy error (J) of a step that straddles such a kink; the embedded
    4th-order estimate sees 1-15 % of it (median 5 %), so a kink must be found, not estimated.
    """
    e = 0.5 * (1.0 - a) ** 2
    e -= B3 * max(0.0, C3 - a) + B4 * max(0.0, C4 - a) + B5 * max(0.0, C5 - a) + B6 * (1.0 - a)
    return abs(e)


@numba.njit(cache=True)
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


@numba.njit(cache=True)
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


@numba.njit(cache=True, _nrt=False)  # allocates nothing: no reference counting of its ~30 array arguments
def evaluate(v, q, beta, side, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
             pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, npc, hint, dy, want, slot, smp, aux, bst, nbst):
    """Right-hand side d/dv of the state at ground time ``v`` with the sail at (q, beta).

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


@numba.njit(cache=True)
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
    if abs(mirror_ra(gk, gp, gtab, w1 / scut)[0] - mirror_ra(gk, gp, gtab, w2 / scut)[0]) > tol:
        return False
    if abs(f_up(mode, q, w1, ds, dde, phi, focus) - f_up(mode, q, w2, ds, dde, phi, focus)) > tol:
        return False
    r1, a1 = mirror_ra(sk, sp, stab, sD * w1)
    r2, a2 = mirror_ra(sk, sp, stab, sD * w2)
    if abs(r1 - r2) > tol or abs(a1 - a2) > tol:
        return False
    D = sD * sD
    return abs(f_down(mode, q, D * w1, ds, dde, phi) - f_down(mode, q, D * w2, ds, dde, phi)) <= tol


@numba.njit(cache=True, inline="always")
def piece_value(wts, pc, j, m):
    """Component ``m`` of piece ``j`` of a history channel ``pc`` at the point of the Lagrange weights ``wts``."""
    return wts[0] * pc[j, m, 0] + wts[1] * pc[j, m, 1] + wts[2] * pc[j, m, 2] + wts[3] * pc[j, m, 3]


@numba.njit(cache=True)
def lookup_W(g, side, m, pc_g, pc_n, pc_W, npc, hint):
    """Lab frequency of ground-arrival component ``m`` at ground time ``g`` (-1 if absent)."""
    j = find_piece(g, side, pc_g, npc, hint[0])
    if j < 0 or m >= pc_n[j]:
        return -1.0
    return piece_value(lagrange4(pc_g[j, 0], pc_g[j, 1], pc_g[j, 2], pc_g[j, 3], g), pc_W, j, m)


@numba.njit(cache=True, _nrt=False)  # allocates nothing: no reference counting of its ~30 array arguments
def kink_stop(v, h, y, n0, rtol, par, ctrl, ci, sk, sp, stab, gk, gp, gtab, pc_g, pc_n, pc_X, pc_Y, pc_W,
              npc, hint, smp, bst, nbst):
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
    j = find_piece(v, 1, pc_g, npc, hint[0])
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
                rg = b * mirror_ra(gk, gp, gtab, W / scut)[0]
                i = m + 1
                if i < nbst:
                    rs = sp[2] if bst[i] == 1 else sp[4]
                else:
                    rs = mirror_ra(sk, sp, stab, sD * W)[0]
                fup = f_up(mode, y[IQ], W, par[P_DS], par[P_DDE], par[P_PHI], focus)
                jump += abs(dY) * rg * (1.0 - rs * fup) + abs(dX - rg * dY)
            if jump * h * h * kink_quadrature_error((gb - v) / h) > tol:
                return gb - v
        j += 1
    return h


@numba.njit(cache=True, inline="always")
def in_band(w, p):
    """1 if ``w`` lies in the band [p[0], p[1]) of a band mirror."""
    return 1 if (p[0] <= w and (w < p[1] or p[1] == math.inf)) else 0


@numba.njit(cache=True)
def dense(y0, y1, k1, k3, k4, k5, k6, k7, h, th, out, n):
    """Dormand-Prince 4th-order continuous extension of the first ``n`` state entries at fraction ``th``.

    Hairer, Norsett, Wanner, Solving ODEs I, section II.6 (``contd5``). A cubic Hermite through the
    step's ends is one order lower: its error, not the Runge-Kutta one, then sets the history samples
    and the band-edge crossings.
    """
    th1 = 1.0 - th
    for i in range(n):
        r2 = y1[i] - y0[i]
        r3 = h * k1[i] - r2
        r4 = r2 - h * k7[i] - r3
        r5 = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])
        out[i] = y0[i] + th * (r2 + th1 * (r3 + th * (r4 + th1 * r5)))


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


@numba.njit(cache=True)
def tail_index(pc_n, pc_tl, npc):
    """The component index at the sail of the lumped tail in the newest piece (a large number if none)."""
    if npc > 0 and pc_tl[npc - 1] == 1:
        return pc_n[npc - 1]
    return 1 << 40


@numba.njit(cache=True)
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


@numba.njit(cache=True)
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


@numba.njit(cache=True, nogil=True)
def advance(t_target, par, y, st, k1, ctrl, nctrl, sk, sp, stab, gk, gp, gtab, th_p, th_c,
            pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, pc_cum, pc_E, fr_g, fr_j,
            smp, aux, rec, rec_c, rec_level):
    """Integrate until the sail time ``v + q/c`` equals ``t_target`` (s), stepping onto every front.

    Returns a status code: ``ST_DONE``, or ``ST_GROW_*`` when an array is full
    (the caller enlarges it and calls again: the state is consistent at a node),
    or ``ST_FAIL`` (step size underflow or beta -> 1).
    """
    # the scratch is allocated here, so that the stepping loop allocates nothing and runs
    # without numba's reference counting (:func:`_advance_steps`)
    hint = np.zeros(1, dtype=np.int64)
    hint[0] = int(st[S_HINT])
    scr = np.empty((9, NY))  # ynew, ytmp, k2..k7, kd
    sst = np.empty((4, 3))  # v, q, beta at the four samples
    ncs = np.zeros(4, dtype=np.int64)
    bst = np.zeros(pc_X.shape[1], dtype=np.int64)  # sail band status of each component over the step
    s4 = np.zeros((3, 4))  # gq, sx, vals: the history check and the piece build
    return _advance_steps(t_target, par, y, st, k1, ctrl, nctrl, sk, sp, stab, gk, gp, gtab, th_p, th_c,
                          pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, pc_cum, pc_E, fr_g, fr_j,
                          smp, aux, rec, rec_c, rec_level, hint, scr[0], scr[1], scr[2], scr[3], scr[4], scr[5],
                          scr[6], scr[7], scr[8], sst, ncs, bst, s4[0], s4[1], s4[2])


@numba.njit(cache=True, nogil=True, _nrt=False)
def _advance_steps(t_target, par, y, st, k1, ctrl, nctrl, sk, sp, stab, gk, gp, gtab, th_p, th_c,
                   pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, pc_cum, pc_E, fr_g, fr_j,
                   smp, aux, rec, rec_c, rec_level, hint, ynew, ytmp, k2, k3, k4, k5, k6, k7, kd, sst, ncs, bst,
                   gq, sx, vals):
    """The stepping loop of :func:`advance`, on scratch arrays it is given (it allocates nothing)."""
    # typed (not literal) copies of evaluate's constant arguments: numba compiles a callee once per
    # literal value it is called with, and the literal sides, slots and flags made six copies of
    # evaluate, most of a cold first run's compile time (benchmarks/bench_first_run.py --profile)
    RIGHT, INSIDE, LEFT = np.int64(1), np.int64(0), np.int64(-1)
    YES, NO = np.bool_(True), np.bool_(False)
    S0, S1, S3, S4, NONE = np.int64(0), np.int64(1), np.int64(3), np.int64(4), np.int64(0)
    ncap = pc_X.shape[1]
    pcap = pc_g.shape[0]
    fcap = fr_g.shape[0]
    rcap = rec.shape[0]
    rtol = par[P_RTOL]
    ptol = par[P_PTOL]
    mcap = int(par[P_MERGE])
    sail_band = sk == KIND_BAND
    ground_band = gk == KIND_BAND and par[P_DELAY] < 0.5
    while True:
        v = st[S_V]
        t_now = v + y[IQ] / C
        if t_now >= t_target - 1e-13 * max(1.0, abs(t_target)):
            st[S_HINT] = hint[0]
            return ST_DONE
        npc = int(st[S_NPC])
        if npc + 1 > pcap:
            st[S_HINT] = hint[0]
            return ST_GROW_PIECES
        if int(st[S_NFR]) + 4 > fcap:
            head = int(st[S_FRHEAD])
            nf = int(st[S_NFR])
            if head > 0:
                for m in range(head, nf):
                    fr_g[m - head] = fr_g[m]
                    fr_j[m - head] = fr_j[m]
                st[S_NFR] = nf - head
                st[S_FRHEAD] = 0
            if int(st[S_NFR]) + 4 > fcap:
                return ST_GROW_FRONTS
        if rec_level > 0 and int(st[S_NREC]) + 1 > rcap:
            return ST_GROW_REC
        ci = control_index(v, 1, ctrl[0], nctrl)
        if st[S_FSAL] < 0.5:
            ncs[0] = evaluate(v, y[IQ], y[IB], RIGHT, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
                              pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl,
                              npc, hint, k1, YES, S0, smp, aux, bst, NONE)
            st[S_NEVAL] += 1
            st[S_FSAL] = 1.0
        else:
            ncs[0] = int(st[S_NCOMP0])
        n0 = ncs[0]
        if n0 + 2 > ncap:
            st[S_FSAL] = 0.0
            return ST_GROW_COMPS
        nbst = 0
        if sail_band:
            # the statuses at the step's start (right limits), frozen for the whole step
            for i in range(n0):
                bst[i] = in_band(smp[4, 0, i] * (1.0 - EPS_SIDE), sp)
            nbst = n0

        # ---- step limits: history, fronts, controls ----
        h = min(st[S_H], par[P_HMAX])
        snapped = False  # the step ends on a kink of the history (a piece boundary)
        stop = 0  # 0 none, 1 front list, 2 control change, 3 ground edge, 4 sail edge
        stop_g = 0.0
        if npc > 0:
            h = min(h, pc_g[npc - 1, 3] - v)
            if par[P_DELAY] < 0.5:
                # the history is a cubic per piece, only continuous across piece boundaries: a step
                # that ends on one sees a smooth integrand instead of a kink at a random place
                jb = find_piece(v + h, -1, pc_g, npc, hint[0])
                if jb >= 0:
                    gb = pc_g[jb, 0]
                    if v + SNAP_MIN * h < gb < v + h:
                        h = gb - v
                hk = kink_stop(v, h, y, n0, rtol, par, ctrl, ci, sk, sp, stab, gk, gp, gtab, pc_g, pc_n, pc_X,
                               pc_Y, pc_W, npc, hint, smp, bst, nbst)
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
            g1 = v + h
            scut = max(ctrl[2, ci], 1e-300)
            # the pieces and weights at the two ends are the same for every component (lookup_W, hoisted)
            j0 = find_piece(v, 1, pc_g, npc, hint[0])
            j1 = find_piece(g1, -1, pc_g, npc, hint[0])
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
                        wm = lookup_W(mid, 0, m, pc_g, pc_n, pc_W, npc, hint)
                        if in_band(wm / scut, gp) == s0:
                            lo = mid
                        else:
                            hi = mid
                    if hi - v <= h:
                        h = hi - v
                        stop = 3
                        stop_g = hi
                        edge_j = m + 1
        if h <= H_TINY * max(1.0, abs(v)) and stop > 0 and h > -1e-9:
            h = 0.0
        elif h <= 0.0:
            return ST_FAIL
        # the sail-time target
        final = False
        dvdt = 1.0 - y[IB]
        t_pred = t_now + h / dvdt + 0.5 * h * h * k1[IB] / (dvdt * dvdt)
        if t_pred >= t_target:
            a2 = 0.5 * k1[IB] / (dvdt * dvdt)
            a1 = 1.0 / dvdt
            rem = t_target - t_now
            hh = rem / a1
            for _ in range(3):
                hh = hh - (a1 * hh + a2 * hh * hh - rem) / (a1 + 2 * a2 * hh)
            if hh < h:
                h = hh
                stop = 0
                final = True
        n_retry = 0
        while True:
            if h <= 0.0 or (stop > 0 and h <= H_TINY * max(1.0, abs(v))):
                # a zero-length stop (coincident events): no integration needed
                h = 0.0
                for i in range(NY):
                    ynew[i] = y[i]
                    k7[i] = k1[i]
                for c in range(NSMP):
                    for i in range(n0):
                        smp[c, 3, i] = smp[c, 0, i]
                for c in range(NAUX):
                    aux[3, c] = aux[0, c]
                ncs[3] = n0
                err = 0.0
                break
            # ---- Dormand-Prince stages ----
            # a step that ends on a stop ends exactly there (v + h may differ by an ulp)
            vend = stop_g if stop > 0 else v + h
            for i in range(NY):
                ytmp[i] = y[i] + h * A21 * k1[i]
            evaluate(v + C2 * h, ytmp[IQ], ytmp[IB], INSIDE, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
                     pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, npc, hint, k2, NO, S1, smp, aux, bst, nbst)
            for i in range(NY):
                ytmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
            evaluate(v + C3 * h, ytmp[IQ], ytmp[IB], INSIDE, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
                     pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, npc, hint, k3, NO, S1, smp, aux, bst, nbst)
            for i in range(NY):
                ytmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
            evaluate(v + C4 * h, ytmp[IQ], ytmp[IB], INSIDE, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
                     pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, npc, hint, k4, NO, S1, smp, aux, bst, nbst)
            for i in range(NY):
                ytmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
            evaluate(v + C5 * h, ytmp[IQ], ytmp[IB], INSIDE, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
                     pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, npc, hint, k5, NO, S1, smp, aux, bst, nbst)
            for i in range(NY):
                ytmp[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
            evaluate(vend, ytmp[IQ], ytmp[IB], LEFT, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
                     pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, npc, hint, k6, NO, S1, smp, aux, bst, nbst)
            for i in range(NY):
                ynew[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
            ncs[3] = evaluate(vend, ynew[IQ], ynew[IB], LEFT, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
                              pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl,
                              npc, hint, k7, YES, S3, smp, aux, bst, nbst)
            st[S_NEVAL] += 6
            if ynew[IB] >= 1.0 or not math.isfinite(ynew[IB]):
                err = 1e10
                cause = S_REJ_B
            else:
                eq = h * (E1 * k1[IQ] + E3 * k3[IQ] + E4 * k4[IQ] + E5 * k5[IQ] + E6 * k6[IQ] + E7 * k7[IQ])
                eb = h * (E1 * k1[IB] + E3 * k3[IB] + E4 * k4[IB] + E5 * k5[IB] + E6 * k6[IB] + E7 * k7[IB])
                sq = rtol * max(abs(y[IQ]), abs(ynew[IQ]))
                sb = rtol * max(abs(y[IB]), abs(ynew[IB])) + 1e-300
                err = max(abs(eq) / sq, abs(eb) / sb)
                cause = S_REJ_Q if abs(eq) / sq >= abs(eb) / sb else S_REJ_B
                # the light the ground processes is read from the stored pieces, which can be
                # much shorter than this step: control the quadrature of those energies too
                se = rtol * max(ynew[I_ARR], 1e-300)
                for ii in (I_GLOST, I_GDEP):
                    ee = h * (E1 * k1[ii] + E3 * k3[ii] + E4 * k4[ii] + E5 * k5[ii] + E6 * k6[ii] + E7 * k7[ii])
                    if abs(ee) / se > err:
                        err = abs(ee) / se
                        cause = S_REJ_E
            if err > 1.0:
                st[S_NREJ] += 1
                st[cause] += 1
                st[S_REJFLAG] = 1.0
                h = h * max(SHRINK_MIN, SAFETY * err ** -REJ_EXP)
                stop = 0
                edge_j = -1
                snapped = False
                if final:
                    final = False
                if h < 1e-14 * max(1.0, abs(v)):
                    return ST_FAIL
                continue
            if final and n_retry < 6:
                r = (v + h) + ynew[IQ] / C - t_target
                if abs(r) > 1e-14 * max(1.0, abs(t_target)):
                    h = h - r * (1.0 - ynew[IB])
                    n_retry += 1
                    continue
            if sail_band:
                # a component's sail-frame frequency crossed a band edge inside the step (its left
                # limit at the end is past the edge), or within the one-sided offset of the end
                # (its right limit there is): the step was integrated with the start's statuses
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
                if cross >= 0 and h > 1e-12 * max(1.0, abs(v)):
                    s0 = bst[cross]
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
                            wl = lookup_W(gmid, 0, cross - 1, pc_g, pc_n, pc_W, npc, hint)
                        dmid = (1.0 - kd[IB]) / (1.0 + kd[IB])
                        if in_band(math.sqrt(dmid) * wl, sp) == s0:
                            lo = mid
                        else:
                            hi = mid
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
            break

        # ---- accept the step ----
        v_end = stop_g if (stop > 0) else v + h
        err_h = 0.0
        if h > 0.0:
            # interior Lobatto samples from the dense output
            for s, th_ in ((1, L1), (2, L2)):
                dense(y, ynew, k1, k3, k4, k5, k6, k7, h, th_, kd, 2)
                ncs[s] = evaluate(v + th_ * h, kd[IQ], kd[IB], INSIDE, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp,
                                  gtab, pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl,
                                  npc, hint, k2, YES, s, smp, aux, bst, nbst)
                sst[s, 0] = v + th_ * h
                sst[s, 1] = kd[IQ]
                sst[s, 2] = kd[IB]
            # the stored history is a cubic through these samples: check it at the midpoint, since
            # its error feeds the next round trip and the Runge-Kutta estimate cannot see it
            dense(y, ynew, k1, k3, k4, k5, k6, k7, h, 0.5, kd, 2)
            nm = evaluate(v + 0.5 * h, kd[IQ], kd[IB], INSIDE, ci, par, ctrl, nctrl, sk, sp, stab, gk, gp,
                          gtab, pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl,
                          npc, hint, k2, YES, S4, smp, aux, bst, nbst)
            st[S_NEVAL] += 3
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
            if smax > 0.0 and ynew[IB] > 0.0:
                err_h = abs(xm - xc) / smax * h * abs(k1[IB]) / (rtol * ynew[IB])
            if err_h > 1.0 and h > 1e-9 * max(1.0, abs(v)):
                st[S_NREJ] += 1
                st[S_REJ_H] += 1
                st[S_REJFLAG] = 1.0
                st[S_H] = h * max(SHRINK_MIN, SAFETY * err_h ** -REJ_EXP)
                continue
        else:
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
        sst[0, 0] = v
        sst[0, 1] = y[IQ]
        sst[0, 2] = y[IB]
        sst[3, 0] = v_end
        sst[3, 1] = ynew[IQ]
        sst[3, 2] = ynew[IB]
        # ---- build the history piece for light reflected during this step ----
        nn = max(max(ncs[0], ncs[1]), max(ncs[2], ncs[3]))
        for s in range(4):
            for i in range(ncs[s], nn):
                for c in range(NSMP):
                    smp[c, s, i] = 0.0
        keep = 0
        for i in range(nn):
            for s in range(4):
                if smp[0, s, i] > ptol:
                    keep = i + 1
                    break
        for s in range(4):
            pc_g[npc, s] = sst[s, 0] + 2.0 * sst[s, 1] / C
            pc_t[npc, s] = sst[s, 0] + sst[s, 1] / C
        pc_n[npc] = keep
        e_keep = 0.0
        e_drop = 0.0
        if h > 0.0:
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
            target = int(st[S_LUMPN])
            if mcap > 0 and keep > mcap and target >= 0:
                pc_n[npc] = lump_tail(npc, keep, mcap, target, sst, ctrl[2, ci], ctrl[3, ci], par, sk, sp, stab,
                                      gk, gp, gtab, pc_X, pc_Y, pc_W, pc_lo, pc_hi, st)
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
                insert_front(pc_g[npc, 0], max(min(pc_n[npc], pc_n[npc - 1]) - 1, 0), fr_g, fr_j, st)
        else:
            pc_n[npc] = 0
            pc_tl[npc] = 0
        pc_cum[npc] = (pc_cum[npc - 1] + pc_E[npc - 1]) if npc > 0 else 0.0
        pc_E[npc] = e_keep
        st[S_DROP] += e_drop
        if h > 0.0:
            st[S_NPC] = npc + 1
        if h > 0.0:
            st[S_MERR] += 0.5 * h * (aux[0, 4] + aux[3, 4])
        # ---- thermal at the samples ----
        if par[P_THERM] > 0.5:
            for s in range(4):
                tk = temperature_from_table(aux[s, 2], th_p, th_c)
                if tk > st[S_TMAX]:
                    st[S_TMAX] = tk
                if tk > st[S_TPEAK_STEP]:
                    st[S_TPEAK_STEP] = tk
            st[S_T_NODE] = temperature_from_table(aux[3, 2], th_p, th_c)
        # ---- advance ----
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
        err = max(err, err_h)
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
        # ---- discontinuity at the new node? ----
        st[S_NZERO] = st[S_NZERO] + 1.0 if h == 0.0 else 0.0
        if st[S_NZERO] > ZERO_STEPS_MAX:
            return ST_STUCK
        disc = stop > 0
        if disc:
            st[S_LUMPN] = 0.0
            ci2 = control_index(v_end, 1, ctrl[0], nctrl)
            nl = ncs[3]
            for c in range(NSMP):
                for i in range(nl):
                    smp[c, 2, i] = smp[c, 3, i]  # keep the left limits for the alive check
            npc2 = int(st[S_NPC])
            nr = evaluate(v_end, y[IQ], y[IB], RIGHT, ci2, par, ctrl, nctrl, sk, sp, stab, gk, gp, gtab,
                          pc_g, pc_t, pc_n, pc_X, pc_Y, pc_W, pc_lo, pc_hi, pc_tl, npc2, hint, k1, YES, S0, smp, aux,
                          bst, NONE)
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
        else:
            nr = ncs[3]
            for c in range(NSMP):
                for i in range(nr):
                    smp[c, 0, i] = smp[c, 3, i]
            for c in range(NAUX):
                aux[0, c] = aux[3, c]
            st[S_NCOMP0] = nr
        st[S_FSAL] = 1.0
        # ---- record ----
        if rec_level > 0:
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
            ci = control_index(x, 0, ctrl[0], nctrl)
            sc = max(ctrl[2, ci], 1e-300)
            acc = 0.0
            for i in range(n):
                Y = wts[0] * pc_Y[jj, i, 0] + wts[1] * pc_Y[jj, i, 1] + wts[2] * pc_Y[jj, i, 2] + wts[3] * pc_Y[jj, i, 3]
                W = wts[0] * pc_W[jj, i, 0] + wts[1] * pc_W[jj, i, 1] + wts[2] * pc_W[jj, i, 2] + wts[3] * pc_W[jj, i, 3]
                if Y > 0.0:
                    acc += b * mirror_ra(gk, gp, gtab, W / sc)[0] * Y
            dep += GL_W[m] * acc * (hi - lo)
    return cum_a, arr, dep, total
