"""MDEPEnv's observation vector and spectrum bins, each assembled in one compiled call.

The layout is the env's (its docstring's observation table): 9 head entries, ``spectrum_bins``
bins of the beam power, the last action. Done with numpy the assembly took ~10 array calls a
step (each ~1-3 us of call overhead on ~20 numbers), as much as a fifth of the whole env step;
one compiled call does the same arithmetic in the same order, so the observations are bit for
bit those of the numpy version (``tests/envs/test_observation_assembly.py`` keeps that version
as the reference and compares).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from mdep_env.core.constants import C_M_S

# the layout (plain data, its one home); numba reads the indices as compile-time integers
from mdep_env.envs.layout import (
    N_HEAD,
    OBS_ALIVE,
    OBS_BETA,
    OBS_DISTANCE,
    OBS_ELAPSED,
    OBS_GAMMA,
    OBS_LIGHT_TIME,
    OBS_POWER,
    OBS_T,
    OBS_T_PEAK_STEP,
)

INV_LN16 = 1.0 / math.log(16.0)

# the order of ``norm`` (see ``normalisers``)
_Q0, _LQ, _BETA_REF, _G_REF, _T_F, _LT_REF, _INV_T, _P_MAX = range(8)


def normalisers(q0_m: float, lq: float, beta_ref: float, g_ref: float, t_final_s: float, lt_ref_per_s: float,
                inv_t_limit_per_K: float, p_max_W: float) -> np.ndarray:
    """The scale factors of the observation head, as the array :func:`assemble` reads."""
    return np.array([q0_m, lq, beta_ref, g_ref, t_final_s, lt_ref_per_s, inv_t_limit_per_K, p_max_W], np.float64)


@numba.njit(cache=True)
def bin_power(power_W, omega_sail_rad_s, bins_per_rad_s, out):
    """Sum ``power_W`` (W) into ``out`` by sail-frame frequency: bin ``int(omega * bins_per_rad_s)``.

    Bins past either end take the first or last bin (as ``np.bincount`` after clamping the index).
    """
    nb = out.shape[0]
    for b in range(nb):
        out[b] = 0.0
    for i in range(power_W.shape[0]):
        k = int(omega_sail_rad_s[i] * bins_per_rad_s)
        if k > nb - 1:
            k = nb - 1
        if k < 0:
            k = 0
        out[k] += power_W[i]


@numba.njit(cache=True, inline="always")
def _put(out, i, x, lo, hi):
    """``out[i]`` = ``x`` clamped to [lo[i], hi[i]] in float64, then cast (as np.maximum then np.minimum:
    a NaN stays NaN)."""
    if x < lo[i]:
        x = lo[i]
    if x > hi[i]:
        x = hi[i]
    out[i] = x


@numba.njit(cache=True)
def assemble(row, n_spec_start, t_now_s, norm, last_action, lo, hi, out):
    """Write into ``out`` (float32) the observation of a history row (the env's row layout) at ground time ``t_now_s``.

    (``out`` comes from the caller: an array allocated here and returned to Python cost ~3 us more
    than the call itself, in boxing.)

    ``row[:8]`` = lab time s, q m, beta, gamma, temperature K, step peak temperature K, beam power W,
    live components; ``row[n_spec_start:]`` the spectrum bins (W). NaN temperatures (no thermal
    model, nothing heard) read 0. Every entry is clamped to [lo, hi].
    """
    nb = row.shape[0] - n_spec_start
    q = row[1]
    tk = row[4]
    tp = row[5]
    inv_t = norm[_INV_T]
    _put(out, OBS_DISTANCE, math.log(q / norm[_Q0]) * norm[_LQ], lo, hi)
    _put(out, OBS_BETA, row[2] / norm[_BETA_REF], lo, hi)
    _put(out, OBS_GAMMA, (row[3] - 1.0) / norm[_G_REF], lo, hi)
    _put(out, OBS_ELAPSED, t_now_s / norm[_T_F], lo, hi)
    _put(out, OBS_LIGHT_TIME, q / C_M_S * norm[_LT_REF], lo, hi)
    _put(out, OBS_T, tk * inv_t if tk == tk else 0.0, lo, hi)
    _put(out, OBS_T_PEAK_STEP, tp * inv_t if tp == tp else 0.0, lo, hi)
    _put(out, OBS_POWER, row[6] / norm[_P_MAX], lo, hi)
    _put(out, OBS_ALIVE, math.log1p(row[7]) * INV_LN16, lo, hi)
    for b in range(nb):
        _put(out, N_HEAD + b, row[n_spec_start + b] / norm[_P_MAX], lo, hi)
    for a in range(last_action.shape[0]):
        _put(out, N_HEAD + nb + a, last_action[a], lo, hi)
