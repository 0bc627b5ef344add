"""The sail's thermal set-up from a scenario's ``thermal`` section (model.md section 6).

```yaml
thermal:
  model: band            # band: the seed's simplified band model; grey: constant emissivity;
                         # multilayer: the sail design (sail.mirror) plus an emissive back layer
  variant: nominal       # band: in-band absorptance 1e-5 (nominal) or 1e-6 (low)
  absorptance_in_band: 1.0e-5   # optional override of the variant
  emissivity_ir: 0.9     # band/grey: out-of-band absorptance = mid-IR emissivity
  limit_K: 1000.0        # stability limit of the materials
  failure_K: 1500.0      # the sail is destroyed above this
  emitter_nm: 1000.0     # multilayer: thickness of the Si3N4 back layer, nm
  emitter_extra_k: 1.0e-6  # multilayer: extinction added to the emitter (published Si3N4 has k = 0 in the NIR)
  combine: two_part      # multilayer: A = A_S + (1 - R_S) a_E (model.md), or full (one transfer matrix)
```

The multilayer model needs ``sail.mirror`` to be a design (M_S1, ...): its tabulated
R_S(w) and A(w) replace the bare design's in the cavity, and eps(w) = A(w) (Kirchhoff)
from 0.4 um to 30 um sets the emission.

With a band model the sail's optical response in the cavity is the band model's
mirror (so the ledger's absorbed energy is the heat the thermal model sees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mdep_env.core.mirrors import Mirror, TabulatedMirror
from mdep_env.physics.thermal import EmissivitySpectrum, ThermalTable, seed_band_model
from mdep_env.scenario import Scenario, ScenarioError
from mdep_env.scenario.thermal_section import thermal_config as thermal_section_config


@dataclass(frozen=True)
class SailThermal:
    """A sail's optics and its fast equilibrium-temperature table."""

    mirror: Mirror | None
    table: ThermalTable
    limit_K: float
    failure_K: float
    description: str


def thermal_config(s: Scenario) -> dict[str, Any]:
    """The validated ``thermal`` section of ``s`` merged onto its defaults (:mod:`mdep_env.scenario.thermal_section`)."""
    return thermal_section_config(s.extra.get("thermal"))


def thermal_for_scenario(s: Scenario) -> SailThermal:
    """Build the sail's thermal model (and, for the band model, its cavity optics)."""
    cfg = thermal_config(s)
    area = math.pi * s.sail_diameter_m**2 / 4.0
    if cfg["model"] == "band":
        opt = seed_band_model(cfg["variant"], wavelength_m=s.laser.wavelength_m,
                              absorptance_in_band=cfg["absorptance_in_band"], emissivity_ir=cfg["emissivity_ir"])
        return SailThermal(opt.mirror, opt.table(area), cfg["limit_K"], cfg["failure_K"], opt.name)
    if cfg["model"] == "multilayer":
        return _multilayer(s, cfg, area)
    table = ThermalTable(area, EmissivitySpectrum.constant(cfg["emissivity_ir"]))
    return SailThermal(None, table, cfg["limit_K"], cfg["failure_K"], f"grey eps={cfg['emissivity_ir']:g}")


def _multilayer(s: Scenario, cfg: dict[str, Any], area: float) -> SailThermal:
    from mdep_env.optics.stacks import Layer, StackDesign, load_design, sail_with_emitter, wavelength_nm_to_omega

    try:
        sail = load_design(s.sail.mirror)
    except Exception as exc:  # noqa: BLE001 - re-raised with the field named
        raise ScenarioError(
            f"thermal.model = 'multilayer' needs sail.mirror to be a design (e.g. 'M_S1'), got {s.sail.mirror!r}"
        ) from exc
    # one grid over the laser band and the thermal infrared (0.4 um .. 30 um)
    omega = np.sort(wavelength_nm_to_omega(np.geomspace(400.0, 30000.0, 6000)))
    k = cfg["emitter_extra_k"]
    if cfg["combine"] == "full":
        stack = sail_with_emitter(sail, cfg["emitter_nm"], "Si3N4", k)
        sp = stack.spectrum_omega(omega)
        r_s, a_tot = sp.R, sp.A
        how = "full transfer matrix"
    else:
        emitter = StackDesign(f"Si3N4:{cfg['emitter_nm']:g}nm", (Layer("Si3N4", cfg["emitter_nm"], k),))
        sp = sail.spectrum_omega(omega)
        a_e = emitter.spectrum_omega(omega).A
        r_s = sp.R
        # model.md's A = A_S + (1 - R_S) a_E; where A_S is not small (mid-IR) this can pass 1 - R_S,
        # so it is capped at the light available, 1 - R_S
        a_tot = np.minimum(sp.A + (1.0 - sp.R) * a_e, 1.0 - sp.R)
        how = "A = A_S + (1 - R_S) a_E"
    mirror = TabulatedMirror(omega, np.clip(r_s, 0.0, 1.0), np.clip(a_tot, 0.0, 1.0), name=f"{sail.name}+emitter")
    table = ThermalTable(area, EmissivitySpectrum.tabulated(omega, np.clip(a_tot, 1e-12, 1.0)))
    return SailThermal(mirror, table, cfg["limit_K"], cfg["failure_K"],
                       f"multilayer {sail.name} + Si3N4 {cfg['emitter_nm']:g} nm ({how})")
