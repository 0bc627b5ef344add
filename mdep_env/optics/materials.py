"""Optical materials: complex dispersive refractive indices with named sources.

Each :class:`Material` is a chain of index *pieces* (a dataset of the offline
refractiveindex.info database shipped by the ``refractiveindex`` package, a
published dispersion model, or a constant), joined deliberately: between two
consecutive pieces the complex index ``N = n + i k`` is blended over a stated
wavelength window with a C1 smooth step in ``ln(lambda)``, so ``N`` is
continuous and, outside the windows, equals the published values exactly.

Sign convention: fields go as ``exp(-i omega t)``, ``N = n + i k`` with
``k >= 0`` for an absorbing medium (the convention of ``tmm`` and of the
refractiveindex.info database).

The ``refractiveindex`` package returns NaN outside a *tabulated* dataset's
range, but it evaluates *formula* datasets (Malitson, Luke) anywhere, far
outside their validity. Every piece here therefore carries its own validity
range and refuses wavelengths outside it; a material refuses wavelengths
outside the union of its pieces.

Materials (see ``docs/optics.md`` for the discussion):

========  ===================================================  ================  ============
name      pieces (joins)                                       range             density
========  ===================================================  ================  ============
TiO2      Siefke et al. 2016 (ALD film, n and k)               0.12 - 125 um     4250 kg/m^3
Si3N4     Luke et al. 2015 (n; k = 0) | 4.5-5.5 um |           0.31 - 100 um     2400 kg/m^3
          Cataldo et al. 2012 (oscillator model, n and k)
SiO2      Malitson 1965 (n; k = 0) | 2.0-3.0 um |              0.21 - 125 um     2200 kg/m^3
          Franta et al. 2016 (n and k)
air-like  n = 1 (aerogel of air density)                       any               1.225 kg/m^3
========  ===================================================  ================  ============
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from mdep_env.core.constants import C_M_S

__all__ = [
    "IndexPiece",
    "DatabaseIndex",
    "CataldoSiNIndex",
    "ConstantIndex",
    "Material",
    "MATERIALS",
    "get_material",
    "indices",
    "material_names",
]


def _as_wavelength_nm(wavelength_nm: np.ndarray | float) -> np.ndarray:
    wl = np.asarray(wavelength_nm, dtype=float)
    if not np.all(np.isfinite(wl)) or np.any(wl <= 0):
        raise ValueError("wavelength_nm must be finite and > 0; allowed (0, inf) nm")
    return wl


@dataclass(frozen=True)
class IndexPiece:
    """One source of a complex refractive index, valid on a wavelength range.

    Attributes
    ----------
    label : str
        Short name, e.g. ``"Luke et al. 2015"``.
    citation : str
        Full reference (authors, title, journal, year, DOI).
    wavelength_min_nm, wavelength_max_nm : float
        Validity range of the source, nm.
    note : str
        What the data are (sample, what is measured, caveats).
    """

    label: str
    citation: str
    wavelength_min_nm: float
    wavelength_max_nm: float
    note: str = ""

    def covers(self, wavelength_nm: np.ndarray) -> np.ndarray:
        """Boolean mask: which wavelengths (nm) lie inside the validity range."""
        return (wavelength_nm >= self.wavelength_min_nm) & (wavelength_nm <= self.wavelength_max_nm)

    def index(self, wavelength_nm: np.ndarray | float) -> np.ndarray:
        """Complex index ``n + i k`` at ``wavelength_nm`` (nm); ValueError outside the range."""
        wl = _as_wavelength_nm(wavelength_nm)
        if not np.all(self.covers(wl)):
            raise ValueError(
                f"wavelength_nm outside the validity of {self.label}; allowed "
                f"[{self.wavelength_min_nm:g}, {self.wavelength_max_nm:g}] nm "
                f"(got [{wl.min():g}, {wl.max():g}] nm)"
            )
        return self._index(wl)

    def _index(self, wavelength_nm: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


@functools.cache
def _database_page(shelf: str, book: str, page: str):  # noqa: ANN202 - third-party type
    from refractiveindex import RefractiveIndexMaterial

    return RefractiveIndexMaterial(shelf, book, page)


@dataclass(frozen=True)
class DatabaseIndex(IndexPiece):
    """A page of the refractiveindex.info database (offline, via the ``refractiveindex`` package).

    Datasets without extinction data give ``k = 0`` (transparent region of the
    material, as stated by the source).
    """

    shelf: str = "main"
    book: str = ""
    page: str = ""

    def _index(self, wavelength_nm: np.ndarray) -> np.ndarray:
        from refractiveindex import NoExtinctionCoefficient

        mat = _database_page(self.shelf, self.book, self.page)
        flat = wavelength_nm.ravel()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            n = np.asarray(mat.get_refractive_index(flat), dtype=float)
            try:
                k = np.asarray(mat.get_extinction_coefficient(flat), dtype=float)
            except NoExtinctionCoefficient:
                k = np.zeros_like(n)
        out = (n + 1j * k).reshape(wavelength_nm.shape)
        if not np.all(np.isfinite(out)):
            raise ValueError(
                f"{self.label} ({self.shelf}/{self.book}/{self.page}) gave NaN inside its stated range; "
                f"allowed [{self.wavelength_min_nm:g}, {self.wavelength_max_nm:g}] nm"
            )
        return out


# Cataldo et al. 2012, Table 1: eps_j (eps_0 static ... eps_5 = eps_infinity), transverse
# frequencies nu_T,j and widths Gamma_j in THz (ordinary frequency), Gaussian-damping exponents alpha_j.
_CATALDO_EPS = np.array(
    [7.582, 6.754 + 0.3759j, 6.601 + 0.0041j, 5.430 + 0.1179j, 4.601 + 0.2073j, 4.562 + 0.0124j]
)
_CATALDO_NU_T_THZ = np.array([13.913, 15.053, 24.521, 26.440, 31.724])
_CATALDO_GAMMA_THZ = np.array([5.810, 6.436, 2.751, 3.482, 5.948])
_CATALDO_ALPHA = np.array([0.0001, 0.3427, 0.0006, 0.0002, 0.0080])


@dataclass(frozen=True)
class CataldoSiNIndex(IndexPiece):
    """Infrared permittivity of low-stress SiN (Cataldo et al. 2012), five modified Lorentz oscillators.

    ``eps(nu) = eps_inf + sum_j (eps_{j-1} - eps_j) nu_Tj^2 / (nu_Tj^2 - nu^2 - i nu Gamma'_j(nu))``
    with the frequency-dependent damping
    ``Gamma'_j(nu) = Gamma_j exp(-alpha_j ((nu_Tj^2 - nu^2) / (nu Gamma_j))^2)``.
    """

    def _index(self, wavelength_nm: np.ndarray) -> np.ndarray:
        nu = (C_M_S / (wavelength_nm * 1e-9) / 1e12)[..., None]  # THz
        nu_t, gam, alpha = _CATALDO_NU_T_THZ, _CATALDO_GAMMA_THZ, _CATALDO_ALPHA
        damping = gam * np.exp(-alpha * ((nu_t**2 - nu**2) / (nu * gam)) ** 2)
        strength = _CATALDO_EPS[:-1] - _CATALDO_EPS[1:]
        eps = _CATALDO_EPS[-1] + np.sum(strength * nu_t**2 / (nu_t**2 - nu**2 - 1j * nu * damping), axis=-1)
        return np.sqrt(eps)


@dataclass(frozen=True)
class ConstantIndex(IndexPiece):
    """A non-dispersive index ``n + i k`` (default: valid at every wavelength)."""

    n: float = 1.0
    k: float = 0.0
    wavelength_min_nm: float = 0.0
    wavelength_max_nm: float = float("inf")

    def _index(self, wavelength_nm: np.ndarray) -> np.ndarray:
        return np.full(wavelength_nm.shape, complex(self.n, self.k))


def _smoothstep(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


@dataclass(frozen=True)
class Material:
    """A material: a chain of index pieces joined over stated windows, plus a density.

    Attributes
    ----------
    name : str
        Name used in design files (``"TiO2"``, ``"Si3N4"``, ``"SiO2"``, ``"air-like"``).
    density_kg_m3 : float
        Mass density, kg/m^3 (for surface densities).
    density_source : str
        Where the density comes from.
    pieces : tuple of IndexPiece
        Ordered by wavelength.
    joins_nm : tuple of (float, float)
        ``len(pieces) - 1`` blend windows ``(lo, hi)`` in nm: below ``lo`` the
        lower piece, above ``hi`` the upper piece, in between a C1 smooth step
        in ``ln(lambda)`` from one to the other (both must be valid there).
    extra_k : float
        Constant extinction coefficient added at every wavelength (a modelling
        knob, e.g. the small in-band absorption of a real emitter film); 0 for
        the published data.
    """

    name: str
    density_kg_m3: float
    density_source: str
    pieces: tuple[IndexPiece, ...]
    joins_nm: tuple[tuple[float, float], ...] = ()
    extra_k: float = 0.0
    _cache: dict = field(default_factory=dict, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        if not self.pieces:
            raise ValueError("pieces must hold at least one IndexPiece")
        if len(self.joins_nm) != len(self.pieces) - 1:
            raise ValueError(f"joins_nm needs {len(self.pieces) - 1} windows, got {len(self.joins_nm)}")
        for (lo, hi), a, b in zip(self.joins_nm, self.pieces[:-1], self.pieces[1:], strict=True):
            if not (b.wavelength_min_nm <= lo < hi <= a.wavelength_max_nm):
                raise ValueError(
                    f"join window [{lo}, {hi}] nm of {self.name} must lie where both {a.label} and "
                    f"{b.label} are valid: allowed [{b.wavelength_min_nm:g}, {a.wavelength_max_nm:g}] nm"
                )
        if not (np.isfinite(self.density_kg_m3) and self.density_kg_m3 > 0):
            raise ValueError(f"density_kg_m3 = {self.density_kg_m3!r}; allowed (0, inf) kg/m^3")
        if not (np.isfinite(self.extra_k) and self.extra_k >= 0):
            raise ValueError(f"extra_k = {self.extra_k!r}; allowed [0, inf)")

    @property
    def wavelength_range_nm(self) -> tuple[float, float]:
        """Wavelength range (nm) over which the material is defined."""
        return self.pieces[0].wavelength_min_nm, self.pieces[-1].wavelength_max_nm

    @property
    def sources(self) -> str:
        """Human-readable list of the sources and their join windows."""
        parts = [
            f"{p.label} [{p.wavelength_min_nm / 1e3:g}-{p.wavelength_max_nm / 1e3:g} um]" for p in self.pieces
        ]
        out = parts[0]
        for (lo, hi), part in zip(self.joins_nm, parts[1:], strict=True):
            out += f" | blend {lo / 1e3:g}-{hi / 1e3:g} um | {part}"
        return out

    def with_extra_k(self, extra_k: float) -> Material:
        """The same material with a constant extinction ``extra_k`` added everywhere."""
        if extra_k == self.extra_k:
            return self
        return Material(
            self.name, self.density_kg_m3, self.density_source, self.pieces, self.joins_nm, extra_k
        )

    def refractive_index(self, wavelength_nm: np.ndarray | float) -> np.ndarray:
        """Complex refractive index ``n + i k`` (``k >= 0``) at vacuum wavelength ``wavelength_nm``.

        Parameters
        ----------
        wavelength_nm : array_like
            Vacuum wavelengths, nm, inside :attr:`wavelength_range_nm`.

        Returns
        -------
        numpy.ndarray
            Complex array of the shape of ``wavelength_nm``.

        Raises
        ------
        ValueError
            If a wavelength lies outside the material's range.
        """
        wl = _as_wavelength_nm(wavelength_nm)
        lo, hi = self.wavelength_range_nm
        if wl.size and (wl.min() < lo or wl.max() > hi):
            raise ValueError(
                f"wavelength_nm outside the data of {self.name}; allowed [{lo:g}, {hi:g}] nm "
                f"(got [{wl.min():g}, {wl.max():g}] nm)"
            )
        key = (wl.shape, wl.tobytes())
        cached = self._cache.get(key)
        if cached is not None:
            return cached.copy()
        out = self._evaluate(wl)
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[key] = out
        return out.copy()

    def _evaluate(self, wl: np.ndarray) -> np.ndarray:
        out = np.empty(wl.shape, dtype=complex)
        # "pure" region of piece i: from the top of the window below it to the bottom of the one above
        for i, piece in enumerate(self.pieces):
            start = self.joins_nm[i - 1][1] if i > 0 else -np.inf
            stop = self.joins_nm[i][0] if i < len(self.joins_nm) else np.inf
            sel = (wl >= start) & (wl <= stop)
            if np.any(sel):
                out[sel] = piece.index(wl[sel])
        for (lo, hi), a, b in zip(self.joins_nm, self.pieces[:-1], self.pieces[1:], strict=True):
            sel = (wl > lo) & (wl < hi)
            if np.any(sel):
                x = wl[sel]
                w = _smoothstep(np.log(x / lo) / np.log(hi / lo))
                out[sel] = (1.0 - w) * a.index(x) + w * b.index(x)
        if self.extra_k:
            out = out + 1j * self.extra_k
        return out


_SIEFKE = DatabaseIndex(
    label="Siefke et al. 2016",
    citation=(
        "T. Siefke, S. Kroker, K. Pfeiffer, O. Puffky, K. Dietrich, D. Franta, I. Ohlidal, A. Szeghalmi, "
        "E.-B. Kley, A. Tuennermann, 'Materials pushing the application limits of wire grid polarizers "
        "further into the deep ultraviolet spectral range', Adv. Opt. Mater. 4, 1780-1786 (2016), "
        "doi:10.1002/adom.201600250"
    ),
    wavelength_min_nm=120.181141,
    wavelength_max_nm=125122.7623,
    note="350 nm ALD TiO2 film; ellipsometry + spectrophotometry, n and k from 0.12 to 125 um",
    book="TiO2",
    page="Siefke",
)

_LUKE = DatabaseIndex(
    label="Luke et al. 2015",
    citation=(
        "K. Luke, Y. Okawachi, M. R. E. Lamont, A. L. Gaeta, M. Lipson, 'Broadband mid-infrared frequency "
        "comb generation in a Si3N4 microresonator', Opt. Lett. 40, 4823-4826 (2015), "
        "doi:10.1364/OL.40.004823"
    ),
    wavelength_min_nm=310.0,
    wavelength_max_nm=5504.0,
    note="LPCVD stoichiometric Si3N4, Sellmeier formula for n, 0.31-5.504 um; no k (k = 0)",
    book="Si3N4",
    page="Luke",
)

_CATALDO = CataldoSiNIndex(
    label="Cataldo et al. 2012",
    citation=(
        "G. Cataldo, J. A. Beall, H.-M. Cho, B. McAndrew, M. D. Niemack, E. J. Wollack, 'Infrared "
        "dielectric properties of low-stress silicon nitride', Opt. Lett. 37, 4200-4202 (2012), "
        "doi:10.1364/OL.37.004200"
    ),
    wavelength_min_nm=4500.0,
    wavelength_max_nm=100_000.0,
    note=(
        "low-stress LPCVD SiN, five-oscillator fit to mid- and far-IR transmittance (Table 1 of the paper); "
        "range as used here: its constant Im(eps_inf) = 0.0124 is a fit background that would put "
        "k ~ 3e-3 into the near infrared, so the model is used only from 4.5 um up"
    ),
)

_MALITSON = DatabaseIndex(
    label="Malitson 1965",
    citation=(
        "I. H. Malitson, 'Interspecimen comparison of the refractive index of fused silica', "
        "J. Opt. Soc. Am. 55, 1205-1208 (1965), doi:10.1364/JOSA.55.001205"
    ),
    wavelength_min_nm=210.0,
    wavelength_max_nm=6700.0,
    note="fused silica at 20 C, Sellmeier formula for n, 0.21-6.7 um; no k (k = 0)",
    book="SiO2",
    page="Malitson",
)

_FRANTA_SIO2 = DatabaseIndex(
    label="Franta et al. 2016",
    citation=(
        "D. Franta, D. Necas, I. Ohlidal, A. Giglia, 'Optical characterization of SiO2 thin films using "
        "universal dispersion model over wide spectral range', Proc. SPIE 9890, 989014 (2016), "
        "doi:10.1117/12.2227580"
    ),
    wavelength_min_nm=24.797,
    wavelength_max_nm=125141.0,
    note="fused silica plate, n and k from 0.025 to 125 um (universal dispersion model)",
    book="SiO2",
    page="Franta",
)

_AIR_LIKE = ConstantIndex(
    label="air-like aerogel (n = 1)",
    citation="model.md section 5: an 'air-like' aerogel layer of index 1 and the density of air",
    note="index exactly 1, no absorption",
    n=1.0,
    k=0.0,
)

MATERIALS: dict[str, Material] = {
    "TiO2": Material(
        "TiO2",
        4250.0,
        "4.25 g/cm^3, the bulk density of rutile (model.md's value; reproduces the seed's M_S1 surface "
        "density; the optical data are of an ALD film, see docs/optics.md)",
        (_SIEFKE,),
    ),
    "Si3N4": Material(
        "Si3N4",
        2400.0,
        "Si3N4 film density 2.40 g/cm^3 (model.md; reproduces the seed's M_S2 and M_S3 surface densities)",
        (_LUKE, _CATALDO),
        ((4500.0, 5500.0),),
    ),
    "SiO2": Material(
        "SiO2",
        2200.0,
        "fused silica density 2.20 g/cm^3",
        (_MALITSON, _FRANTA_SIO2),
        ((2000.0, 3000.0),),
    ),
    "air-like": Material(
        "air-like",
        1.225,
        "density of air at sea level, 1.225 kg/m^3 (model.md section 5)",
        (_AIR_LIKE,),
    ),
}
"""The project's materials by name."""


def material_names() -> list[str]:
    """Names accepted by :func:`get_material`."""
    return list(MATERIALS)


def get_material(name: str, extra_k: float = 0.0) -> Material:
    """The material called ``name`` (optionally with a constant extinction ``extra_k`` added).

    Raises
    ------
    ValueError
        If ``name`` is not one of :func:`material_names`.
    """
    try:
        mat = MATERIALS[name]
    except KeyError:
        raise ValueError(f"material = {name!r} is unknown; allowed {material_names()}") from None
    return mat.with_extra_k(float(extra_k))


def indices(
    names: Sequence[str], wavelength_nm: np.ndarray, extra_k: Sequence[float] | None = None
) -> np.ndarray:
    """Complex indices of several materials, shape ``(len(names),) + wavelength_nm.shape``."""
    wl = _as_wavelength_nm(wavelength_nm)
    ks = list(extra_k) if extra_k is not None else [0.0] * len(names)
    if len(ks) != len(names):
        raise ValueError("extra_k must have one value per material name")
    table: dict[tuple[str, float], np.ndarray] = {}
    rows = []
    for name, k in zip(names, ks, strict=True):
        key = (name, float(k))
        if key not in table:
            table[key] = get_material(name, k).refractive_index(wl)
        rows.append(table[key])
    return np.stack(rows) if rows else np.empty((0,) + wl.shape, complex)
