"""The ledger's kinetic energy keeps full precision at small beta (a heavy sail: issue 13's ledger saw-tooth)."""

from __future__ import annotations

import math
from decimal import Decimal, getcontext

import pytest

from mdep_env.physics.cavity import Simulator, kinetic_energy_J
from mdep_env.physics.constants import C_M_S
from mdep_env.scenario import load_scenario


# (near beta = 1 gamma itself is ill-conditioned in beta: 1 - beta^2 rounds; that is not the formula's error)
@pytest.mark.parametrize("beta", [1e-12, 1e-9, 9.9e-7, 1.07e-6, 2e-5, 1e-3, 0.1, 0.9])
def test_kinetic_energy_matches_50_digit_arithmetic(beta):
    getcontext().prec = 50
    b = Decimal(beta)
    exact = (1 / (1 - b * b).sqrt() - 1) * Decimal(10.0) * Decimal(C_M_S) ** 2
    assert kinetic_energy_J(10.0, beta) == pytest.approx(float(exact), rel=4e-16)


def test_heavy_sail_ledger_closes_to_rounding():
    # a 10 kg sail reaches beta ~ 2e-5: (1/sqrt(1 - beta^2) - 1) M c^2 is off by ~eps M c^2 = 200 J there
    s = load_scenario("seed", {"sail.mass_kg": 10.0, "launch.t_final_s": 20.0})
    sim = Simulator(s, record=None)
    st = sim.advance_to(20.0)
    led = sim.ledger()
    assert 1e-5 < st.beta < 1e-4
    assert abs(led.relative_residual) < 1e-13
    naive = (1.0 / math.sqrt(1.0 - st.beta**2) - 1.0) * s.total_mass_kg * C_M_S**2
    assert abs(naive - led.kinetic_J) / led.emitted_J > 1e-12  # the naive form would fail the bar above
