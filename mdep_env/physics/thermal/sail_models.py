"""The sail thermal models of issue 4: what the cavity sees of the sail and what the sail emits with.

:func:`seed_band_model` (the seed's simplified band model, nominal or low absorptance) and
:func:`multilayer_sail_optics` (a multilayer design with an emissive back layer) each give a
:class:`SailThermalOptics`: a :class:`~mdep_env.core.mirrors.Mirror` for the cavity (R, A at the
sail-frame frequency) plus the emissivity spectrum for emission, and its fast temperature table. The
physics they rest on (Planck emission, the table) is :mod:`mdep_env.physics.thermal.radiation`; which model
a scenario uses is :mod:`mdep_env.physics.sail_thermal`. See docs/thermal.md for the numbers chosen and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from mdep_env.core.mirrors import BandMirror, Mirror, TabulatedMirror
from mdep_env.physics.thermal.radiation import (
    T_BACKGROUND_K,
    T_TABLE_MAX_K,
    EmissivitySpectrum,
    ThermalTable,
    check_fraction,
    omega_laser_rad_s,
)

__all__ = [
    "SEED_ABSORPTANCE_IN_BAND",
    "SEED_ABSORPTANCE_IN_BAND_LOW",
    "SEED_EMISSIVITY_IR",
    "SailThermalOptics",
    "multilayer_sail_optics",
    "seed_band_model",
]

SEED_ABSORPTANCE_IN_BAND: float = 1e-5
"""Band model: in-band sail absorptance, nominal case (see docs/thermal.md)."""

SEED_ABSORPTANCE_IN_BAND_LOW: float = 1e-6
"""Band model: in-band absorptance of the ten-times-lower variant."""

SEED_EMISSIVITY_IR: float = 0.9
"""Band model: emissivity (= absorptance) below the reflection band, i.e. in the mid-IR."""


@dataclass(frozen=True, eq=False)
class SailThermalOptics:
    """A sail thermal model: what the cavity sees and what the sail emits with.

    Attributes
    ----------
    name : str
        Label (``"band-nominal"``, ``"band-low"``, a multilayer design name...).
    mirror : Mirror
        Sail response (R, A) at the sail-frame frequency, for the force and the
        absorbed power.
    emissivity : EmissivitySpectrum
        eps(omega) for emission; equal to the mirror's A (Kirchhoff) where both
        are defined.
    parameters : dict
        The numbers that defined the model, for reports.
    """

    name: str
    mirror: Mirror
    emissivity: EmissivitySpectrum
    parameters: dict = field(default_factory=dict)

    def table(
        self,
        area_m2: float,
        background_temperature_K: float = T_BACKGROUND_K,
        max_temperature_K: float = T_TABLE_MAX_K,
        intervals: int = 2048,
    ) -> ThermalTable:
        """The fast temperature table of a sail of one-face area ``area_m2`` with this emissivity."""
        return ThermalTable(area_m2, self.emissivity, background_temperature_K, max_temperature_K, intervals)


def seed_band_model(
    variant: Literal["nominal", "low"] = "nominal",
    *,
    wavelength_m: float = 1064e-9,
    absorptance_in_band: float | None = None,
    emissivity_ir: float = SEED_EMISSIVITY_IR,
    band_lo_factor: float = 0.5,
    band_hi_factor: float = math.inf,
) -> SailThermalOptics:
    """The seed's simplified band model of the sail (cut-off study), see docs/thermal.md.

    Two spectral regions, with eps = A everywhere (Kirchhoff):

    * in the reflection band omega >= band_lo_factor * omega_L (up to
      band_hi_factor * omega_L): R = 1 - A_in, A = eps = A_in (small), T = 0;
    * below it (redshifted laser light, and the mid-IR where the sail
      radiates): R = 0, A = eps = ``emissivity_ir`` (high), T = 1 - eps_ir.
      Above a finite upper edge the same out-of-band values apply.

    The default upper edge is open: no light above omega_L reaches a receding
    sail, and the beta = 0 light at omega_L itself must lie in the band.

    Parameters
    ----------
    variant : {"nominal", "low"}
        A_in = 1e-5 (nominal) or 1e-6 (ten times lower).
    wavelength_m : float
        Laser wavelength, m (omega_L = 2 pi c / wavelength).
    absorptance_in_band : float, optional
        Overrides the variant's A_in; in [0, 1].
    emissivity_ir : float
        Out-of-band absorptance = mid-IR emissivity, in (0, 1].
    band_lo_factor : float
        Lower band edge / omega_L, in (0, 1).
    band_hi_factor : float
        Upper band edge / omega_L, > 1 (``inf``: open band).

    Returns
    -------
    SailThermalOptics
        ``mirror`` is a :class:`~mdep_env.core.mirrors.BandMirror`.
    """
    if variant not in ("nominal", "low"):
        raise ValueError(f"variant = {variant!r} is not known; allowed 'nominal', 'low'")
    a_in = SEED_ABSORPTANCE_IN_BAND if variant == "nominal" else SEED_ABSORPTANCE_IN_BAND_LOW
    if absorptance_in_band is not None:
        a_in = check_fraction("absorptance_in_band", absorptance_in_band)
    eps_ir = check_fraction("emissivity_ir", emissivity_ir)
    if eps_ir == 0.0:
        raise ValueError("emissivity_ir = 0.0 is out of range; allowed (0, 1]")
    lo = float(band_lo_factor)
    if not (0.0 < lo < 1.0):
        raise ValueError(f"band_lo_factor = {band_lo_factor!r} is out of range; allowed (0, 1)")
    hi = float(band_hi_factor)
    if not hi > 1.0:
        raise ValueError(f"band_hi_factor = {band_hi_factor!r} is out of range; allowed (1, inf]")
    w_l = omega_laser_rad_s(wavelength_m)
    w_lo, w_hi = lo * w_l, hi * w_l
    mirror = BandMirror(w_lo, w_hi, R_in=1.0 - a_in, A_in=a_in, R_out=0.0, A_out=eps_ir)
    if math.isinf(w_hi):
        spectrum = EmissivitySpectrum.band([w_lo], [eps_ir, a_in], name="band")
    else:
        spectrum = EmissivitySpectrum.band([w_lo, w_hi], [eps_ir, a_in, eps_ir], name="band")
    name = f"band-{variant}" if absorptance_in_band is None else f"band-A{a_in:g}"
    params = {
        "wavelength_m": float(wavelength_m),
        "omega_L_rad_s": w_l,
        "band_lo_rad_s": w_lo,
        "band_hi_rad_s": w_hi,
        "absorptance_in_band": a_in,
        "reflectance_in_band": 1.0 - a_in,
        "emissivity_ir": eps_ir,
        "absorptance_out_of_band": eps_ir,
        "transmittance_out_of_band": 1.0 - eps_ir,
    }
    return SailThermalOptics(name, mirror, spectrum, params)


def multilayer_sail_optics(
    omega_rad_s: np.ndarray,
    R_S: np.ndarray,
    A_S: np.ndarray,
    a_E: np.ndarray,
    *,
    name: str = "multilayer",
    emitter_sees: Literal["1-R", "T"] = "1-R",
    points: int = 4096,
) -> SailThermalOptics:
    """Sail stack plus emissive back layer: A = A_S + (1 - R_S) a_E, eps = A (model.md section 6).

    Parameters
    ----------
    omega_rad_s : array
        Increasing angular frequencies, rad/s, > 0 (one grid for all spectra;
        it should span the laser band and the thermal infrared).
    R_S, A_S : array
        Reflectance and absorptance of the sail stack at those frequencies.
    a_E : array
        Absorptance of the emissive back layer.
    name : str
        Design name.
    emitter_sees : {"1-R", "T"}
        ``"1-R"`` (default, the contract): the back layer absorbs a_E of
        (1 - R_S). ``"T"``: of the stack's transmittance 1 - R_S - A_S
        (energy-conserving when A_S is not small). With ``"1-R"``, R_S + A
        must not exceed 1.
    points : int
        Uniform-grid size of the resulting :class:`TabulatedMirror`.

    Returns
    -------
    SailThermalOptics
        ``mirror`` is a :class:`TabulatedMirror` (R = R_S, A); ``emissivity``
        is tabulated on the input grid (edge values held outside it).
    """
    w = np.asarray(omega_rad_s, dtype=float)
    arrays = {
        "R_S": np.asarray(R_S, dtype=float),
        "A_S": np.asarray(A_S, dtype=float),
        "a_E": np.asarray(a_E, dtype=float),
    }
    if w.ndim != 1 or w.size < 2 or any(a.shape != w.shape for a in arrays.values()):
        raise ValueError("omega_rad_s, R_S, A_S and a_E must be 1-D arrays of one length >= 2")
    if np.any(~np.isfinite(w)) or np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise ValueError("omega_rad_s is out of range; allowed positive, strictly increasing values")
    for key, a in arrays.items():
        if np.any(~np.isfinite(a)) or np.any(a < -1e-12) or np.any(a > 1 + 1e-12):
            raise ValueError(f"{key} is out of range; allowed [0, 1]")
    r, a_s, a_e = (np.clip(a, 0.0, 1.0) for a in arrays.values())
    if emitter_sees == "1-R":
        a = a_s + (1.0 - r) * a_e
    elif emitter_sees == "T":
        a = a_s + np.clip(1.0 - r - a_s, 0.0, None) * a_e
    else:
        raise ValueError(f"emitter_sees = {emitter_sees!r} is not known; allowed '1-R', 'T'")
    excess = r + a - 1.0
    if np.any(excess > 1e-9):
        i = int(np.argmax(excess))
        raise ValueError(
            f"R_S + A exceeds 1 by {excess[i]:.3g} at omega = {w[i]:.4g} rad/s (A_S too large for "
            f"emitter_sees={emitter_sees!r}); allowed R_S + A <= 1: use emitter_sees='T'"
        )
    a = np.minimum(a, 1.0 - r)
    mirror = TabulatedMirror(w, r, a, name=name, points=points)
    spectrum = EmissivitySpectrum.tabulated(w, a, name=name)
    params = {"emitter_sees": emitter_sees, "omega_min_rad_s": float(w[0]), "omega_max_rad_s": float(w[-1])}
    return SailThermalOptics(name, mirror, spectrum, params)
