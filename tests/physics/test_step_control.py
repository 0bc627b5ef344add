"""The step-size controller: what rejects, how often, and the dense output it samples the history with."""

from __future__ import annotations

import numpy as np
import pytest

from mdep_env.physics import kernel as K
from mdep_env.physics.cavity import simulate


def _dp5_step(f, t0, y0, h):
    """One Dormand-Prince step of y' = f(t, y) with the kernel's coefficients: (y1, k1, k3..k7)."""
    k1 = f(t0, y0)
    k2 = f(t0 + K.C2 * h, y0 + h * K.A21 * k1)
    k3 = f(t0 + K.C3 * h, y0 + h * (K.A31 * k1 + K.A32 * k2))
    k4 = f(t0 + K.C4 * h, y0 + h * (K.A41 * k1 + K.A42 * k2 + K.A43 * k3))
    k5 = f(t0 + K.C5 * h, y0 + h * (K.A51 * k1 + K.A52 * k2 + K.A53 * k3 + K.A54 * k4))
    k6 = f(t0 + h, y0 + h * (K.A61 * k1 + K.A62 * k2 + K.A63 * k3 + K.A64 * k4 + K.A65 * k5))
    y1 = y0 + h * (K.B1 * k1 + K.B3 * k3 + K.B4 * k4 + K.B5 * k5 + K.B6 * k6)
    k7 = f(t0 + h, y1)
    return y1, k1, k3, k4, k5, k6, k7


def test_dense_output_is_exact_for_quartic_solutions_and_fourth_order_otherwise():
    """The continuous extension reproduces y = t^4 exactly; on y' = y its error falls like h^5."""
    out = np.empty(1)
    f4 = lambda t, y: np.array([4.0 * t**3])  # noqa: E731
    y1, *ks = _dp5_step(f4, 0.3, np.array([0.3**4]), 0.7)
    for th in (0.1, 0.37, 0.5, 0.9):
        K.dense(np.array([0.3**4]), y1, *ks, 0.7, th, out, 1)
        assert out[0] == pytest.approx((0.3 + th * 0.7) ** 4, rel=1e-13)
    errs = []
    for h in (0.2, 0.1):
        y1, *ks = _dp5_step(lambda t, y: y, 0.0, np.array([1.0]), h)
        K.dense(np.array([1.0]), y1, *ks, h, 0.5, out, 1)
        errs.append(abs(out[0] - np.exp(0.5 * h)))
    assert errs[0] / errs[1] > 2**4.5


def test_rejections_are_counted_by_cause_and_stay_rare():
    """Seed protocol, first 60 s: every rejection has one cause, and they stay below a quarter of the steps."""
    for rtol in (1e-8, 1e-12):
        r = simulate("seed", {"solver.rtol": rtol, "launch.t_final_s": 60.0}, record=None)
        assert sum(r.rejected_by.values()) == r.n_rejected
        assert r.n_rejected <= 0.25 * r.n_steps, (rtol, r.n_steps, r.rejected_by)


def test_no_death_steps_once_per_round_trip():
    """Where nothing limits the step but the fronts (one per round trip), the grid does not split."""
    q0 = 1e5
    r = simulate("seed", {"laser.power_W": 1e9, "sail.mass_kg": 10.0, "launch.q0_m": q0,
                          "ground_mirror.fill_factor": 0.999, "ground_mirror.cutoff_ratio": 0.05,
                          "launch.t_final_s": 0.02}, record="nodes")
    trips = 0.02 / (2 * q0 / 299_792_458.0)
    assert r.n_rejected == 0
    assert r.n_steps < trips + 10


@pytest.mark.parametrize("a", [0.1, 0.25, 0.5, 0.8, 0.95])
def test_kink_error_is_the_dp5_error_of_a_ramp_and_the_estimate_misses_it(a):
    """One step over a slope jump at the fraction a: the kernel's closed form is the step's error,
    and the embedded estimate sees a small part of it (why kinks are stepped onto, not estimated)."""
    f = lambda t, y: np.array([max(0.0, t - a)])  # noqa: E731
    y1, k1, k3, k4, k5, k6, k7 = _dp5_step(f, 0.0, np.array([0.0]), 1.0)
    err = abs(y1[0] - 0.5 * (1.0 - a) ** 2)
    assert K.kink_quadrature_error(a) == pytest.approx(err, rel=1e-12, abs=1e-16)
    est = abs(K.E1 * k1[0] + K.E3 * k3[0] + K.E4 * k4[0] + K.E5 * k5[0] + K.E6 * k6[0] + K.E7 * k7[0])
    assert est < 0.5 * err
