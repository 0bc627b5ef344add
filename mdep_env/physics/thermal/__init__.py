"""Thermal physics of the sail (model.md section 6), in two modules; every name is importable from here.

* :mod:`~mdep_env.physics.thermal.radiation` - Planck emission, emissivity spectra, the emitted power
  (exact integrals), the equilibrium temperature (accurate root finding and the fast compiled table)
  and the absorbed power;
* :mod:`~mdep_env.physics.thermal.sail_models` - the sail thermal models built on them (the seed's band
  model, a multilayer design): what the cavity sees of the sail and what it emits with.

``mdep_env.physics.thermal`` was one module until issue 27 split it; ``from mdep_env.physics.thermal import
X`` keeps working for every public name. See docs/thermal.md for the numbers chosen and why.
"""

from __future__ import annotations

from mdep_env.physics.thermal.radiation import (
    CONVENTIONS,
    T_BACKGROUND_K,
    T_TABLE_MAX_K,
    EmissionModel,
    EmissivitySpectrum,
    ThermalKernel,
    ThermalTable,
    absorbed_power_W,
    as_emissivity,
    check_fraction,
    emitted_power_W,
    omega_laser_rad_s,
    planck_radiance_omega,
    power_exponent,
    sail_frame_factor,
    sail_temperature_K,
    temperature_from_table,
    temperatures_from_table,
)
from mdep_env.physics.thermal.sail_models import (
    SEED_ABSORPTANCE_IN_BAND,
    SEED_ABSORPTANCE_IN_BAND_LOW,
    SEED_EMISSIVITY_IR,
    SailThermalOptics,
    multilayer_sail_optics,
    seed_band_model,
)

__all__ = [
    "T_BACKGROUND_K",
    "T_TABLE_MAX_K",
    "CONVENTIONS",
    "check_fraction",
    "omega_laser_rad_s",
    "planck_radiance_omega",
    "EmissivitySpectrum",
    "as_emissivity",
    "emitted_power_W",
    "EmissionModel",
    "ThermalKernel",
    "ThermalTable",
    "temperature_from_table",
    "temperatures_from_table",
    "power_exponent",
    "sail_frame_factor",
    "absorbed_power_W",
    "sail_temperature_K",
    "SEED_ABSORPTANCE_IN_BAND",
    "SEED_ABSORPTANCE_IN_BAND_LOW",
    "SEED_EMISSIVITY_IR",
    "SailThermalOptics",
    "multilayer_sail_optics",
    "seed_band_model",
]
