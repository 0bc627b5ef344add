"""The compiled observation assembly and spectrum bins against their numpy reference, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mdep_env.envs.mdep import MDEPEnv
from mdep_env.envs.observation import N_HEAD, assemble, bin_power, normalisers
from mdep_env.physics.constants import C_M_S

INV_LN16 = 1.0 / math.log(16.0)


def reference_bins(power_W: np.ndarray, omega: np.ndarray, nb: int, w_l: float) -> np.ndarray:
    """The env's numpy binning before the compiled one (np.bincount of the clamped bin index)."""
    if not power_W.size:
        return np.zeros(nb)
    idx = (omega * (nb / w_l)).astype(np.intp)
    np.maximum(np.minimum(idx, nb - 1, out=idx), 0, out=idx)
    return np.bincount(idx, weights=power_W, minlength=nb)


def reference_observation(row, n_spec, t_now, norm, last_action, lo, hi) -> np.ndarray:
    """The env's numpy observation before the compiled one."""
    q0, lq, beta_ref, g_ref, t_f, lt_ref, inv_t, p_max = norm
    t, q, beta, gamma, tk, tp, p_w, n_alive = row[:8].tolist()
    o = np.zeros(N_HEAD + row.size - n_spec + last_action.size)
    o[:N_HEAD] = (
        math.log(q / q0) * lq,
        beta / beta_ref,
        (gamma - 1.0) / g_ref,
        t_now / t_f,
        q / C_M_S * lt_ref,
        tk * inv_t if tk == tk else 0.0,
        tp * inv_t if tp == tp else 0.0,
        p_w / p_max,
        math.log1p(n_alive) * INV_LN16,
    )
    nb = row.size - n_spec
    np.divide(row[n_spec:], p_max, out=o[N_HEAD : N_HEAD + nb])
    o[N_HEAD + nb :] = last_action
    np.minimum(np.maximum(o, lo, out=o), hi, out=o)
    return o.astype(np.float32)


@pytest.mark.parametrize("nb", [1, 8, 13])
def test_bins_equal_bincount(nb):
    rng = np.random.default_rng(nb)
    w_l = 1.77e15
    for n in (0, 1, 5, 60):
        p = rng.uniform(0.0, 1e10, n)
        w = rng.uniform(-0.1, 1.2, n) * w_l  # some below 0 and above w_L: the end bins take them
        out = np.full(nb, np.nan)
        bin_power(p, w, nb / w_l, out)
        assert out.tobytes() == reference_bins(p, w, nb, w_l).tobytes()
    # strided input (the delayed telemetry bins a column of the node records)
    rec = rng.uniform(0.0, 1.0, (7, 2)) * [1e9, w_l]
    out = np.zeros(nb)
    bin_power(rec[:, 0], rec[:, 1], nb / w_l, out)
    assert out.tobytes() == reference_bins(rec[:, 0].copy(), rec[:, 1].copy(), nb, w_l).tobytes()


def test_observation_equals_numpy_reference():
    rng = np.random.default_rng(1)
    n_spec, nb, na = 8, 8, 3
    norm = normalisers(3.5e7, 0.11, 0.2, 0.02, 500.0, 1 / 50.0, 1 / 1000.0, 5e10)
    lo = np.array([-5.0] + [0.0] * (N_HEAD - 1) + [0.0] * nb + [-1.0] * na)
    hi = np.array([5.0, 5.0, 1e6, 1.0, 1e4, 1e3, 1e3, 1.0, 10.0] + [1.0] * nb + [1.0] * na)
    for k in range(300):
        row = np.empty(n_spec + nb)
        row[:8] = [k, 3.5e7 * math.exp(rng.uniform(-1, 12)), rng.uniform(0, 0.3), 1.0 + rng.uniform(0, 0.05),
                   rng.uniform(3, 1500), rng.uniform(3, 1500), rng.uniform(0, 8e10), rng.integers(0, 90)]
        if k % 3 == 0:
            row[4] = row[5] = math.nan  # nothing heard / no thermal model
        row[n_spec:] = rng.uniform(0, 1e11, nb)  # some past p_max: clamped
        act = rng.uniform(-1, 1, na)
        t_now = rng.uniform(0, 600)
        got = np.full(lo.size, np.nan, np.float32)
        assemble(row, n_spec, t_now, norm, act, lo, hi, got)
        want = reference_observation(row, n_spec, t_now, norm, act, lo, hi)
        assert got.tobytes() == want.tobytes()
    # a NaN entry stays NaN, as np.maximum / np.minimum leave it
    row[1] = math.nan
    assemble(row, n_spec, 1.0, norm, act, lo, hi, got)
    assert math.isnan(got[0]) and math.isnan(got[4])


def test_env_spectrum_views_are_the_copies():
    env = MDEPEnv()
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(3, np.float32))
    sim = env._sim
    views, copies = sim.spectrum(copy=False), sim.spectrum()
    for k in ("power_W", "omega_sail_rad_s"):
        assert np.array_equal(views[k], copies[k])
        assert not np.shares_memory(copies[k], views[k])
    assert env._hist[env._k, 8:].tobytes() == reference_bins(
        copies["power_W"], copies["omega_sail_rad_s"], 8, env.scenario.omega_L_rad_s).tobytes()
