"""Mirror frequency responses: the seam between optics and the cavity simulator.

Every mirror is a function of the angular frequency omega (rad/s) in the frame
of the mirror, returning reflectance R, absorptance A and transmittance
T = 1 - R - A. Three kinds cover the model (model.md section 5):

* :class:`ConstantMirror` - frequency independent (the perfect mirror R = 1,
  or the round-trip reflectance r of the seed's P / P_inst study);
* :class:`BandMirror` - ideal band: one response inside [omega_lo, omega_hi),
  another outside (the ideal sail band, and M_DE as a high-pass filter with
  omega_hi = inf);
* :class:`TabulatedMirror` - any spectrum R(omega), A(omega) sampled on a
  grid (multilayer stacks from :mod:`mdep_env.optics`), resampled once onto a
  uniform grid and linearly interpolated in the hot loop, so the simulator
  never calls transfer-matrix code.

The simulator's compiled kernel sees a mirror as ``(kind, params, table)``
(:class:`MirrorKernel`) and evaluates it with :func:`mirror_ra`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numba
import numpy as np

KIND_CONSTANT = 0
KIND_BAND = 1
KIND_TABLE = 2

_TABLE_POINTS = 4096


@dataclass(frozen=True)
class MirrorKernel:
    """A mirror in the form the compiled kernel evaluates.

    Attributes
    ----------
    kind : int
        One of ``KIND_CONSTANT``, ``KIND_BAND``, ``KIND_TABLE``.
    params : numpy.ndarray
        ``KIND_CONSTANT``: ``[R, A]``.
        ``KIND_BAND``: ``[omega_lo, omega_hi, R_in, A_in, R_out, A_out]`` (rad/s).
        ``KIND_TABLE``: ``[omega_min, d_omega, n]`` (rad/s, rad/s, count).
    table : numpy.ndarray
        Shape ``(2, n)``: R and A on the uniform grid (``KIND_TABLE`` only;
        a ``(2, 1)`` dummy otherwise).
    """

    kind: int
    params: np.ndarray
    table: np.ndarray


@numba.njit(cache=True, inline="always")
def mirror_ra(kind: int, params: np.ndarray, table: np.ndarray, omega: float) -> tuple[float, float]:
    """Reflectance and absorptance of a mirror at angular frequency ``omega`` (rad/s).

    Tabulated mirrors are linearly interpolated and held at their edge values
    outside the grid.
    """
    if kind == KIND_CONSTANT:
        return params[0], params[1]
    if kind == KIND_BAND:
        if params[0] <= omega and (omega < params[1] or params[1] == math.inf):
            return params[2], params[3]
        return params[4], params[5]
    x = (omega - params[0]) / params[1]
    n = table.shape[1]
    if x <= 0.0:
        return table[0, 0], table[1, 0]
    if x >= n - 1:
        return table[0, n - 1], table[1, n - 1]
    j = int(x)
    f = x - j
    return (
        table[0, j] + f * (table[0, j + 1] - table[0, j]),
        table[1, j] + f * (table[1, j + 1] - table[1, j]),
    )


def _check_fraction(name: str, value: float) -> float:
    value = float(value)
    if not (0.0 <= value <= 1.0) or not np.isfinite(value):
        raise ValueError(f"{name} = {value!r} is out of range; allowed [0, 1]")
    return value


class Mirror:
    """Base class: a frequency response ``omega -> (R, A, T)``."""

    def response(self, omega_rad_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reflectance, absorptance and transmittance at ``omega_rad_s`` (vectorised)."""
        k = self.kernel()
        w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        ra = np.array([mirror_ra(k.kind, k.params, k.table, float(x)) for x in w.ravel()])
        r = ra[:, 0].reshape(w.shape)
        a = ra[:, 1].reshape(w.shape)
        return r, a, 1.0 - r - a

    def kernel(self) -> MirrorKernel:  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True)
class ConstantMirror(Mirror):
    """Frequency-independent mirror: reflectance ``R`` and absorptance ``A``."""

    R: float = 1.0
    A: float = 0.0

    def __post_init__(self) -> None:
        _check_fraction("R", self.R)
        _check_fraction("A", self.A)
        if self.R + self.A > 1.0 + 1e-15:
            raise ValueError(f"R + A = {self.R + self.A} exceeds 1; allowed R + A <= 1")

    def kernel(self) -> MirrorKernel:
        return MirrorKernel(KIND_CONSTANT, np.array([self.R, self.A], float), np.zeros((2, 1)))


@dataclass(frozen=True)
class BandMirror(Mirror):
    """Ideal band mirror: ``(R_in, A_in)`` for omega in [omega_lo, omega_hi), else ``(R_out, A_out)``.

    A high-pass filter with cut-off omega_c is ``BandMirror(omega_c, inf)``.
    Frequencies in rad/s.
    """

    omega_lo_rad_s: float
    omega_hi_rad_s: float = float("inf")
    R_in: float = 1.0
    A_in: float = 0.0
    R_out: float = 0.0
    A_out: float = 0.0

    def __post_init__(self) -> None:
        for name in ("R_in", "A_in", "R_out", "A_out"):
            _check_fraction(name, getattr(self, name))
        if self.R_in + self.A_in > 1.0 + 1e-15 or self.R_out + self.A_out > 1.0 + 1e-15:
            raise ValueError("R + A exceeds 1 inside or outside the band; allowed R + A <= 1")
        if not (0.0 <= self.omega_lo_rad_s < self.omega_hi_rad_s):
            raise ValueError(
                f"band [{self.omega_lo_rad_s}, {self.omega_hi_rad_s}) rad/s is empty; "
                "allowed 0 <= omega_lo < omega_hi"
            )

    def kernel(self) -> MirrorKernel:
        p = np.array(
            [self.omega_lo_rad_s, self.omega_hi_rad_s, self.R_in, self.A_in, self.R_out, self.A_out],
            float,
        )
        return MirrorKernel(KIND_BAND, p, np.zeros((2, 1)))


@dataclass(frozen=True)
class TabulatedMirror(Mirror):
    """Mirror given by sampled spectra R(omega), A(omega) (T = 1 - R - A).

    The samples (any increasing grid) are resampled once onto a uniform grid
    of ``points`` nodes over their range; the kernel interpolates linearly
    and holds edge values outside the range.

    Parameters
    ----------
    omega_rad_s : array
        Increasing angular frequencies, rad/s.
    R, A : array
        Reflectance and absorptance at those frequencies, each in [0, 1].
    name : str
        Label (design name), for reports.
    """

    omega_rad_s: np.ndarray
    R: np.ndarray
    A: np.ndarray
    name: str = "tabulated"
    points: int = _TABLE_POINTS
    _kernel: MirrorKernel | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        w = np.asarray(self.omega_rad_s, float)
        r = np.asarray(self.R, float)
        a = np.asarray(self.A, float)
        if w.ndim != 1 or w.size < 2 or r.shape != w.shape or a.shape != w.shape:
            raise ValueError("omega_rad_s, R and A must be 1-D arrays of one length >= 2")
        if np.any(np.diff(w) <= 0) or w[0] <= 0:
            raise ValueError("omega_rad_s must be positive and strictly increasing")
        if np.any((r < -1e-12) | (r > 1 + 1e-12)) or np.any((a < -1e-12) | (a > 1 + 1e-12)):
            raise ValueError("R and A must lie in [0, 1]")
        if np.any(r + a > 1 + 1e-9):
            raise ValueError("R + A exceeds 1; allowed R + A <= 1")
        grid = np.linspace(w[0], w[-1], int(self.points))
        table = np.vstack([np.interp(grid, w, r), np.interp(grid, w, a)])
        params = np.array([grid[0], grid[1] - grid[0], grid.size], float)
        object.__setattr__(self, "_kernel", MirrorKernel(KIND_TABLE, params, table))

    def kernel(self) -> MirrorKernel:
        assert self._kernel is not None
        return self._kernel


def scaled_reflectance(m: Mirror, f: float, name: str | None = None) -> Mirror:
    """The mirror with every reflectance multiplied by ``f`` (capped so that R + A <= 1), absorptance kept.

    The one scaling of a mirror's reflectance: the env's randomised sail, the robustness study and
    its figure. A tabulated mirror keeps its grid (``name``: a new label, default the mirror's).
    """
    if isinstance(m, ConstantMirror):
        return ConstantMirror(min(m.R * f, 1.0 - m.A), m.A)
    if isinstance(m, BandMirror):
        return dataclasses.replace(m, R_in=min(m.R_in * f, 1.0 - m.A_in), R_out=min(m.R_out * f, 1.0 - m.A_out))
    if isinstance(m, TabulatedMirror):
        k = m.kernel()
        n = int(k.params[2])
        grid = k.params[0] + k.params[1] * np.arange(n)
        r, a = k.table[0], k.table[1]
        return TabulatedMirror(grid, np.minimum(r * f, 1.0 - a), a, name=m.name if name is None else name, points=n)
    raise TypeError(f"cannot scale the reflectance of a mirror of type {type(m).__name__}")
