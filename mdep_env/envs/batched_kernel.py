"""The compiled step of the batched env: one call advances N independent MDEP episodes by one control interval.

Each episode (a *slot*) is :meth:`mdep_env.envs.mdep.MDEPEnv.step` transcribed: the controls of
the action, the stops before the telemetry sail times (with ``telemetry_delay``), the simulator's
advance to the interval's end (the kernel's own :func:`~mdep_env.physics.kernel.advance`, on the
slot's :class:`~mdep_env.physics.cavity.Simulator` buffers), the reward, the history row and the
observation, in the same floating-point operations in the same order, so that every slot is bit
for bit the single env (``tests/envs/test_batched.py`` steps both side by side). The slots are
spread over the cores by a few Python threads, each running :func:`step_slots` on its part
without the GIL. (``numba.prange`` measured worse: its OpenMP threading layer, the one found
beside torch, keeps its workers spinning after each parallel loop, and on 2 cores they took the
core from the policy's forward pass and the PPO update; ``docs/training.md``, "Speed".)

Why this is compiled code reaching into the physics kernel, rather than calls through the
Simulator facade: the facade is Python, and per-episode Python is what this module removes.
The facade still owns every buffer: when the kernel reports a full array, the slot's step stops at
a consistent node, returns the status, and :meth:`Simulator.handle_status` (Python, between
calls) grows it; the slot's step then resumes where it stopped (the ``I_PHASE`` and
``I_PENDING`` state below), so the kernel sees the same calls with the same arrays as in the
single env.

numba links the kernel's compiled code into :func:`step_slots` and caches the result keyed on this
file alone: a changed kernel (``mdep_env/physics/kernel/``) with this file unchanged would load the
old kernel from the cache. Whoever changes the kernel in place deletes the ``*.nbi``/``*.nbc`` files
of ``mdep_env/envs/__pycache__`` (an install or a checkout that rewrites this file invalidates them).

Buffers travel in four typed lists, ``slot * width + field``: 1-D float64 (:data:`F1`), 2-D
float64 (:data:`F2`), 3-D float64 (:data:`F3`) and 1-D int64 (:data:`I1`). Scalars of each slot
are rows of ``ep`` (float64, ``E_*``) and ``ei`` (int64, ``I_*``); results rows of ``out``
(``O_*``) and ``obs``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.typed import List

from mdep_env.envs.observation import assemble, bin_power
from mdep_env.physics import kernel as K

INLINED = ("_advance", "_stop_before_telemetry", "slot_step")
"""The functions on the way from :func:`step_slots` to the kernel's ``advance``, inlined (numba) into
their callers: numba links the code of every function a compiled function calls into it and optimises and
compiles the whole again, so each of them compiled on its own held the whole kernel once more (~3 s
each of the batched env's first compile). The others are called, from compiled code only
(``COMPILED_ONLY``: no Python entry)."""

# field order of the typed lists
F1 = ("par", "y", "st", "k1", "sp", "gp", "th_p", "pc_cum", "pc_E", "fr_g", "tel", "norm", "lo", "hi", "last_action")
F2 = ("ctrl", "stab", "gtab", "th_c", "pc_g", "pc_t", "pc_lo", "pc_hi", "aux", "rec", "hist", "scr", "sst", "s4")
F3 = ("pc_X", "pc_Y", "pc_W", "smp", "rec_c")
I1 = ("pc_n", "pc_tl", "fr_j", "hint", "ncs", "bst")
(PAR, Y, ST, K1, SP, GP, TH_P, PC_CUM, PC_E, FR_G, TEL, NORM, LO, HI, LAST_ACTION) = range(len(F1))
(CTRL, STAB, GTAB, TH_C, PC_G, PC_T, PC_LO, PC_HI, AUX, REC, HIST, SCR, SST, S4) = range(len(F2))
(PC_X, PC_Y, PC_W, SMP, REC_C) = range(len(F3))
(PC_N, PC_TL, FR_J, HINT, NCS, BST) = range(len(I1))

# per-slot float64 scalars (ep)
(E_T_F, E_DT, E_RSCALE, E_INV_T_LIM, E_T_FAIL, E_T_PEN, E_E_COST, E_F_PEN, E_P0, E_ACCEL0, E_BINS,
 E_P_LO, E_P_HI, E_C_LO, E_C_HI, E_DEFOCUS, E_CUT_DESIGN, E_BETA, E_T_NOW, E_TARGET,
 E_CTL_P, E_CTL_C, E_CTL_F) = range(23)
NE = 23
# per-slot int64 scalars (ei)
(I_K, I_N_STEPS, I_HEARD, I_TEL_NEXT, I_PHASE, I_PENDING, I_DELAY, I_THERMAL, I_IDX_P, I_IDX_C, I_IDX_F,
 I_NCTRL, I_SK, I_GK, I_LEVEL, I_NA, I_SPEC, I_RUN) = range(18)
NI = 18
# per-slot results of a step (out)
(O_REWARD, O_TERM, O_TRUNC, O_T, O_Q, O_B, O_G, O_P, O_ABS, O_F, O_TK, O_TPK, O_TPEAK, O_NALIVE, O_NCREATED,
 O_RV, O_RT, O_RE, O_RF, O_OVERHEATED, O_FAILED) = range(21)
NO = 21

# where a slot's step stands (I_PHASE)
PH_CONTROLS, PH_TELEMETRY, PH_ADVANCE = 0, 1, 2
ST_GROW_CTRL = 100
"""Status of a slot whose control table is full (the kernel's own statuses are below 100)."""

C = K.C


@numba.njit(cache=True, **K.COMPILED_ONLY)
def _set_controls(a, ep, ei, ctrl):
    """Append the action's controls at ground time ``t_now`` (Simulator.set_controls); False if the table is full."""
    nctrl = ei[I_NCTRL]
    last_g = ctrl[0, nctrl - 1]
    cur_p = ctrl[1, nctrl - 1]
    cur_c = ctrl[2, nctrl - 1] * ep[E_CUT_DESIGN]
    cur_f = ctrl[3, nctrl - 1]
    new_p, new_c, new_f = cur_p, cur_c, cur_f
    # MDEPEnv._controls_of (the action is valid: every control is in its allowed range)
    if ei[I_IDX_P] >= 0:
        new_p = ep[E_P_LO] + 0.5 * (a[ei[I_IDX_P]] + 1.0) * (ep[E_P_HI] - ep[E_P_LO])
        ep[E_CTL_P] = new_p
    if ei[I_IDX_C] >= 0:
        new_c = ep[E_C_LO] + 0.5 * (a[ei[I_IDX_C]] + 1.0) * (ep[E_C_HI] - ep[E_C_LO])
        ep[E_CTL_C] = new_c
    if ei[I_IDX_F] >= 0:
        new_f = 1.0 / (1.0 - ep[E_DEFOCUS] * a[ei[I_IDX_F]])
        ep[E_CTL_F] = new_f
    if new_p == cur_p and new_c == cur_c and new_f == cur_f:
        return True
    g = ep[E_T_NOW]
    if g == last_g:
        col = nctrl - 1
    else:
        if nctrl == ctrl.shape[1]:
            return False
        col = nctrl
        ei[I_NCTRL] = nctrl + 1
    ctrl[0, col] = g
    ctrl[1, col] = new_p
    ctrl[2, col] = new_c / ep[E_CUT_DESIGN]
    ctrl[3, col] = new_f
    return True


@numba.njit(cache=True, inline="always")  # (see INLINED)
def _advance(t_target, s, ei, f1, f2, f3, i1):
    """The kernel's advance of slot ``s`` to sail time ``t_target`` (s) on its buffers; the kernel's status."""
    b1 = s * len(F1)
    b2 = s * len(F2)
    b3 = s * len(F3)
    bi = s * len(I1)
    return K.advance(t_target, f1[b1 + PAR], f1[b1 + Y], f1[b1 + ST], f1[b1 + K1], f2[b2 + CTRL], ei[s, I_NCTRL],
                     ei[s, I_SK], f1[b1 + SP], f2[b2 + STAB], ei[s, I_GK], f1[b1 + GP], f2[b2 + GTAB],
                     f1[b1 + TH_P], f2[b2 + TH_C], f2[b2 + PC_G], f2[b2 + PC_T], i1[bi + PC_N], f3[b3 + PC_X],
                     f3[b3 + PC_Y], f3[b3 + PC_W], f2[b2 + PC_LO], f2[b2 + PC_HI], i1[bi + PC_TL], f1[b1 + PC_CUM],
                     f1[b1 + PC_E], f1[b1 + FR_G], i1[bi + FR_J], f3[b3 + SMP], f2[b2 + AUX], f2[b2 + REC],
                     f3[b3 + REC_C], ei[s, I_LEVEL], i1[bi + HINT], f2[b2 + SCR], f2[b2 + SST], i1[bi + NCS],
                     i1[bi + BST], f2[b2 + S4])


@numba.njit(cache=True, **K.COMPILED_ONLY)
def _emitted_J(ctrl, nctrl, p0, t):
    """Simulator.emitted_J: laser energy emitted up to ground time ``t`` (s), J, summed as numpy's ``np.sum``."""
    terms = np.empty(nctrl)
    for i in range(nctrl):
        end = ctrl[0, i + 1] if i + 1 < nctrl else math.inf
        span = min(end, t) - ctrl[0, i]
        if span < 0.0:
            span = 0.0
        terms[i] = ctrl[1, i] * p0 * span
    return _pairwise_sum(terms, nctrl)


@numba.njit(cache=True, **K.COMPILED_ONLY)
def _pairwise_block(x, lo, n):
    """numpy's pairwise summation of a block ``x[lo:lo + n]``, ``n <= 128`` (8 accumulators)."""
    if n < 8:
        s = 0.0
        for i in range(lo, lo + n):
            s += x[i]
        return s
    r0, r1, r2, r3 = x[lo], x[lo + 1], x[lo + 2], x[lo + 3]
    r4, r5, r6, r7 = x[lo + 4], x[lo + 5], x[lo + 6], x[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += x[lo + i]
        r1 += x[lo + i + 1]
        r2 += x[lo + i + 2]
        r3 += x[lo + i + 3]
        r4 += x[lo + i + 4]
        r5 += x[lo + i + 5]
        r6 += x[lo + i + 6]
        r7 += x[lo + i + 7]
        i += 8
    s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        s += x[lo + i]
        i += 1
    return s


@numba.njit(cache=True, **K.COMPILED_ONLY)
def _pairwise_sum(x, n):
    """``np.sum(x[:n])`` bit for bit: numpy's pairwise summation (halves above 128 entries, blocks below).

    The halves are walked with an explicit stack: a recursive function loaded from numba's cache crashed.
    """
    if n <= 128:
        return _pairwise_block(x, K.ZERO, n)  # (a literal 0 compiled it once more)
    lo_s = np.empty(64, np.int64)
    n_s = np.empty(64, np.int64)
    stage = np.empty(64, np.int64)
    left = np.empty(64)
    top = 0
    lo_s[0], n_s[0], stage[0] = 0, n, 0
    ret = 0.0
    while True:
        lo = lo_s[top]
        m = n_s[top]
        n2 = m // 2
        n2 -= n2 % 8
        if stage[top] == 0:  # the left half
            stage[top] = 2
            if n2 <= 128:
                left[top] = _pairwise_block(x, lo, n2)
            else:
                stage[top] = 1
                top += 1
                lo_s[top], n_s[top], stage[top] = lo, n2, 0
                continue
        elif stage[top] == 1:  # back from the left half
            left[top] = ret
            stage[top] = 2
        if stage[top] == 2:  # the right half
            if m - n2 <= 128:
                ret = left[top] + _pairwise_block(x, lo + n2, m - n2)
            else:
                stage[top] = 3
                top += 1
                lo_s[top], n_s[top], stage[top] = lo + n2, m - n2, 0
                continue
        else:  # back from the right half
            ret = left[top] + ret
        top -= 1
        if top < 0:
            return ret


@numba.njit(cache=True, **K.COMPILED_ONLY)
def _telemetry_row(s, t_now, ei, f1, f2, f3, bins_per_rad_s):
    """MDEPEnv._telemetry_row: the newest node whose light has reached the ground by ``t_now`` (s), into ``tel``."""
    b1 = s * len(F1)
    b2 = s * len(F2)
    st = f1[b1 + ST]
    tel = f1[b1 + TEL]
    rec = f2[b2 + REC]
    spectra = f3[s * len(F3) + REC_C]
    r0 = ei[s, I_HEARD]
    n_rec = int(st[K.S_NREC])
    inv_c = 1.0 / C
    lo, hi = r0, n_rec  # np.searchsorted(..., side="right") on the arrival times
    while lo < hi:
        mid = (lo + hi) // 2
        if rec[mid, 0] + rec[mid, 2] * inv_c <= t_now:
            lo = mid + 1
        else:
            hi = mid
    n_new = lo - r0
    spec = ei[s, I_SPEC]
    if n_new == 0:
        if r0 > 0:
            tel[5] = tel[4]
        return tel
    r = r0 + n_new - 1
    ei[s, I_HEARD] = r + 1
    beta = rec[r, 3]
    if ei[s, I_THERMAL] == 1:
        t_pk = rec[r0, 7]
        for j in range(r0 + 1, r + 1):  # as np.max: a NaN wins
            if t_pk != t_pk:
                break
            x = rec[j, 7]
            if x != x or x > t_pk:
                t_pk = x
    else:
        t_pk = math.nan
    tel[0] = rec[r, 0]
    tel[1] = rec[r, 2]
    tel[2] = beta
    tel[3] = 1.0 / math.sqrt(1.0 - beta * beta)
    tel[4] = rec[r, 7]
    tel[5] = t_pk
    tel[6] = rec[r, 5]
    tel[7] = rec[r, 8]
    nc = int(rec[r, 9])
    bin_power(spectra[r, :nc, 0], spectra[r, :nc, 1], bins_per_rad_s, tel[spec:])
    return tel


@numba.njit(cache=True, inline="always")  # (see INLINED)
def _stop_before_telemetry(s, t_end, ep, ei, f1, f2, f3, i1):
    """MDEPEnv._stop_before_telemetry, resumable: the pending stop is kept in ep/ei across a grow."""
    b1 = s * len(F1)
    st = f1[b1 + ST]
    y = f1[b1 + Y]
    n = ei[s, I_N_STEPS]
    m = ei[s, I_TEL_NEXT]
    while m <= n:
        if ei[s, I_PENDING] == 0:
            q = y[K.IQ]
            beta = y[K.IB]
            t_s = st[K.S_V] + q / C
            t_m = ep[s, E_T_F] if m == n else m * ep[s, E_DT]
            s_m = (t_m - q / C + beta * t_s) / (1.0 + beta)
            span = s_m - t_s
            if span > 0.0:
                accel = ep[s, E_ACCEL0] if t_s <= 0.0 else max(beta / t_s, 1e-300) * 4.0
                s_m -= min(accel * span * span, 0.5 * span)
            if s_m >= t_end:
                break
            if not s_m > t_s:
                m += 1
                ei[s, I_TEL_NEXT] = m
                continue
            ep[s, E_TARGET] = s_m
            ei[s, I_PENDING] = 1
        status = _advance(ep[s, E_TARGET], s, ei, f1, f2, f3, i1)
        if status != K.ST_DONE:
            return status
        ei[s, I_PENDING] = 0
        m += 1
        ei[s, I_TEL_NEXT] = m
    return K.ST_DONE


@numba.njit(cache=True, **K.COMPILED_ONLY)
def _finish(s, t_prev, last, ep, ei, f1, f2, f3, out, obs):
    """The rest of MDEPEnv.step after the advance: reward, book-keeping, history row, observation."""
    b1 = s * len(F1)
    b2 = s * len(F2)
    b3 = s * len(F3)
    par = f1[b1 + PAR]
    y = f1[b1 + Y]
    st = f1[b1 + ST]
    ctrl = f2[b2 + CTRL]
    q = y[K.IQ]
    beta = y[K.IB]
    t_s = st[K.S_V] + q / C
    stepped = st[K.S_NSTEP] > 0
    power = st[K.S_PSAIL] if stepped else par[K.P_P0] * ctrl[1, 0]
    nalive = int(st[K.S_NALIVE]) if stepped else 1
    thermal = ei[s, I_THERMAL] == 1
    if thermal:
        t_k = st[K.S_T_NODE]
        tpk = st[K.S_TPEAK_STEP]  # Simulator.pop_peak_temperature_K
        node = st[K.S_T_NODE]
        st[K.S_TPEAK_STEP] = node if math.isfinite(node) else -math.inf
        t_pk = tpk if math.isfinite(tpk) else node
        if not t_pk >= t_k:
            t_pk = t_k
    else:
        t_k = math.nan
        t_pk = math.nan
    r_v = ep[s, E_RSCALE] * (beta - ep[s, E_BETA])
    r_t = 0.0
    failed = False
    overheated = False
    if thermal:
        excess = t_pk * ep[s, E_INV_T_LIM] - 1.0
        if excess > 0.0:
            overheated = True
            r_t = -ep[s, E_T_PEN] * excess
        failed = t_pk > ep[s, E_T_FAIL]
    r_e = 0.0
    if ep[s, E_E_COST] > 0.0:
        nctrl = ei[s, I_NCTRL]
        e = _emitted_J(ctrl, nctrl, par[K.P_P0], t_s) - _emitted_J(ctrl, nctrl, par[K.P_P0], t_prev)
        r_e = -ep[s, E_E_COST] * e / (ep[s, E_P0] * ep[s, E_T_F])
    r_f = -ep[s, E_F_PEN] if failed else 0.0
    k = ei[s, I_K] + 1
    ei[s, I_K] = k
    ep[s, E_BETA] = beta
    ep[s, E_T_NOW] = t_s
    row = f2[b2 + HIST][k]
    gamma = 1.0 / math.sqrt(1.0 - beta * beta)
    row[0] = t_s
    row[1] = q
    row[2] = beta
    row[3] = gamma
    row[4] = t_k
    row[5] = t_pk
    row[6] = power
    row[7] = nalive
    spec = ei[s, I_SPEC]
    smp = f3[b3 + SMP]
    nc = int(st[K.S_NCOMP0])
    bin_power(smp[3, 0, :nc], smp[4, 0, :nc], ep[s, E_BINS], row[spec:])
    terminated = failed
    truncated = last and not terminated
    o = out[s]
    o[O_REWARD] = r_v + r_t + r_e + r_f
    o[O_TERM] = 1.0 if terminated else 0.0
    o[O_TRUNC] = 1.0 if truncated else 0.0
    o[O_T] = t_s
    o[O_Q] = q
    o[O_B] = beta
    o[O_G] = gamma
    o[O_P] = power
    o[O_ABS] = st[K.S_HEAT]
    o[O_F] = st[K.S_FORCE]
    o[O_TK] = t_k
    o[O_TPK] = t_pk
    tmax = st[K.S_TMAX]
    o[O_TPEAK] = tmax if math.isfinite(tmax) else t_k
    o[O_NALIVE] = nalive
    o[O_NCREATED] = max(int(st[K.S_NCREATED]), 1)
    o[O_RV] = r_v
    o[O_RT] = r_t
    o[O_RE] = r_e
    o[O_RF] = r_f
    o[O_OVERHEATED] = 1.0 if overheated else 0.0
    o[O_FAILED] = 1.0 if failed else 0.0
    if ei[s, I_DELAY] == 1:
        obs_row = _telemetry_row(s, t_s, ei, f1, f2, f3, ep[s, E_BINS])
    else:
        obs_row = row
    assemble(obs_row, spec, t_s, f1[b1 + NORM], f1[b1 + LAST_ACTION], f1[b1 + LO], f1[b1 + HI], obs[s])


@numba.njit(cache=True, inline="always")  # (see INLINED)
def slot_step(s, actions, ep, ei, f1, f2, f3, i1, out, obs):
    """Advance slot ``s`` by one control interval (MDEPEnv.step after the action's validation); a status.

    ``K.ST_DONE``: the step is complete (``out[s]``, ``obs[s]`` written). A grow status (the
    kernel's, or :data:`ST_GROW_CTRL`): enlarge that slot's array and call again; the step resumes.
    ``K.ST_FAIL`` / ``K.ST_STUCK``: the integration failed (the caller raises).
    """
    a = actions[s]
    if ei[s, I_PHASE] == PH_CONTROLS:
        if not _set_controls(a, ep[s], ei[s], f2[s * len(F2) + CTRL]):
            return ST_GROW_CTRL
        ei[s, I_PHASE] = PH_TELEMETRY
    k = ei[s, I_K] + 1
    last = k >= ei[s, I_N_STEPS]
    t_next = ep[s, E_T_F] if last else k * ep[s, E_DT]
    if ei[s, I_PHASE] == PH_TELEMETRY:
        if ei[s, I_DELAY] == 1:
            status = _stop_before_telemetry(s, t_next, ep, ei, f1, f2, f3, i1)
            if status != K.ST_DONE:
                return status
        ei[s, I_PHASE] = PH_ADVANCE
    status = _advance(t_next, s, ei, f1, f2, f3, i1)
    if status != K.ST_DONE:
        return status
    t_prev = ep[s, E_T_NOW]
    la = f1[s * len(F1) + LAST_ACTION]
    for j in range(la.shape[0]):
        la[j] = a[j]
    _finish(s, t_prev, last, ep, ei, f1, f2, f3, out, obs)
    ei[s, I_PHASE] = PH_CONTROLS
    return K.ST_DONE


@numba.njit(cache=True, nogil=True)
def step_slots(part, parts, actions, ep, ei, f1, f2, f3, i1, out, obs, status):
    """:func:`slot_step` of the slots ``part, part + parts, ...`` that have ``ei[s, I_RUN]`` set; statuses into ``status``.

    Without the GIL: ``parts`` threads step the interleaved parts at once (the step cost varies
    from slot to slot; interleaving spreads the expensive ones).
    """
    for s in range(part, ep.shape[0], parts):
        if ei[s, I_RUN] == 1:
            status[s] = slot_step(s, actions, ep, ei, f1, f2, f3, i1, out, obs)


@numba.njit(cache=True)
def new_lists(n, p1, p2, p3, pi):
    """The four typed lists of ``n`` slots, every entry the placeholder of its kind.

    Made and filled by cached compiled code: the typed list's own Python methods compile
    themselves in every new process (~10 s for the four kinds, measured inside a training's first
    resets); these functions load from the cache.
    """
    f1 = List()
    f2 = List()
    f3 = List()
    i1 = List()
    for _ in range(n * len(F1)):
        f1.append(p1)
    for _ in range(n * len(F2)):
        f2.append(p2)
    for _ in range(n * len(F3)):
        f3.append(p3)
    for _ in range(n * len(I1)):
        i1.append(pi)
    return f1, f2, f3, i1


@numba.njit(cache=True)
def point_slot(s, f1, f2, f3, i1, par, y, st, k1, sp, gp, th_p, pc_cum, pc_E, fr_g, tel, norm, lo, hi, last_action,
               ctrl, stab, gtab, th_c, pc_g, pc_t, pc_lo, pc_hi, aux, rec, hist, scr, sst, s4, pc_X, pc_Y, pc_W, smp,
               rec_c, pc_n, pc_tl, fr_j, hint, ncs, bst):
    """Point slot ``s``'s entries of the lists at these arrays (the order of F1, F2, F3, I1)."""
    b = s * len(F1)
    f1[b + PAR], f1[b + Y], f1[b + ST], f1[b + K1], f1[b + SP] = par, y, st, k1, sp
    f1[b + GP], f1[b + TH_P], f1[b + PC_CUM], f1[b + PC_E], f1[b + FR_G] = gp, th_p, pc_cum, pc_E, fr_g
    f1[b + TEL], f1[b + NORM], f1[b + LO], f1[b + HI], f1[b + LAST_ACTION] = tel, norm, lo, hi, last_action
    b = s * len(F2)
    f2[b + CTRL], f2[b + STAB], f2[b + GTAB], f2[b + TH_C], f2[b + PC_G], f2[b + PC_T] = ctrl, stab, gtab, th_c, pc_g, pc_t
    f2[b + PC_LO], f2[b + PC_HI], f2[b + AUX], f2[b + REC], f2[b + HIST] = pc_lo, pc_hi, aux, rec, hist
    f2[b + SCR], f2[b + SST], f2[b + S4] = scr, sst, s4
    b = s * len(F3)
    f3[b + PC_X], f3[b + PC_Y], f3[b + PC_W], f3[b + SMP], f3[b + REC_C] = pc_X, pc_Y, pc_W, smp, rec_c
    b = s * len(I1)
    i1[b + PC_N], i1[b + PC_TL], i1[b + FR_J] = pc_n, pc_tl, fr_j
    i1[b + HINT], i1[b + NCS], i1[b + BST] = hint, ncs, bst
