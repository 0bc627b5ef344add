"""Mirror designs as layer stacks: YAML files, surface densities, spectra, and the simulator seam.

A design is an ordered list of layers (material name, thickness in nm);
layer 0 faces the incoming light (for a sail: the laser; for M_DE: the
cavity). Designs live as YAML under ``configs/mirrors/`` (``M_S1``, ``M_S2``,
``M_S3``, ``M_DE``)::

    name: M_S3
    description: ...
    layers:
      - {material: Si3N4, thickness_nm: 133}
      - {material: air-like, thickness_nm: 265}
      ...

The seam to the cavity simulator is :func:`load_mirror`: it computes R and A
of a design once, on a grid of angular frequencies, and returns a
:class:`mdep_env.core.mirrors.TabulatedMirror`, which the simulator's hot
loop only interpolates. Frequencies are angular, rad/s, in the mirror's rest
frame; ``OMEGA_L_RAD_S = 2 pi c / 1064 nm``. M_DE's table is the bare
reflectance r_DE: the simulator applies the fill factor b (model.md section 3).

For the thermal model, :func:`sail_with_emitter` appends an emissive back
layer (Si3N4 by default) to a sail and the full transfer matrix of the
combined stack gives A(omega) (the emissivity, by Kirchhoff) from the laser
band to the mid-infrared; :func:`two_part_absorptance` gives model.md's
approximation A_S + (1 - R_S) a_E for comparison.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mdep_env.config_dir import config_dir
from mdep_env.core.constants import C_M_S
from mdep_env.core.errors import short_repr
from mdep_env.core.mirrors import TabulatedMirror
from mdep_env.optics.materials import get_material, indices, material_names
from mdep_env.optics.multilayer import Spectrum, spectrum
from mdep_env.safe_io import write_text_atomic
from mdep_env.yaml_input import load_yaml_file


class DesignError(ValueError):
    """A mirror design (a file or a dict) is invalid; the one-line message names the source and the field.

    Reading a design file is bounded like every YAML input (:func:`mdep_env.yaml_input.load_yaml_file`:
    size, aliases, nesting, duplicated keys), whose errors are :class:`~mdep_env.yaml_input.YAMLInputError`.
    """

__all__ = [
    "LAMBDA_L_NM",
    "OMEGA_L_RAD_S",
    "DESIGN_NAMES",
    "Layer",
    "StackDesign",
    "mirror_dir",
    "design_path",
    "load_design",
    "load_mirror",
    "surface_density_kg_m2",
    "sail_with_emitter",
    "two_part_absorptance",
    "omega_to_wavelength_nm",
    "wavelength_nm_to_omega",
]

LAMBDA_L_NM: float = 1064.0
"""Laser vacuum wavelength lambda_0, nm."""

OMEGA_L_RAD_S: float = 2.0 * math.pi * C_M_S / (LAMBDA_L_NM * 1e-9)
"""Laser angular frequency omega_L = 2 pi c / lambda_0, rad/s."""

DESIGN_NAMES: tuple[str, ...] = ("M_S1", "M_S2", "M_S3", "M_DE", "M_DE42")
"""Designs shipped under ``configs/mirrors/``."""

_DEFAULT_POINTS = 4096
MAX_LAYERS = 1000
"""Most layers in a design (the shipped ones have at most a few dozen; the spectrum costs O(layers))."""


def omega_to_wavelength_nm(omega_rad_s: np.ndarray | float) -> np.ndarray:
    """Vacuum wavelength (nm) of angular frequency ``omega_rad_s`` (rad/s)."""
    return 2.0 * math.pi * C_M_S / np.asarray(omega_rad_s, dtype=float) * 1e9


def wavelength_nm_to_omega(wavelength_nm: np.ndarray | float) -> np.ndarray:
    """Angular frequency (rad/s) of vacuum wavelength ``wavelength_nm`` (nm)."""
    return 2.0 * math.pi * C_M_S / (np.asarray(wavelength_nm, dtype=float) * 1e-9)


@dataclass(frozen=True)
class Layer:
    """One homogeneous film.

    Attributes
    ----------
    material : str
        A name from :func:`mdep_env.optics.materials.material_names`.
    thickness_nm : float
        Physical thickness, nm (>= 0).
    extra_k : float
        Constant extinction coefficient added to the material's data (default 0).
    """

    material: str
    thickness_nm: float
    extra_k: float = 0.0

    def __post_init__(self) -> None:
        if self.material not in material_names():
            raise ValueError(f"material = {short_repr(self.material)} is unknown; allowed {material_names()}")
        t = float(self.thickness_nm)
        if not (math.isfinite(t) and t >= 0.0):
            raise ValueError(f"thickness_nm = {short_repr(self.thickness_nm)}; allowed [0, inf) nm")
        object.__setattr__(self, "thickness_nm", t)
        k = float(self.extra_k)
        if not (math.isfinite(k) and k >= 0.0):
            raise ValueError(f"extra_k = {short_repr(self.extra_k)}; allowed [0, inf)")
        object.__setattr__(self, "extra_k", k)

    def to_dict(self) -> dict[str, Any]:
        """Plain-dict form for YAML."""
        out: dict[str, Any] = {"material": self.material, "thickness_nm": _clean_number(self.thickness_nm)}
        if self.extra_k:
            out["extra_k"] = self.extra_k
        return out


def _clean_number(x: float) -> float | int:
    return int(x) if float(x).is_integer() else float(x)


@dataclass(frozen=True)
class StackDesign:
    """A freestanding multilayer mirror (vacuum on both sides); layer 0 faces the light.

    Attributes
    ----------
    name : str
        Design name (``"M_S1"``...).
    layers : tuple of Layer
        Front to back.
    description : str
        Free text: origin of the design.
    metadata : dict
        Free-form provenance (optimiser settings, figures of merit).
    """

    name: str
    layers: tuple[Layer, ...]
    description: str = ""
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        layers = tuple(self.layers)
        if not layers:
            raise ValueError(f"design {self.name!r}: layers must hold at least one layer")
        if not all(isinstance(x, Layer) for x in layers):
            raise ValueError(f"design {self.name!r}: layers must be Layer objects")
        object.__setattr__(self, "layers", layers)

    # -- geometry and mass -------------------------------------------------
    @property
    def materials(self) -> tuple[str, ...]:
        """Material names, front to back."""
        return tuple(x.material for x in self.layers)

    @property
    def thicknesses_nm(self) -> np.ndarray:
        """Thicknesses, nm, front to back."""
        return np.array([x.thickness_nm for x in self.layers], dtype=float)

    @property
    def total_thickness_nm(self) -> float:
        """Sum of the layer thicknesses, nm."""
        return float(self.thicknesses_nm.sum())

    def surface_density_kg_m2(self) -> float:
        """Mass per unit area, kg/m^2: sum of density x thickness over the layers."""
        return float(sum(get_material(x.material).density_kg_m3 * x.thickness_nm * 1e-9 for x in self.layers))

    # -- optics --------------------------------------------------------------
    @property
    def wavelength_range_nm(self) -> tuple[float, float]:
        """Wavelengths (nm) where every material of the stack has data."""
        ranges = [get_material(m).wavelength_range_nm for m in set(self.materials)]
        return max(r[0] for r in ranges), min(r[1] for r in ranges)

    def indices(self, wavelength_nm: np.ndarray) -> np.ndarray:
        """Complex indices of the layers, shape ``(L, W)``."""
        return indices(self.materials, np.asarray(wavelength_nm, float), [x.extra_k for x in self.layers])

    def spectrum(self, wavelength_nm: np.ndarray) -> Spectrum:
        """R, T, A at vacuum wavelengths ``wavelength_nm`` (nm), light incident on layer 0."""
        wl = np.atleast_1d(np.asarray(wavelength_nm, dtype=float))
        return spectrum(self.indices(wl), self.thicknesses_nm, wl)

    def spectrum_omega(self, omega_rad_s: np.ndarray) -> Spectrum:
        """R, T, A at angular frequencies ``omega_rad_s`` (rad/s)."""
        return self.spectrum(omega_to_wavelength_nm(np.atleast_1d(omega_rad_s)))

    def reversed(self) -> StackDesign:
        """The same stack seen from the back (light incident on the last layer)."""
        return StackDesign(self.name + "-reversed", self.layers[::-1], self.description, dict(self.metadata))

    def with_back_layer(
        self, material: str, thickness_nm: float, extra_k: float = 0.0, name: str = ""
    ) -> StackDesign:
        """This stack with one more layer at the back (the side away from the light)."""
        layer = Layer(material, thickness_nm, extra_k)
        return StackDesign(
            name or f"{self.name}+{material}{_clean_number(layer.thickness_nm)}nm",
            self.layers + (layer,),
            self.description,
            dict(self.metadata),
        )

    def mirror(
        self, omega_min_rad_s: float, omega_max_rad_s: float, points: int = _DEFAULT_POINTS
    ) -> TabulatedMirror:
        """Precomputed :class:`~mdep_env.core.mirrors.TabulatedMirror` on a uniform omega grid.

        Parameters
        ----------
        omega_min_rad_s, omega_max_rad_s : float
            Frequency range, rad/s (rest frame of the mirror). The wavelengths
            ``2 pi c / omega`` must lie inside :attr:`wavelength_range_nm`.
        points : int
            Number of grid nodes (>= 2); the table is linearly interpolated.

        Raises
        ------
        ValueError
            If the range is empty or outside the materials' data.
        """
        w = _omega_grid(omega_min_rad_s, omega_max_rad_s, points, self.wavelength_range_nm)
        s = self.spectrum_omega(w)
        r = np.clip(s.R, 0.0, 1.0)
        a = np.clip(s.A, 0.0, 1.0 - r)
        return TabulatedMirror(w, r, a, name=self.name, points=int(points))

    # -- YAML ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain-dict form (the YAML schema), with the computed surface density."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        out["surface_density_g_m2"] = round(self.surface_density_kg_m2() * 1e3, 6)
        out["layers"] = [x.to_dict() for x in self.layers]
        if self.metadata:
            out["metadata"] = _plain(dict(self.metadata))
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> StackDesign:
        """Build a design from the YAML schema; :class:`DesignError` names the source and the bad field."""
        if not isinstance(data, Mapping):
            raise DesignError(f"{source}: a design must be a mapping with keys name, layers")
        allowed = {"name", "description", "layers", "metadata", "surface_density_g_m2"}
        unknown = sorted(str(k) for k in set(data) - allowed)
        if unknown:
            raise DesignError(f"{source}: unknown keys {short_repr(unknown)}; allowed {sorted(allowed)}")
        if "name" not in data or "layers" not in data:
            raise DesignError(f"{source}: keys 'name' and 'layers' are required")
        if not isinstance(data["name"], str) or not isinstance(data.get("description", ""), str):
            raise DesignError(f"{source}: 'name' and 'description' must be strings")
        raw_layers = data["layers"]
        if not isinstance(raw_layers, Sequence) or isinstance(raw_layers, str) or not raw_layers:
            raise DesignError(f"{source}: 'layers' must be a non-empty list of {{material, thickness_nm}}")
        if len(raw_layers) > MAX_LAYERS:
            raise DesignError(f"{source}: {len(raw_layers)} layers; allowed at most {MAX_LAYERS}")
        if not isinstance(data.get("metadata") or {}, Mapping):
            raise DesignError(f"{source}: 'metadata' must be a mapping")
        layers = []
        for i, raw in enumerate(raw_layers):
            if not isinstance(raw, Mapping) or "material" not in raw or "thickness_nm" not in raw:
                raise DesignError(
                    f"{source}: layers[{i}] must be a mapping with 'material' and 'thickness_nm'"
                )
            extra = sorted(str(k) for k in set(raw) - {"material", "thickness_nm", "extra_k"})
            if extra:
                raise DesignError(f"{source}: layers[{i}] has unknown keys {short_repr(extra)}")
            if not isinstance(raw["material"], str):
                raise DesignError(f"{source}: layers[{i}].material = {short_repr(raw['material'])} must be a name; "
                                  f"allowed {material_names()}")
            try:
                layers.append(Layer(raw["material"], raw["thickness_nm"], raw.get("extra_k", 0.0)))
            except (TypeError, ValueError) as exc:
                raise DesignError(f"{source}: layers[{i}]: {' '.join(str(exc).split())}") from None
        return cls(
            str(data["name"]),
            tuple(layers),
            str(data.get("description", "")),
            dict(data.get("metadata") or {}),
        )

    def save_yaml(self, path: str | os.PathLike[str], header: str = "") -> Path:
        """Write the design as YAML (optionally after a comment header); returns the path."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        text = yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None, width=100)
        if header:
            text = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines()) + text
        write_text_atomic(p, text)
        return p


def _plain(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def _omega_grid(
    omega_min_rad_s: float, omega_max_rad_s: float, points: int, wavelength_range_nm: tuple[float, float]
) -> np.ndarray:
    lo = float(omega_min_rad_s)
    hi = float(omega_max_rad_s)
    w_lo = float(wavelength_nm_to_omega(wavelength_range_nm[1]))
    w_hi = float(wavelength_nm_to_omega(wavelength_range_nm[0])) if wavelength_range_nm[0] > 0 else math.inf
    if not (math.isfinite(lo) and lo > 0):
        raise ValueError(f"omega_min_rad_s = {omega_min_rad_s!r}; allowed [{w_lo:.4g}, {w_hi:.4g}] rad/s")
    if not (math.isfinite(hi) and hi > lo):
        raise ValueError(f"omega_max_rad_s = {omega_max_rad_s!r}; allowed ({lo:.4g}, {w_hi:.4g}] rad/s")
    if lo < w_lo * (1 - 1e-12):
        raise ValueError(
            f"omega_min_rad_s = {lo:.4g} is below the material data "
            f"(lambda > {wavelength_range_nm[1]:g} nm); "
            f"allowed [{w_lo:.4g}, {w_hi:.4g}] rad/s"
        )
    if hi > w_hi * (1 + 1e-12):
        raise ValueError(
            f"omega_max_rad_s = {hi:.4g} is above the material data "
            f"(lambda < {wavelength_range_nm[0]:g} nm); "
            f"allowed [{w_lo:.4g}, {w_hi:.4g}] rad/s"
        )
    if int(points) != points or points < 2:
        raise ValueError(f"points = {points!r}; allowed an integer >= 2")
    grid = np.linspace(lo, hi, int(points))
    # keep the wavelengths inside the data despite rounding at the ends
    grid[0] = max(grid[0], w_lo)
    grid[-1] = min(grid[-1], w_hi)
    return grid


def mirror_dir() -> Path:
    """Folder of the shipped designs: ``$MDEP_MIRROR_DIR`` or the configs' ``mirrors/``."""
    env = os.environ.get("MDEP_MIRROR_DIR")
    if env:
        return Path(env)
    return config_dir() / "mirrors"


def design_path(name: str | os.PathLike[str]) -> Path:
    """Path of a design given by name (``"M_S1"``...) or by a YAML path.

    Raises
    ------
    DesignError
        If no such design file exists.
    """
    text = os.fspath(name)
    p = Path(text)
    if p.suffix in (".yaml", ".yml") or os.sep in text:
        if not p.is_file():
            raise DesignError(f"design file {short_repr(text)} does not exist")
        return p
    candidate = mirror_dir() / f"{text}.yaml"
    if not candidate.is_file():
        known = sorted(q.stem for q in mirror_dir().glob("*.yaml"))
        raise DesignError(f"design name = {short_repr(text)} is unknown; allowed {known} or a path to a .yaml file")
    return candidate


@functools.lru_cache(maxsize=64)
def _load_cached(path: str, mtime_ns: int) -> StackDesign:
    return StackDesign.from_dict(load_yaml_file(path), source=path)


def load_design(name: str | os.PathLike[str]) -> StackDesign:
    """Design ``name`` (``"M_S1"``, ``"M_S2"``, ``"M_S3"``, ``"M_DE"``) or a YAML path."""
    p = design_path(name).resolve()
    return _load_cached(str(p), p.stat().st_mtime_ns)


def load_mirror(
    name: str | os.PathLike[str] | StackDesign,
    omega_min_rad_s: float,
    omega_max_rad_s: float,
    points: int = _DEFAULT_POINTS,
) -> TabulatedMirror:
    """The simulator seam: R(omega), A(omega) of a design, precomputed on a uniform grid.

    Parameters
    ----------
    name : str, path or StackDesign
        Design name (``"M_S1"``, ``"M_S2"``, ``"M_S3"``, ``"M_DE"``), a YAML path, or a design.
    omega_min_rad_s, omega_max_rad_s : float
        Angular-frequency range of the table, rad/s, in the mirror's rest
        frame (e.g. ``0.3 * OMEGA_L_RAD_S`` to ``1.1 * OMEGA_L_RAD_S``).
        Outside it the simulator holds the edge values.
    points : int
        Grid nodes (default 4096).

    Returns
    -------
    TabulatedMirror
        For M_DE this is the bare r_DE; the simulator applies the fill factor b.
    """
    design = name if isinstance(name, StackDesign) else load_design(name)
    return design.mirror(omega_min_rad_s, omega_max_rad_s, points)


def surface_density_kg_m2(name: str | os.PathLike[str] | StackDesign) -> float:
    """Surface density (kg/m^2) of a design given by name, YAML path, or object."""
    design = name if isinstance(name, StackDesign) else load_design(name)
    return design.surface_density_kg_m2()


def sail_with_emitter(
    name: str | os.PathLike[str] | StackDesign,
    emitter_nm: float,
    emitter_material: str = "Si3N4",
    emitter_extra_k: float = 0.0,
) -> StackDesign:
    """The sail with an emissive back layer, for the thermal model (full transfer matrix).

    The emitter is appended behind the sail's last layer (away from the
    laser). Its A(omega), from ``design.mirror(...)`` or
    ``design.spectrum_omega(...)``, is the absorptance of the whole stack for
    light from the laser side and, by Kirchhoff's law, the emissivity of the
    front face; ``design.reversed()`` gives the back face's.

    Parameters
    ----------
    name : str, path or StackDesign
        The sail design.
    emitter_nm : float
        Emitter thickness, nm (> 0).
    emitter_material : str
        Emitter material (default ``"Si3N4"``: strong Si-N absorption at 8-13 um).
    emitter_extra_k : float
        Constant extinction added to the emitter (the published Si3N4 data
        have k = 0 below 4.5 um, so in-band heating needs this, e.g. 1e-5).

    Returns
    -------
    StackDesign
        Named like ``"M_S3+Si3N4:1000nm"``; mass includes the emitter.
    """
    if not (math.isfinite(float(emitter_nm)) and float(emitter_nm) > 0):
        raise ValueError(f"emitter_nm = {emitter_nm!r}; allowed (0, inf) nm")
    sail = name if isinstance(name, StackDesign) else load_design(name)
    label = f"{sail.name}+{emitter_material}:{_clean_number(float(emitter_nm))}nm"
    return sail.with_back_layer(emitter_material, float(emitter_nm), emitter_extra_k, name=label)


def two_part_absorptance(
    sail: StackDesign, emitter: StackDesign, omega_rad_s: np.ndarray, transmitted_only: bool = False
) -> np.ndarray:
    """Two-part absorptance of sail plus emitter, neglecting interference between the parts.

    ``transmitted_only=False`` is model.md's ``A = A_S + (1 - R_S) a_E``. It
    assumes the sail's own absorptance A_S is small; where it is not (the
    Si3N4 sails absorb strongly near 11 um) it counts A_S twice and can exceed
    1 - R. ``transmitted_only=True`` gives the single-pass
    ``A = A_S + T_S a_E`` (T_S = 1 - R_S - A_S), which stays physical. The
    full transfer matrix of :func:`sail_with_emitter` includes the
    interference and is what the project uses.

    Parameters
    ----------
    sail : StackDesign
        The reflecting sail (R_S, A_S, T_S).
    emitter : StackDesign
        The emitter alone, freestanding (its absorptance a_E).
    omega_rad_s : numpy.ndarray
        Angular frequencies, rad/s.
    transmitted_only : bool
        Use T_S instead of 1 - R_S as the light reaching the emitter.
    """
    s = sail.spectrum_omega(omega_rad_s)
    e = emitter.spectrum_omega(omega_rad_s)
    reaching = s.T if transmitted_only else 1.0 - s.R
    return s.A + reaching * e.A
