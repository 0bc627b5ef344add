"""Thermal physics of the sail: Planck emission, emitted and absorbed power, equilibrium temperature.

Implements model.md section 6. The sail is a flat plate of area ``A`` (one face)
emitting from both faces with a hemispherical spectral emissivity eps(omega); in
instantaneous equilibrium its temperature T solves

    P_abs + P_emit(T_bg) = P_emit(T),
    P_emit(T) = 2 A pi integral_0^inf eps(omega) B_omega(T) d omega,

with B_omega the Planck spectral radiance per unit angular frequency. The
background term P_emit(T_bg) is the power the sail absorbs from a black-body
bath at T_bg (Kirchhoff: it absorbs with the same eps it emits with), so that
zero absorbed laser power gives T = T_bg exactly. Default T_bg = 3 K
(:data:`T_BACKGROUND_K`, the cosmic background rounded up); it changes T by
less than 1e-6 relative above 60 K.

Layers
------
* :func:`planck_radiance_omega` - B_omega(T), vectorised.
* :class:`EmissivitySpectrum` - eps(omega) as a piecewise-linear function with
  optional steps (covers constant, band and tabulated spectra), and
  :func:`emitted_power_W`, integrated *exactly* for piecewise-constant parts
  (closed-form incomplete Bose integrals) and by composite 4-point
  Gauss-Legendre (panels <= 0.5 in x = hbar omega / k_B T) on sloped parts.
* :class:`EmissionModel` - the accurate path: P_emit(T), dP_emit/dT and the
  equilibrium temperature by root finding on the exact integral.
* :class:`ThermalTable` + :func:`temperature_from_table` - the fast path: a
  cubic-Hermite table of ln T against ln P_emit on a uniform ln P grid,
  evaluated by a numba kernel callable from other ``@njit`` code (~30 ns).
* :func:`absorbed_power_W` - P_abs = D^(k-1) sum_i A(omega'_i) P_i (k = 2
  "einstein", k = 1 "seed").

The sail thermal models built on these (the seed's band model, a multilayer design) are
:mod:`mdep_env.physics.thermal.sail_models`; :mod:`mdep_env.physics.thermal` re-exports both modules.

See docs/thermal.md for the numbers chosen and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numba
import numpy as np

from mdep_env.core.constants import C_M_S, HBAR_J_S, K_B_J_K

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
]

# --------------------------------------------------------------------------- constants

T_BACKGROUND_K: float = 3.0
"""Default background (bath) temperature, K: the 2.7255 K cosmic background, rounded up."""

T_TABLE_MAX_K: float = 5000.0
"""Default upper end of the fast temperature table, K."""

CONVENTIONS: dict[str, int] = {"einstein": 2, "seed": 1}
"""Power-exponent k of each reflection/absorption convention (model.md sections 3 and 6)."""

_PLANCK_C: float = K_B_J_K**4 / (4.0 * math.pi**2 * C_M_S**2 * HBAR_J_S**3)
"""pi B_omega d omega = _PLANCK_C T^4 x^3/(e^x - 1) dx, W m^-2 K^-4."""

_Z3: float = math.pi**4 / 15.0
"""integral_0^inf x^3 / (e^x - 1) dx."""

_X_SWITCH: float = 2.0  # lower (Bernoulli) series below, upper (exponential) series above
_X_CUT: float = 80.0  # sloped pieces beyond this x carry < 1e-29 of the total: skipped
_GL_PANEL: float = 0.5  # max panel width in x for the Gauss-Legendre pieces
_GL_X = np.array([-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526])
_GL_W = np.array([0.3478548451374638, 0.6521451548625461, 0.6521451548625461, 0.3478548451374638])


def _bernoulli_over_factorial(n: int) -> np.ndarray:
    """B_m / m! for m = 0..n, exact (rationals) then rounded: sum_k B_k / (k! (m + 1 - k)!) = 0 for m >= 1."""
    a = [Fraction(1)]
    for m in range(1, n + 1):
        a.append(-sum(a[k] / math.factorial(m + 1 - k) for k in range(m)))
    return np.array([float(x) for x in a])


# x/(e^x - 1) = sum_m B_m x^m / m!  (B_1 = -1/2); terms to m = 40 reach 1e-20 at x = 2.
# Computed here, not with scipy.special (importing it costs ~0.2 s at start-up).
_BERN = _bernoulli_over_factorial(40)


def omega_laser_rad_s(wavelength_m: float = 1064e-9) -> float:
    """Angular frequency 2 pi c / lambda of a laser of vacuum wavelength ``wavelength_m``, rad/s."""
    wavelength_m = float(wavelength_m)
    if not (math.isfinite(wavelength_m) and wavelength_m > 0.0):
        raise ValueError(f"wavelength_m = {wavelength_m!r} is out of range; allowed (0, inf)")
    return 2.0 * math.pi * C_M_S / wavelength_m


# --------------------------------------------------------------------------- validation helpers


def _positive(name: str, value: float, *, allow_zero: bool = False, upper: float = math.inf) -> float:
    value = float(value)
    ok = math.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0) and value <= upper
    if not ok:
        lo = "[0" if allow_zero else "(0"
        hi = "inf)" if upper == math.inf else f"{upper:g}]"
        raise ValueError(f"{name} = {value!r} is out of range; allowed {lo}, {hi}")
    return value


def check_fraction(name: str, value: float) -> float:
    """``value`` as a float in [0, 1], or a ValueError naming ``name`` and the range."""
    value = float(value)
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise ValueError(f"{name} = {value!r} is out of range; allowed [0, 1]")
    return value


# --------------------------------------------------------------------------- Planck radiance


def planck_radiance_omega(omega_rad_s: np.ndarray | float, temperature_K: np.ndarray | float) -> np.ndarray:
    """Planck spectral radiance per unit angular frequency.

    B_omega(T) = hbar omega^3 / (4 pi^3 c^2 (exp(hbar omega / k_B T) - 1)),
    so that integral_0^inf pi B_omega d omega = sigma_SB T^4.

    Parameters
    ----------
    omega_rad_s : array_like
        Angular frequency, rad/s, >= 0.
    temperature_K : array_like
        Temperature, K, >= 0 (broadcast against ``omega_rad_s``).

    Returns
    -------
    numpy.ndarray
        Radiance, W m^-2 sr^-1 (rad/s)^-1. Zero at omega = 0 or T = 0.
    """
    w = np.asarray(omega_rad_s, dtype=float)
    t = np.asarray(temperature_K, dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w < 0):
        raise ValueError("omega_rad_s is out of range; allowed finite values >= 0")
    if np.any(~np.isfinite(t)) or np.any(t < 0):
        raise ValueError("temperature_K is out of range; allowed finite values >= 0")
    w, t = np.broadcast_arrays(w, t)
    out = np.zeros(w.shape)
    m = (w > 0) & (t > 0)
    x = HBAR_J_S * w[m] / (K_B_J_K * t[m])
    with np.errstate(over="ignore"):
        out[m] = HBAR_J_S * w[m] ** 3 / (4.0 * math.pi**3 * C_M_S**2 * np.expm1(x))
    return out


# --------------------------------------------------------------------------- compiled integrals


@numba.njit(cache=True)
def _bose3(x: float) -> tuple[float, float]:
    """Lower and upper incomplete integrals of t^3/(e^t - 1): (int_0^x, int_x^inf)."""
    if x <= 0.0:
        return 0.0, _Z3
    if x < _X_SWITCH:
        s = 0.0
        xm = 1.0
        for m in range(41):
            c = _BERN[m]
            if c != 0.0:
                s += c * xm / (m + 3.0)
            xm *= x
        lo = s * x * x * x
        return lo, _Z3 - lo
    up = 0.0
    e1 = math.exp(-x)
    ek = e1
    k = 1
    while True:
        y = k * x
        k2 = float(k) * k
        up += ek * (6.0 + y * (6.0 + y * (3.0 + y))) / (k2 * k2)
        k += 1
        if k * x > 50.0:
            break
        ek *= e1
    return _Z3 - up, up


@numba.njit(cache=True)
def _b4(x: float) -> float:
    """x^4 / (e^x - 1), 0 at x = 0 and x = inf."""
    if x <= 0.0:
        return 0.0
    return x**4 / math.expm1(x)


@numba.njit(cache=True)
def _emission_sums(knots_w: np.ndarray, knots_eps: np.ndarray, x_per_omega: float) -> tuple[float, float]:
    """S0 = int eps(x) x^3/(e^x-1) dx and S1 = int eps(x) x^4 e^x/(e^x-1)^2 dx over x in [0, inf).

    ``eps`` is the piecewise-linear spectrum on ``knots_w`` (held at its end
    values outside), mapped to x = omega * x_per_omega.
    """
    n = knots_w.shape[0]
    s0 = 0.0
    s1 = 0.0
    # first piece [0, x_0]: constant eps_0
    xa = knots_w[0] * x_per_omega
    lo, up = _bose3(xa)
    s0 += knots_eps[0] * lo
    s1 += knots_eps[0] * (4.0 * lo - _b4(xa))
    lo_a, up_a = lo, up
    for j in range(n - 1):
        xb = knots_w[j + 1] * x_per_omega
        ea = knots_eps[j]
        eb = knots_eps[j + 1]
        lo_b, up_b = _bose3(xb)
        if xb > xa:
            if ea == eb:  # constant piece: closed form
                if ea != 0.0:
                    di = (up_a - up_b) if xa >= _X_SWITCH else (lo_b - lo_a)
                    s0 += ea * di
                    s1 += ea * (4.0 * di - (_b4(xb) - _b4(xa)))
            elif xa < _X_CUT:  # sloped piece: composite Gauss-Legendre
                xe = xb if xb < _X_CUT else _X_CUT
                slope = (eb - ea) / (xb - xa)
                npan = int(math.ceil((xe - xa) / _GL_PANEL))
                if npan < 1:
                    npan = 1
                h = (xe - xa) / npan
                for p in range(npan):
                    mid = xa + (p + 0.5) * h
                    for q in range(4):
                        x = mid + 0.5 * h * _GL_X[q]
                        em1 = math.expm1(x)
                        f0 = x * x * x / em1
                        f1 = f0 * x / (-math.expm1(-x))
                        wq = 0.5 * h * _GL_W[q] * (ea + slope * (x - xa))
                        s0 += wq * f0
                        s1 += wq * f1
        xa = xb
        lo_a, up_a = lo_b, up_b
    # last piece [x_last, inf): constant eps_last
    s0 += knots_eps[n - 1] * up_a
    s1 += knots_eps[n - 1] * (4.0 * up_a + _b4(xa))
    return s0, s1


@numba.njit(cache=True)
def _power_and_derivative(
    knots_w: np.ndarray, knots_eps: np.ndarray, area_m2: float, temperatures_K: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """P_emit(T) (W) and dP_emit/dT (W/K), both faces, at each temperature."""
    m = temperatures_K.shape[0]
    p = np.zeros(m)
    dp = np.zeros(m)
    for i in range(m):
        t = temperatures_K[i]
        if t > 0.0:
            s0, s1 = _emission_sums(knots_w, knots_eps, HBAR_J_S / (K_B_J_K * t))
            p[i] = 2.0 * area_m2 * _PLANCK_C * t**4 * s0
            dp[i] = 2.0 * area_m2 * _PLANCK_C * t**3 * s1
    return p, dp


# --------------------------------------------------------------------------- emissivity spectrum


@dataclass(frozen=True, eq=False)
class EmissivitySpectrum:
    """Hemispherical spectral emissivity eps(omega), piecewise linear in omega.

    ``eps`` is linear between consecutive knots and held at the first / last
    value below / above the knot range. A knot may be repeated once to make a
    step: at a repeated knot omega_k, eps jumps from the first to the second
    value (the second applies at omega_k itself). Build with
    :meth:`constant`, :meth:`band` or :meth:`tabulated`.

    Parameters
    ----------
    omega_rad_s : array
        Knots, rad/s, > 0, non-decreasing, no value more than twice.
    emissivity : array
        eps at the knots, each in [0, 1]; some value must be > 0.
    name : str
        Label for reports.
    """

    omega_rad_s: np.ndarray
    emissivity: np.ndarray
    name: str = "emissivity"

    def __post_init__(self) -> None:
        w = np.ascontiguousarray(np.asarray(self.omega_rad_s, dtype=float).ravel())
        e = np.ascontiguousarray(np.asarray(self.emissivity, dtype=float).ravel())
        if w.size < 1 or e.shape != w.shape:
            raise ValueError("omega_rad_s and emissivity must be 1-D arrays of one length >= 1")
        if np.any(~np.isfinite(w)) or np.any(w <= 0):
            raise ValueError("omega_rad_s is out of range; allowed finite values > 0 (rad/s)")
        d = np.diff(w)
        if np.any(d < 0):
            raise ValueError("omega_rad_s must be non-decreasing")
        if np.any((d[:-1] == 0) & (d[1:] == 0)):
            raise ValueError("omega_rad_s repeats a knot more than twice; allowed at most twice (a step)")
        if np.any(~np.isfinite(e)) or np.any(e < 0) or np.any(e > 1):
            raise ValueError("emissivity is out of range; allowed [0, 1]")
        if not np.any(e > 0):
            raise ValueError("emissivity is zero everywhere; allowed: some value > 0")
        w.setflags(write=False)
        e.setflags(write=False)
        object.__setattr__(self, "omega_rad_s", w)
        object.__setattr__(self, "emissivity", e)

    @classmethod
    def constant(cls, emissivity: float, name: str = "grey") -> EmissivitySpectrum:
        """Grey body: eps(omega) = ``emissivity`` for all omega."""
        check_fraction("emissivity", emissivity)
        return cls(np.array([1.0]), np.array([float(emissivity)]), name)

    @classmethod
    def band(cls, edges_rad_s: np.ndarray, values: np.ndarray, name: str = "band") -> EmissivitySpectrum:
        """Piecewise-constant spectrum: ``values[i]`` on [edges[i-1], edges[i]).

        ``values`` has one more entry than ``edges`` (values[0] below the first
        edge, values[-1] from the last edge on). Edges strictly increasing, > 0.
        """
        edges = np.asarray(edges_rad_s, dtype=float).ravel()
        vals = np.asarray(values, dtype=float).ravel()
        if edges.size < 1 or vals.size != edges.size + 1:
            raise ValueError("band needs len(values) == len(edges_rad_s) + 1 and at least one edge")
        if np.any(np.diff(edges) <= 0):
            raise ValueError("edges_rad_s must be strictly increasing")
        return cls(np.repeat(edges, 2), np.concatenate([vals[:1], np.repeat(vals[1:-1], 2), vals[-1:]]), name)

    @classmethod
    def tabulated(
        cls, omega_rad_s: np.ndarray, emissivity: np.ndarray, name: str = "tabulated"
    ) -> EmissivitySpectrum:
        """Sampled spectrum (e.g. from :mod:`mdep_env.optics`), linear between samples.

        Values within 1e-12 outside [0, 1] (round-off of R + A + T = 1) are clipped.
        """
        e = np.asarray(emissivity, dtype=float)
        if np.any((e < -1e-12) | (e > 1 + 1e-12)):
            raise ValueError("emissivity is out of range; allowed [0, 1]")
        return cls(np.asarray(omega_rad_s, dtype=float), np.clip(e, 0.0, 1.0), name)

    def __call__(self, omega_rad_s: np.ndarray | float) -> np.ndarray:
        """eps at ``omega_rad_s`` (vectorised; the upper value at a step)."""
        w = np.asarray(omega_rad_s, dtype=float)
        kw, ke = self.omega_rad_s, self.emissivity
        j = np.searchsorted(kw, w, side="right") - 1
        out = np.empty(w.shape)
        below = j < 0
        above = j >= kw.size - 1
        mid = ~below & ~above
        out[below] = ke[0]
        out[above] = ke[-1]
        jm = j[mid]
        f = (w[mid] - kw[jm]) / (kw[jm + 1] - kw[jm])
        out[mid] = ke[jm] + f * (ke[jm + 1] - ke[jm])
        return out

    def effective_emissivity(self, temperature_K: float) -> float:
        """Total hemispherical emissivity P_emit(T) / (2 A sigma T^4), dimensionless."""
        t = _positive("temperature_K", temperature_K)
        s0, _ = _emission_sums(self.omega_rad_s, self.emissivity, HBAR_J_S / (K_B_J_K * t))
        return s0 / _Z3


def as_emissivity(
    spec: EmissivitySpectrum | float | tuple[np.ndarray, np.ndarray],
) -> EmissivitySpectrum:
    """Coerce an emissivity given as a spectrum, a constant, or ``(omega_rad_s, eps)`` arrays."""
    if isinstance(spec, EmissivitySpectrum):
        return spec
    if isinstance(spec, (int, float, np.floating, np.integer)):
        return EmissivitySpectrum.constant(float(spec))
    if isinstance(spec, tuple) and len(spec) == 2:
        return EmissivitySpectrum.tabulated(spec[0], spec[1])
    raise ValueError(
        f"emissivity of type {type(spec).__name__} not understood; allowed EmissivitySpectrum, "
        "a float in [0, 1], or a tuple (omega_rad_s, eps)"
    )


def emitted_power_W(
    temperature_K: np.ndarray | float,
    area_m2: float,
    emissivity: EmissivitySpectrum | float | tuple[np.ndarray, np.ndarray] = 1.0,
) -> np.ndarray:
    """Hemispherical power emitted by both faces of a flat sail.

    P_emit(T) = 2 A pi integral_0^inf eps(omega) B_omega(T) d omega
    (= 2 A eps sigma_SB T^4 for a grey body).

    Parameters
    ----------
    temperature_K : array_like
        Temperature, K, >= 0.
    area_m2 : float
        Area of one face, m^2, > 0.
    emissivity : EmissivitySpectrum, float or (omega_rad_s, eps)
        Spectral emissivity.

    Returns
    -------
    numpy.ndarray
        Emitted power, W (shape of ``temperature_K``).
    """
    return EmissionModel(area_m2, emissivity, 0.0).emitted_power_W(temperature_K)


# --------------------------------------------------------------------------- accurate path


@dataclass(frozen=True, eq=False)
class EmissionModel:
    """Accurate thermal balance of a two-faced flat sail.

    Parameters
    ----------
    area_m2 : float
        Area of one face, m^2 (the disc pi d_S^2 / 4), > 0.
    emissivity : EmissivitySpectrum, float or (omega_rad_s, eps)
        Spectral emissivity (coerced with :func:`as_emissivity`).
    background_temperature_K : float
        Bath temperature T_bg, K, >= 0 (default 3 K). The sail absorbs
        P_emit(T_bg) from it, so zero laser power gives T = T_bg.
    """

    area_m2: float
    emissivity: EmissivitySpectrum | float | tuple[np.ndarray, np.ndarray] = 1.0
    background_temperature_K: float = T_BACKGROUND_K

    def __post_init__(self) -> None:
        object.__setattr__(self, "area_m2", _positive("area_m2", self.area_m2))
        object.__setattr__(self, "emissivity", as_emissivity(self.emissivity))
        object.__setattr__(
            self,
            "background_temperature_K",
            _positive("background_temperature_K", self.background_temperature_K, allow_zero=True, upper=1e5),
        )

    @property
    def spectrum(self) -> EmissivitySpectrum:
        """The emissivity as an :class:`EmissivitySpectrum`."""
        assert isinstance(self.emissivity, EmissivitySpectrum)
        return self.emissivity

    def _power_and_derivative(self, temperature_K: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(temperature_K, dtype=float)
        if np.any(~np.isfinite(t)) or np.any(t < 0):
            raise ValueError("temperature_K is out of range; allowed finite values >= 0")
        sp = self.spectrum
        p, dp = _power_and_derivative(
            sp.omega_rad_s, sp.emissivity, self.area_m2, np.ascontiguousarray(t.ravel())
        )
        return p.reshape(t.shape), dp.reshape(t.shape)

    def emitted_power_W(self, temperature_K: np.ndarray | float) -> np.ndarray:
        """P_emit(T) from both faces, W."""
        return self._power_and_derivative(temperature_K)[0]

    def emitted_power_derivative_W_K(self, temperature_K: np.ndarray | float) -> np.ndarray:
        """dP_emit/dT, W/K (exact: the Planck derivative integrated like P_emit)."""
        return self._power_and_derivative(temperature_K)[1]

    @property
    def background_power_W(self) -> float:
        """P_emit(T_bg), W: the power absorbed from the bath."""
        return float(self.emitted_power_W(self.background_temperature_K))

    def equilibrium_temperature_K(self, p_abs_W: np.ndarray | float) -> np.ndarray:
        """Equilibrium temperature solving P_abs + P_emit(T_bg) = P_emit(T) (accurate path).

        Brent's method on ln T with the exact integral; relative accuracy ~1e-14.

        Parameters
        ----------
        p_abs_W : array_like
            Absorbed power (sail frame), W, >= 0.

        Returns
        -------
        numpy.ndarray
            Temperature, K (shape of ``p_abs_W``).
        """
        from scipy.optimize import brentq  # here: scipy.optimize costs ~0.3 s to import
        p = np.asarray(p_abs_W, dtype=float)
        if np.any(~np.isfinite(p)) or np.any(p < 0):
            raise ValueError("p_abs_W is out of range; allowed finite values >= 0")
        sp = self.spectrum
        kw, ke, area = sp.omega_rad_s, sp.emissivity, self.area_m2
        t_bg = self.background_temperature_K
        p_bg = self.background_power_W
        out = np.empty(p.shape)
        flat = out.reshape(-1)
        for i, pa in enumerate(p.ravel()):
            if pa == 0.0:
                flat[i] = t_bg
                continue
            target = pa + p_bg

            def f(ln_t: float, target: float = target) -> float:
                pw, _ = _power_and_derivative(kw, ke, area, np.array([math.exp(ln_t)]))
                return pw[0] - target

            # eps <= 1 bounds T from below (grey bound, lowered a little); expand upward
            t_lo = max(t_bg, (target / (2.0 * area * _PLANCK_C * _Z3)) ** 0.25)
            lo = math.log(t_lo) - 1e-3
            hi = lo + 0.5
            while f(hi) < 0.0:
                hi += 0.5
                if hi > math.log(1e8):
                    raise ValueError(f"p_abs_W = {pa!r} needs T > 1e8 K; allowed powers below that")
            flat[i] = math.exp(brentq(f, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200))
        return out

    def table(self, max_temperature_K: float = T_TABLE_MAX_K, intervals: int = 2048) -> ThermalTable:
        """The fast-path :class:`ThermalTable` of this model."""
        return ThermalTable(
            self.area_m2, self.spectrum, self.background_temperature_K, max_temperature_K, intervals
        )


# --------------------------------------------------------------------------- fast path


@numba.njit(cache=True, inline="always")
def temperature_from_table(p_abs_W: float, params: np.ndarray, coeffs: np.ndarray) -> float:
    """Equilibrium temperature (K) from absorbed power (W) by table lookup (fast path).

    Callable from other ``@njit`` code. ``params`` and ``coeffs`` come from
    :meth:`ThermalTable.kernel_arrays`. Cubic Hermite in ln T against
    ln(P_abs + P_emit(T_bg)) on a uniform grid; relative error below 1e-8 for
    T_bg <= T <= T_max (checked at build). Above T_max, linear extrapolation
    in log-log with the end slope. ``p_abs_W <= 0`` gives T_bg; NaN gives NaN.

    Parameters
    ----------
    p_abs_W : float
        Absorbed power in the sail frame, W.
    params : numpy.ndarray
        ``[P_emit(T_bg), ln P_0, 1/h, n, T_bg, ln T_max, slope_end * h, 0]``.
    coeffs : numpy.ndarray
        Shape ``(n, 4)``: ln T = c0 + t (c1 + t (c2 + t c3)) on interval j, t in [0, 1).
    """
    if not (p_abs_W > 0.0):
        if p_abs_W != p_abs_W:
            return p_abs_W
        return params[4]
    u = (math.log(p_abs_W + params[0]) - params[1]) * params[2]
    n = coeffs.shape[0]
    if u >= n:
        return math.exp(params[5] + params[6] * (u - n))
    if u < 0.0:
        u = 0.0
    j = int(u)
    t = u - j
    return math.exp(coeffs[j, 0] + t * (coeffs[j, 1] + t * (coeffs[j, 2] + t * coeffs[j, 3])))


@numba.njit(cache=True)
def temperatures_from_table(p_abs_W: np.ndarray, params: np.ndarray, coeffs: np.ndarray) -> np.ndarray:
    """:func:`temperature_from_table` over a 1-D array of powers."""
    out = np.empty(p_abs_W.shape[0])
    for i in range(p_abs_W.shape[0]):
        out[i] = temperature_from_table(p_abs_W[i], params, coeffs)
    return out


@dataclass(frozen=True, eq=False)
class ThermalKernel:
    """The fast temperature table in the form the compiled kernel evaluates.

    Attributes
    ----------
    params : numpy.ndarray
        Shape ``(8,)``, see :func:`temperature_from_table`.
    coeffs : numpy.ndarray
        Shape ``(n, 4)``, C-contiguous float64.
    """

    params: np.ndarray
    coeffs: np.ndarray


def _hermite(x0, x1, y0, y1, m0, m1, x):
    """Cubic Hermite value and derivative at ``x`` on [x0, x1] (vectorised)."""
    h = x1 - x0
    t = (x - x0) / h
    t2, t3 = t * t, t * t * t
    y = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * h * m0 + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * h * m1
    dy = (
        (6 * t2 - 6 * t) * y0
        + (3 * t2 - 4 * t + 1) * h * m0
        + (-6 * t2 + 6 * t) * y1
        + (3 * t2 - 2 * t) * h * m1
    ) / h
    return y, dy


@dataclass(frozen=True, eq=False)
class ThermalTable:
    """Fast equilibrium temperature T(P_abs): a precomputed monotone table.

    Built once from the exact emission integral: P_emit and dP_emit/dT on a
    uniform ln T grid give exact Hermite data for ln T(ln P); these are
    resampled onto a uniform ln P grid of ``intervals`` cubic pieces so the
    kernel needs one log, one exp and a Horner step. The end-to-end error is
    measured at build (``max_rel_error``, against the exact P_emit at the
    midpoints of the ln T grid); the grids are doubled until it is below 1e-8.

    Parameters
    ----------
    area_m2 : float
        Area of one face, m^2, > 0.
    emissivity : EmissivitySpectrum, float or (omega_rad_s, eps)
        Spectral emissivity.
    background_temperature_K : float
        T_bg, K, in (0, max_temperature_K) (default 3 K).
    max_temperature_K : float
        Upper end of the table, K, <= 1e5 (default 5000 K); beyond it the
        kernel extrapolates.
    intervals : int
        Requested number of cubic pieces of the kernel table, in [64, 2**20] (default 2048);
        doubled at build if needed to meet the 1e-8 check (the kernel's ``coeffs.shape[0]``).
    """

    area_m2: float
    emissivity: EmissivitySpectrum | float | tuple[np.ndarray, np.ndarray] = 1.0
    background_temperature_K: float = T_BACKGROUND_K
    max_temperature_K: float = T_TABLE_MAX_K
    intervals: int = 2048
    model: EmissionModel = field(init=False, repr=False, compare=False)
    max_rel_error: float = field(init=False, repr=False, compare=False)
    _kernel: ThermalKernel = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        t_bg = _positive("background_temperature_K", self.background_temperature_K, upper=1e5)
        t_max = _positive("max_temperature_K", self.max_temperature_K, upper=1e5)
        if not t_max > t_bg * (1.0 + 1e-6):
            raise ValueError(
                f"max_temperature_K = {t_max!r} is out of range; allowed (background_temperature_K, 1e5]"
            )
        n = int(self.intervals)
        if n != self.intervals or not (64 <= n <= 2**20):
            raise ValueError(
                f"intervals = {self.intervals!r} is out of range; allowed integers in [64, 2**20]"
            )
        model = EmissionModel(self.area_m2, self.emissivity, t_bg)
        object.__setattr__(self, "area_m2", model.area_m2)
        object.__setattr__(self, "emissivity", model.spectrum)
        object.__setattr__(self, "model", model)
        n_fwd = 1024
        for _ in range(5):
            kernel, err = self._build(model, t_bg, t_max, n_fwd, n)
            if err <= 1e-8:
                break
            n_fwd *= 2
            n *= 2
        object.__setattr__(self, "_kernel", kernel)
        object.__setattr__(self, "max_rel_error", err)

    @staticmethod
    def _build(
        model: EmissionModel, t_bg: float, t_max: float, n_fwd: int, n: int
    ) -> tuple[ThermalKernel, float]:
        ln_t = np.linspace(math.log(t_bg), math.log(t_max), n_fwd + 1)
        t = np.exp(ln_t)
        t[0], t[-1] = t_bg, t_max
        p, dp = model._power_and_derivative(t)
        if not (p[0] > 0.0 and np.all(np.diff(p) > 0)):
            raise ValueError(
                "emission at background_temperature_K underflows (emissivity ~0 where the bath radiates); "
                "allowed: emissivity > 0 at low frequency, or a higher background_temperature_K"
            )
        ln_p = np.log(p)
        inv_slope = p / (t * dp)  # d ln T / d ln P, in (0, 1]
        # resample the exact inverse data onto a uniform ln P grid
        lp = np.linspace(ln_p[0], ln_p[-1], n + 1)
        j = np.clip(np.searchsorted(ln_p, lp, side="right") - 1, 0, n_fwd - 1)
        y, m = _hermite(ln_p[j], ln_p[j + 1], ln_t[j], ln_t[j + 1], inv_slope[j], inv_slope[j + 1], lp)
        y[0], y[-1], m[0], m[-1] = ln_t[0], ln_t[-1], inv_slope[0], inv_slope[-1]
        h = (ln_p[-1] - ln_p[0]) / n
        coeffs = np.empty((n, 4))
        coeffs[:, 0] = y[:-1]
        coeffs[:, 1] = h * m[:-1]
        coeffs[:, 2] = 3.0 * (y[1:] - y[:-1]) - 2.0 * h * m[:-1] - h * m[1:]
        coeffs[:, 3] = 2.0 * (y[:-1] - y[1:]) + h * m[:-1] + h * m[1:]
        params = np.array([p[0], ln_p[0], 1.0 / h, float(n), t_bg, ln_t[-1], inv_slope[-1] * h, 0.0])
        kernel = ThermalKernel(params, np.ascontiguousarray(coeffs))
        # end-to-end check at the ln T midpoints, against the exact P_emit there
        t_mid = np.exp(0.5 * (ln_t[:-1] + ln_t[1:]))
        p_mid, _ = model._power_and_derivative(t_mid)
        t_fast = temperatures_from_table(p_mid - p[0], params, kernel.coeffs)
        err = float(np.max(np.abs(t_fast / t_mid - 1.0)))
        return kernel, err

    def temperature_K(self, p_abs_W: np.ndarray | float) -> np.ndarray:
        """Equilibrium temperature (fast path), K, vectorised over ``p_abs_W`` (W, >= 0)."""
        p = np.asarray(p_abs_W, dtype=float)
        if np.any(np.isnan(p)) or np.any(p < 0):
            raise ValueError("p_abs_W is out of range; allowed values >= 0")
        k = self._kernel
        return temperatures_from_table(np.ascontiguousarray(p.ravel()), k.params, k.coeffs).reshape(p.shape)

    def kernel(self) -> ThermalKernel:
        """The compiled-kernel form of the table."""
        return self._kernel

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(params, coeffs)`` for :func:`temperature_from_table` inside the simulator's kernel."""
        return self._kernel.params, self._kernel.coeffs

    def kernel_table(self, points: int = 4096) -> np.ndarray:
        """Compatibility layout: ``[ln(P_emit(T) - P_emit(T_bg)), ln T]``, shape ``(2, points)``.

        Exact values on a grid uniform in ln T from T_bg (1 + 1e-3) to T_max, for a
        linear log-log interpolation with binary search (the simulator's first
        ``kernel.temperature_of``). Relative error of that interpolation ~3e-7
        above 2 T_bg (4096 points); prefer :meth:`kernel_arrays` with
        :func:`temperature_from_table` (1e-8 everywhere, no search).

        Parameters
        ----------
        points : int
            Grid size, in [16, 2**20].
        """
        n = int(points)
        if n != points or not (16 <= n <= 2**20):
            raise ValueError(f"points = {points!r} is out of range; allowed integers in [16, 2**20]")
        t_bg = self.background_temperature_K
        ln_t = np.linspace(math.log(t_bg * (1.0 + 1e-3)), math.log(self.max_temperature_K), n)
        q = self.model.emitted_power_W(np.exp(ln_t)) - self.model.background_power_W
        return np.ascontiguousarray(np.vstack([np.log(q), ln_t]))


# --------------------------------------------------------------------------- absorbed power


def power_exponent(convention: str) -> int:
    """Power exponent k of a convention: ``"einstein"`` -> 2, ``"seed"`` -> 1."""
    try:
        return CONVENTIONS[convention]
    except (KeyError, TypeError):
        raise ValueError(f"convention = {convention!r} is not known; allowed {sorted(CONVENTIONS)}") from None


@numba.njit(cache=True)
def sail_frame_factor(doppler_factor: float, power_exponent_k: int) -> float:
    """D^(k - 1): lab beam power to sail-frame absorbed power (1 for the seed's k = 1)."""
    if power_exponent_k == 2:
        return doppler_factor
    if power_exponent_k == 1:
        return 1.0
    raise ValueError("power_exponent_k must be 1 ('seed') or 2 ('einstein')")


@numba.njit(cache=True)
def absorbed_power_W(
    doppler_factor: float, absorptance: np.ndarray, beam_power_W: np.ndarray, power_exponent_k: int
) -> float:
    """Sail-frame absorbed power P_abs = D^(k-1) sum_i A(omega'_i) P_i, W (model.md section 6).

    Parameters
    ----------
    doppler_factor : float
        D(beta) = (1 - beta) / (1 + beta) at the sail, now.
    absorptance : numpy.ndarray
        A(omega'_i) of each component, evaluated at its sail-frame frequency.
    beam_power_W : numpy.ndarray
        Lab beam power P_i of each component, W (same length).
    power_exponent_k : int
        2 (``"einstein"``) or 1 (``"seed"``); see :func:`power_exponent`.
    """
    f = sail_frame_factor(doppler_factor, power_exponent_k)
    s = 0.0
    for i in range(absorptance.shape[0]):
        s += absorptance[i] * beam_power_W[i]
    return f * s


@numba.njit(cache=True)
def sail_temperature_K(
    doppler_factor: float,
    absorptance: np.ndarray,
    beam_power_W: np.ndarray,
    power_exponent_k: int,
    params: np.ndarray,
    coeffs: np.ndarray,
) -> float:
    """:func:`absorbed_power_W` followed by :func:`temperature_from_table`, K."""
    return temperature_from_table(
        absorbed_power_W(doppler_factor, absorptance, beam_power_W, power_exponent_k), params, coeffs
    )
