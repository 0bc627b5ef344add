r"""Reference models the cavity simulator is tested against.

Three reference models of model.md section 8, plus a plain numerical
integrator of the instantaneous (no-delay) equation of motion used to check
them. Nothing here knows about components, delays or mirrors' spectra; every
model is an ODE in the lab time t at the sail (t = 0 when the laser light
first reaches the sail, model.md section 1).

1. **Single reflection (DEP), relativistic, constant beam power** - the
   closed form of Kulkarni, Lubin and Zhang (2018) [KLZ18]_, generalised to a
   sail of reflectance R and absorptance A. Functions ``dep_*``.
2. **Instantaneous cavity model** - photon recycling with round-trip
   reflectance r, no delay and no Doppler shift in the recursion, so the beam
   power at the sail is P0 / (1 - r) [KLZ18]_ (model.md section 8); the
   motion is the DEP closed form with P -> P0 / (1 - r). Functions
   ``instantaneous_*``.
3. **Nonrelativistic DEP with diffraction** - m dv/dt = (2R + A) P F(q) / c,
   the model of Tung and Davoyan (2022) [TD22]_ as used by the seed paper for
   comparison, with the Gaussian optimal-focus capture fraction of model.md
   section 4 (or the two-regime model of [KLZ18]_). Closed forms for v(q) and
   the terminal speed; Delta v after t_F by ``solve_ivp`` and, independently,
   by quadrature of t(q). Functions ``nonrelativistic_dep_*``.
4. **Reference ODE** - DOP853 at rtol 1e-13 of the relativistic (or
   nonrelativistic) equation with constant power and optional diffraction:
   :func:`reference_ode_trajectory`.

The equation of motion (model.md section 2) with one component of beam power
P (constant, or P F(q) with diffraction) is

.. math::

    \frac{d\beta}{dt} = (1-\beta^2)^{3/2} \frac{F}{M c}, \qquad
    F = \frac{D(\beta)}{c} (2R + A) P, \qquad D = \frac{1-\beta}{1+\beta}.

Closed-form solution (derived here and checked symbolically in the tests)
-------------------------------------------------------------------------
Write ``a = (2R + A) P / (M c^2)`` (1/s) and ``tau = a t``. With the Doppler
variable ``u = sqrt((1 + beta)/(1 - beta)) = exp(rapidity)`` the equation is
``d tau = (u^2 + 1)/2 du`` and ``d(a (q - q0)/c) = (u^2 - 1)/2 du``, so with
``e = u - 1`` (no cancellation at small beta)

.. math::

    6 \tau = e^3 + 3 e^2 + 6 e, \qquad
    6 a (q - q_0)/c = e^3 + 3 e^2, \qquad
    \beta = \frac{e (e + 2)}{e^2 + 2 e + 2}, \qquad
    \gamma = \frac{(1+e)^2 + 1}{2 (1 + e)}.

For R = 1, A = 0 the first relation is exactly Kulkarni et al.'s

.. math::

    t(\beta) = \frac{M c^2}{6 P} \left[\frac{\sqrt{1+\beta}\,(2-\beta)}
               {(1-\beta)^{3/2}} - 2\right]

and the second is equivalent to
``q - q0 = (M c^3 / (6 P)) [sqrt(1+beta)(2 beta - 1)/(1-beta)^{3/2} + 1]``.
R and A enter only through ``(2R + A) P``, i.e. as P -> (2R + A) P / 2.
The inverse beta(t) is the real root of the cubic in e, found by a
safeguarded Newton iteration (started at an upper bound, or at the Cardano
root ``u = 2 sinh(asinh((4 + 6 tau)/2) / 3)``; Newton on this increasing,
convex cubic converges monotonically after its first step), to about one
ulp in beta for tau from 1e-300 to 1e150.

References
----------
.. [KLZ18] N. Kulkarni, P. Lubin, Q. Zhang, "Relativistic spacecraft
   propelled by directed energy", Astron. J. 155, 155 (2018),
   arXiv:1710.10732. The relativistic DEP solution t(beta) and its
   photon-recycling discussion. The equation numbers could not be checked
   against the paper's text in this environment; the formulas above are
   derived and verified independently (tests/physics/test_closed_form.py).
.. [TD22] H.-T. Tung, A. R. Davoyan, "Low-power laser sailing for
   fast-transit space flight", Nano Lett. 22, 1108 (2022), arXiv:2107.09121.
   Nonrelativistic photon thrust 2 R P / c on a light sail accelerated while
   the (diffraction-limited) beam is captured. Their text was not
   retrievable here either: see :func:`nonrelativistic_dep_launch` for
   exactly what is implemented and assumed.
.. [EIN05] A. Einstein, "Zur Elektrodynamik bewegter Koerper", Ann. Phys.
   17, 891 (1905), section 7: reflection on a receding mirror, D(beta).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mdep_env.core.constants import C_M_S

__all__ = [
    "DiffractionModel",
    "LaunchProtocol",
    "DEPState",
    "ReferenceTrajectory",
    "NonrelativisticDEPResult",
    "doppler_factor",
    "thrust_factor",
    "dep_rate_per_s",
    "dep_time_of_beta",
    "dep_beta_of_time",
    "dep_position_of_time",
    "dep_beta_of_position",
    "dep_state_of_time",
    "instantaneous_power_W",
    "instantaneous_time_of_beta",
    "instantaneous_beta_of_time",
    "instantaneous_position_of_time",
    "sail_diameter_m",
    "gaussian_capture_distance_m",
    "kulkarni_capture_distance_m",
    "capture_fraction",
    "capture_work_m",
    "nonrelativistic_dep_velocity_of_position",
    "nonrelativistic_dep_terminal_velocity_m_s",
    "nonrelativistic_dep_launch",
    "nonrelativistic_dep_delta_v",
    "reference_ode_trajectory",
    "relativistic_dep_delta_v",
]

DiffractionModel = Literal["none", "gaussian", "kulkarni"]
"""Capture-fraction model: no diffraction (F = 1), Gaussian beam with optimal
focus (model.md section 4, the seed's), or the two-regime model of [KLZ18]_."""

_EPS = float(np.finfo(float).eps)


# --------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------


def _out(x: NDArray[np.float64], scalar: bool) -> float | NDArray[np.float64]:
    return float(x) if scalar else x


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not (value > 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def thrust_factor(reflect: float = 1.0, absorb: float = 0.0) -> float:
    """Momentum-transfer factor ``2 R + A`` of the sail (dimensionless).

    Parameters
    ----------
    reflect : float
        Sail reflectance R in its own frame, 0 <= R <= 1.
    absorb : float
        Sail absorptance A in its own frame, 0 <= A <= 1 - R.

    Returns
    -------
    float
        ``2 R + A`` (model.md section 2; transmitted light carries its
        momentum through and does not push).
    """
    reflect = float(reflect)
    absorb = float(absorb)
    if not (0.0 <= reflect <= 1.0):
        raise ValueError(f"reflect must be in [0, 1], got {reflect!r}")
    if not (0.0 <= absorb <= 1.0 - reflect + 1e-15):
        raise ValueError(f"absorb must be in [0, 1 - reflect] = [0, {1.0 - reflect}], got {absorb!r}")
    k = 2.0 * reflect + absorb
    if k <= 0.0:
        raise ValueError("2 * reflect + absorb must be > 0 (a sail that neither reflects nor absorbs)")
    return k


def doppler_factor(beta: ArrayLike) -> float | NDArray[np.float64]:
    """Doppler factor of one reflection on a receding mirror, D = (1 - beta)/(1 + beta).

    Parameters
    ----------
    beta : array_like
        Sail speed over c, -1 < beta < 1.

    Returns
    -------
    float or numpy.ndarray
        D (dimensionless); [EIN05]_, model.md section 1.
    """
    b = np.asarray(beta, dtype=float)
    return _out((1.0 - b) / (1.0 + b), b.ndim == 0)


def dep_rate_per_s(power_W: float, mass_kg: float, reflect: float = 1.0, absorb: float = 0.0) -> float:
    """Rate ``a = (2R + A) P / (M c^2)`` (1/s) of the single-reflection equation.

    At small beta, ``beta(t) ~ a t``; the nonrelativistic acceleration is
    ``a c = (2R + A) P / (M c)`` (m/s^2). For R = 1 it is ``2 / t_rel`` with
    ``t_rel = M c^2 / P`` (model.md section 1).
    """
    power_W = _check_positive("power_W", power_W)
    mass_kg = _check_positive("mass_kg", mass_kg)
    return thrust_factor(reflect, absorb) * power_W / (mass_kg * C_M_S * C_M_S)


def _solve_excess(y: NDArray[np.float64]) -> NDArray[np.float64]:
    """Real root e >= 0 of ``e^3 + 3 e^2 + 6 e = y`` for y >= 0 (vectorised).

    ``e = u - 1`` with ``u = sqrt((1 + beta)/(1 - beta))``. The cubic is
    increasing and convex on e > -1, so every Newton iterate after the first
    is an upper bound of the root and the iteration decreases monotonically
    (quadratic convergence). Start: ``y / 6`` (an upper bound) for y <= 1,
    the Cardano root ``2 sinh(asinh((4 + y)/2)/3) - 1`` above.
    """
    shape = np.shape(y)
    y = np.asarray(y, dtype=float).ravel()
    e = np.empty_like(y)
    small = y <= 1.0
    e[small] = y[small] / 6.0
    big = ~small
    e[big] = 2.0 * np.sinh(np.arcsinh(0.5 * (4.0 + y[big])) / 3.0) - 1.0
    finite = np.isfinite(y) & (y > 0.0)
    e = np.where(finite, e, np.where(y > 0.0, np.inf, 0.0))
    active = finite.copy()
    for _ in range(100):
        if not active.any():
            break
        ea = e[active]
        f = ((ea + 3.0) * ea + 6.0) * ea - y[active]
        fp = (3.0 * ea + 6.0) * ea + 6.0
        step = f / fp
        e_new = np.maximum(ea - step, 0.0)
        e[active] = e_new
        done = np.abs(step) <= 2.0 * _EPS * e_new
        idx = np.flatnonzero(active)
        active[idx[done]] = False
    else:  # pragma: no cover - the iteration always converges
        raise RuntimeError("Newton iteration for beta(t) did not converge")
    return e.reshape(shape)


def _beta_from_excess(e: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """beta and 1 - beta from e = u - 1, both without cancellation."""
    p = e * (e + 2.0)  # u^2 - 1
    with np.errstate(over="ignore", invalid="ignore"):
        beta = np.where(np.isfinite(p), p / (p + 2.0), 1.0)
        one_minus = np.where(np.isfinite(p), 2.0 / (p + 2.0), 0.0)
    return beta, one_minus


def _excess_of_beta(beta: NDArray[np.float64]) -> NDArray[np.float64]:
    """e = sqrt((1 + beta)/(1 - beta)) - 1, without cancellation at small beta."""
    sp = np.sqrt(1.0 + beta)
    sm = np.sqrt(1.0 - beta)
    with np.errstate(divide="ignore"):
        return 2.0 * beta / ((sp + sm) * sm)


# --------------------------------------------------------------------------
# 1. single reflection (DEP), relativistic, constant power: closed form
# --------------------------------------------------------------------------


def dep_time_of_beta(
    beta: ArrayLike,
    power_W: float,
    mass_kg: float,
    reflect: float = 1.0,
    absorb: float = 0.0,
) -> float | NDArray[np.float64]:
    r"""Lab time t (s) at which a sail starting at rest reaches speed beta.

    Closed form of [KLZ18]_ for constant beam power P at the sail and no
    diffraction; for R = 1, A = 0

    .. math:: t = \frac{M c^2}{6 P}\left[\frac{\sqrt{1+\beta}(2-\beta)}{(1-\beta)^{3/2}} - 2\right],

    generalised by ``2 P -> (2R + A) P``. Evaluated as
    ``t = e (e^2 + 3 e + 6) / (6 a)`` with ``e = sqrt((1+beta)/(1-beta)) - 1``
    (module docstring), which is algebraically identical and keeps full
    relative precision as beta -> 0 (the printed form cancels).

    Parameters
    ----------
    beta : array_like
        Speed over c, 0 <= beta < 1 (beta = 1 gives inf).
    power_W : float
        Beam power at the sail P (W), > 0.
    mass_kg : float
        Total mass M (kg), > 0.
    reflect, absorb : float
        Sail reflectance R and absorptance A (sail frame, constant).

    Returns
    -------
    float or numpy.ndarray
        t (s), t = 0 when the light first reaches the sail.
    """
    a = dep_rate_per_s(power_W, mass_kg, reflect, absorb)
    b = np.asarray(beta, dtype=float)
    if np.any(~((b >= 0.0) & (b <= 1.0))):
        raise ValueError("beta must be in [0, 1]")
    e = _excess_of_beta(b)
    with np.errstate(over="ignore", invalid="ignore"):
        tau = np.where(np.isfinite(e), e * ((e + 3.0) * e + 6.0) / 6.0, np.inf)
    return _out(tau / a, b.ndim == 0)


def _excess_of_time(
    t_s: ArrayLike, power_W: float, mass_kg: float, reflect: float, absorb: float
) -> tuple[NDArray[np.float64], float, bool]:
    a = dep_rate_per_s(power_W, mass_kg, reflect, absorb)
    t = np.asarray(t_s, dtype=float)
    if np.any(np.isnan(t)):
        raise ValueError("t_s contains NaN")
    tau = np.maximum(t, 0.0) * a  # before the light arrives the sail is at rest
    return _solve_excess(np.atleast_1d(6.0 * tau)), a, t.ndim == 0


def dep_beta_of_time(
    t_s: ArrayLike,
    power_W: float,
    mass_kg: float,
    reflect: float = 1.0,
    absorb: float = 0.0,
) -> float | NDArray[np.float64]:
    """Speed beta(t) of the single-reflection sail: inverse of :func:`dep_time_of_beta`.

    Solves ``e^3 + 3 e^2 + 6 e = 6 a t`` for ``e = u - 1`` (safeguarded
    Newton, vectorised; accurate to about one ulp), then
    ``beta = e (e + 2) / (e^2 + 2 e + 2)``.

    Parameters
    ----------
    t_s : array_like
        Lab time (s) since the light first reached the sail. Times < 0 give
        beta = 0 (the sail is at rest until the light arrives).
    power_W, mass_kg, reflect, absorb
        As in :func:`dep_time_of_beta`.

    Returns
    -------
    float or numpy.ndarray
        beta (dimensionless), same shape as ``t_s``.
    """
    e, _, scalar = _excess_of_time(t_s, power_W, mass_kg, reflect, absorb)
    beta, _ = _beta_from_excess(e)
    return _out(beta.reshape(np.shape(t_s)), scalar)


def dep_position_of_time(
    t_s: ArrayLike,
    q0_m: float,
    power_W: float,
    mass_kg: float,
    reflect: float = 1.0,
    absorb: float = 0.0,
) -> float | NDArray[np.float64]:
    r"""Position q(t) (m) of the single-reflection sail; closed form.

    Integrating ``dq = c beta dt`` in the Doppler variable u gives exactly
    (derived here; see module docstring)

    .. math:: q - q_0 = \frac{c}{6 a} e^2 (e + 3), \qquad e = u - 1,

    i.e. for R = 1: ``q - q0 = (M c^3/(6 P)) [sqrt(1+beta)(2 beta - 1)/(1-beta)^{3/2} + 1]``.
    Accuracy: a few ulp (no quadrature).

    Parameters
    ----------
    t_s : array_like
        Lab time (s) since the light first reached the sail (t < 0: q = q0).
    q0_m : float
        Position of the sail at t = 0 (m).
    power_W, mass_kg, reflect, absorb
        As in :func:`dep_time_of_beta`.

    Returns
    -------
    float or numpy.ndarray
        q (m).
    """
    e, a, scalar = _excess_of_time(t_s, power_W, mass_kg, reflect, absorb)
    q = float(q0_m) + (C_M_S / a) * (e * e * (e + 3.0) / 6.0)
    return _out(q.reshape(np.shape(t_s)), scalar)


def dep_beta_of_position(
    q_m: ArrayLike,
    q0_m: float,
    power_W: float,
    mass_kg: float,
    reflect: float = 1.0,
    absorb: float = 0.0,
) -> float | NDArray[np.float64]:
    """Speed beta as a function of position for the single-reflection sail.

    Solves ``e^2 (e + 3) = 6 a (q - q0) / c`` (monotone Newton from the upper
    bound ``min(sqrt(y/3), cbrt(y))``), then beta(e). ``q <= q0`` gives 0.
    """
    a = dep_rate_per_s(power_W, mass_kg, reflect, absorb)
    q = np.asarray(q_m, dtype=float)
    y = np.maximum(q - float(q0_m), 0.0).ravel() * (6.0 * a / C_M_S)
    e = np.minimum(np.sqrt(y / 3.0), np.cbrt(y))
    active = y > 0.0
    for _ in range(100):
        if not active.any():
            break
        ea = e[active]
        f = (ea + 3.0) * ea * ea - y[active]
        fp = (3.0 * ea + 6.0) * ea
        step = f / fp
        e_new = np.maximum(ea - step, 0.0)
        e[active] = e_new
        idx = np.flatnonzero(active)
        active[idx[np.abs(step) <= 2.0 * _EPS * e_new]] = False
    beta, _ = _beta_from_excess(e)
    return _out(beta.reshape(q.shape), q.ndim == 0)


@dataclass(frozen=True)
class DEPState:
    """State of the single-reflection (or instantaneous-cavity) sail at given times.

    Attributes
    ----------
    t_s : numpy.ndarray
        Lab time at the sail (s).
    beta : numpy.ndarray
        Speed over c.
    one_minus_beta : numpy.ndarray
        1 - beta, computed without cancellation (useful as beta -> 1).
    gamma : numpy.ndarray
        Lorentz factor.
    rapidity : numpy.ndarray
        artanh(beta) = ln u.
    position_m : numpy.ndarray
        q (m).
    velocity_m_s : numpy.ndarray
        c beta (m/s).
    doppler : numpy.ndarray
        D(beta) = (1 - beta)/(1 + beta) = 1/u^2.
    """

    t_s: NDArray[np.float64]
    beta: NDArray[np.float64]
    one_minus_beta: NDArray[np.float64]
    gamma: NDArray[np.float64]
    rapidity: NDArray[np.float64]
    position_m: NDArray[np.float64]
    velocity_m_s: NDArray[np.float64]
    doppler: NDArray[np.float64]


def dep_state_of_time(
    t_s: ArrayLike,
    q0_m: float,
    power_W: float,
    mass_kg: float,
    reflect: float = 1.0,
    absorb: float = 0.0,
) -> DEPState:
    """Full closed-form state of the single-reflection sail (see :class:`DEPState`)."""
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    e, a, _ = _excess_of_time(t, power_W, mass_kg, reflect, absorb)
    beta, one_minus = _beta_from_excess(e)
    u = 1.0 + e
    return DEPState(
        t_s=t,
        beta=beta,
        one_minus_beta=one_minus,
        gamma=0.5 * (u + 1.0 / u),
        rapidity=np.log1p(e),
        position_m=float(q0_m) + (C_M_S / a) * (e * e * (e + 3.0) / 6.0),
        velocity_m_s=C_M_S * beta,
        doppler=1.0 / (u * u),
    )


# --------------------------------------------------------------------------
# 2. instantaneous cavity model (photon recycling, no delay, no Doppler in recursion)
# --------------------------------------------------------------------------


def instantaneous_power_W(P0_W: float, r: float) -> float:
    r"""Beam power at the sail in the instantaneous cavity model, ``P0 / (1 - r)`` (W).

    With no delay and no Doppler shift in the recursion, component i carries
    ``r^i P0`` (r = round-trip reflectance, e.g. R_S * R_DE) and all arrive
    at once: ``sum_i r^i P0 = P0 / (1 - r)`` ([KLZ18]_ photon recycling;
    model.md section 8). The force on the sail is still
    ``(2R + A) D(beta) P / c`` (model.md section 2).

    Parameters
    ----------
    P0_W : float
        Laser beam power reaching the sail directly (W), > 0.
    r : float
        Frequency-independent round-trip reflectance, 0 <= r < 1.

    Returns
    -------
    float
        P0 / (1 - r) (W).
    """
    P0_W = _check_positive("P0_W", P0_W)
    r = float(r)
    if not (0.0 <= r < 1.0):
        raise ValueError(f"round-trip reflectance r must be in [0, 1), got {r!r}")
    return P0_W / (1.0 - r)


def instantaneous_time_of_beta(
    beta: ArrayLike, P0_W: float, r: float, mass_kg: float, reflect: float = 1.0, absorb: float = 0.0
) -> float | NDArray[np.float64]:
    """t(beta) (s) of the instantaneous cavity model: :func:`dep_time_of_beta` with P = P0/(1-r)."""
    return dep_time_of_beta(beta, instantaneous_power_W(P0_W, r), mass_kg, reflect, absorb)


def instantaneous_beta_of_time(
    t_s: ArrayLike, P0_W: float, r: float, mass_kg: float, reflect: float = 1.0, absorb: float = 0.0
) -> float | NDArray[np.float64]:
    """beta(t) of the instantaneous cavity model: :func:`dep_beta_of_time` with P = P0/(1-r)."""
    return dep_beta_of_time(t_s, instantaneous_power_W(P0_W, r), mass_kg, reflect, absorb)


def instantaneous_position_of_time(
    t_s: ArrayLike,
    q0_m: float,
    P0_W: float,
    r: float,
    mass_kg: float,
    reflect: float = 1.0,
    absorb: float = 0.0,
) -> float | NDArray[np.float64]:
    """q(t) (m) of the instantaneous cavity model: :func:`dep_position_of_time` with P = P0/(1-r)."""
    return dep_position_of_time(t_s, q0_m, instantaneous_power_W(P0_W, r), mass_kg, reflect, absorb)


# --------------------------------------------------------------------------
# launch protocol and diffraction (an independent re-implementation of model.md s. 4)
# --------------------------------------------------------------------------


def sail_diameter_m(sail_mass_kg: float, areal_density_kg_m2: float) -> float:
    """Sail diameter ``d_S = 2 sqrt(m_S / (sigma pi))`` (m), model.md section 1."""
    return 2.0 * math.sqrt(
        _check_positive("sail_mass_kg", sail_mass_kg)
        / (math.pi * _check_positive("areal_density_kg_m2", areal_density_kg_m2))
    )


@dataclass(frozen=True)
class LaunchProtocol:
    """Launch parameters; the defaults are the seed's protocol (model.md section 8).

    Attributes
    ----------
    sail_mass_kg : float
        m_S (kg); seed 10 g.
    areal_density_kg_m2 : float
        sigma (kg/m^2); seed 3e-3 (d_S = 2.06 m).
    payload_ratio : float
        eta = payload / sail mass, M = m_S (1 + eta). model.md does not fix
        the seed's value; the default 1.0 is an assumption of this module -
        pass the scenario's value explicitly.
    power_W : float
        Laser power P0 (W); seed 50 GW.
    emitter_diameter_m : float
        d_DE (m); seed 3e4 m.
    wavelength_m : float
        lambda_0 (m); seed 1064 nm.
    q0_m : float
        Sail position when the light first reaches it (m); seed 3.5e4 km.
    t_final_s : float
        t_F (s); seed 500 s.
    phi : float
        Emitter clipping parameter (W = d_tx / (2 phi)); seed 2.
    """

    sail_mass_kg: float = 10e-3
    areal_density_kg_m2: float = 3e-3
    payload_ratio: float = 1.0
    power_W: float = 50e9
    emitter_diameter_m: float = 3e4
    wavelength_m: float = 1064e-9
    q0_m: float = 3.5e7
    t_final_s: float = 500.0
    phi: float = 2.0

    def __post_init__(self) -> None:
        for name in (
            "sail_mass_kg",
            "areal_density_kg_m2",
            "power_W",
            "emitter_diameter_m",
            "wavelength_m",
            "q0_m",
            "t_final_s",
            "phi",
        ):
            _check_positive(name, getattr(self, name))
        if not (self.payload_ratio >= 0.0 and math.isfinite(self.payload_ratio)):
            raise ValueError(f"payload_ratio must be a finite number >= 0, got {self.payload_ratio!r}")

    @property
    def total_mass_kg(self) -> float:
        """M = m_S (1 + eta) (kg)."""
        return self.sail_mass_kg * (1.0 + self.payload_ratio)

    @property
    def sail_diameter_m(self) -> float:
        """d_S (m)."""
        return sail_diameter_m(self.sail_mass_kg, self.areal_density_kg_m2)

    @property
    def omega_rad_s(self) -> float:
        """Laser angular frequency w_L = 2 pi c / lambda_0 (rad/s)."""
        return 2.0 * math.pi * C_M_S / self.wavelength_m


def gaussian_capture_distance_m(
    sail_diameter_m: float, emitter_diameter_m: float, omega_rad_s: float, phi: float
) -> float:
    """Distance scale ``q_D = d_S d_DE w / (4 phi c)`` (m) of the Gaussian optimal-focus capture.

    ``F(q) = 1 - exp(-(q_D / q)^2 / 2)`` (model.md section 4); F = 1 - e^{-1/2} at q = q_D.
    """
    return sail_diameter_m * emitter_diameter_m * omega_rad_s / (4.0 * phi * C_M_S)


def kulkarni_capture_distance_m(
    sail_diameter_m: float, emitter_diameter_m: float, omega_rad_s: float
) -> float:
    """Distance ``L0 = d_DE d_S w / (4 pi 1.22 c) = d_DE d_S / (2.44 lambda)`` (m), [KLZ18]_ two-regime model.

    ``f(q) = min{(L0 / q)^2, 1}`` (model.md section 4).
    """
    return emitter_diameter_m * sail_diameter_m * omega_rad_s / (4.0 * math.pi * 1.22 * C_M_S)


def _capture_scale(protocol: LaunchProtocol, diffraction: DiffractionModel) -> float:
    if diffraction == "gaussian":
        return gaussian_capture_distance_m(
            protocol.sail_diameter_m, protocol.emitter_diameter_m, protocol.omega_rad_s, protocol.phi
        )
    if diffraction == "kulkarni":
        return kulkarni_capture_distance_m(
            protocol.sail_diameter_m, protocol.emitter_diameter_m, protocol.omega_rad_s
        )
    if diffraction == "none":
        return math.inf
    raise ValueError(f"diffraction must be 'none', 'gaussian' or 'kulkarni', got {diffraction!r}")


def capture_fraction(
    q_m: ArrayLike, capture_distance_m: float, diffraction: DiffractionModel = "gaussian"
) -> float | NDArray[np.float64]:
    """Fraction of the beam power the sail intercepts at distance q.

    Parameters
    ----------
    q_m : array_like
        Sail distance from the emitter (m), > 0.
    capture_distance_m : float
        q_D (:func:`gaussian_capture_distance_m`) or L0
        (:func:`kulkarni_capture_distance_m`), matching ``diffraction``.
    diffraction : {"none", "gaussian", "kulkarni"}
        "gaussian": ``1 - exp(-(q_D/q)^2 / 2)`` (model.md section 4);
        "kulkarni": ``min((L0/q)^2, 1)`` [KLZ18]_; "none": 1.
    """
    q = np.asarray(q_m, dtype=float)
    if diffraction == "none":
        f = np.ones_like(q)
    elif diffraction == "gaussian":
        f = -np.expm1(-0.5 * (capture_distance_m / q) ** 2)
    elif diffraction == "kulkarni":
        f = np.minimum((capture_distance_m / q) ** 2, 1.0)
    else:
        raise ValueError(f"diffraction must be 'none', 'gaussian' or 'kulkarni', got {diffraction!r}")
    return _out(f, q.ndim == 0)


def capture_work_m(
    q_m: ArrayLike, capture_distance_m: float, diffraction: DiffractionModel = "gaussian"
) -> float | NDArray[np.float64]:
    r"""Antiderivative ``W(q) = \int F(q) dq`` (m) of the capture fraction, closed form.

    Gaussian (k = q_D^2 / 2; derived here from
    ``d/dq [q e^{-k/q^2}] = e^{-k/q^2} (1 + 2k/q^2)`` and
    ``d/dq erf(sqrt(k)/q) = -(2/sqrt(pi)) sqrt(k) e^{-k/q^2} / q^2``):

    .. math:: W(q) = q\,(1 - e^{-k/q^2}) - \sqrt{\pi k}\,\mathrm{erf}(\sqrt{k}/q),

    with W(0+) = -sqrt(pi k), W(inf) = 0. Kulkarni two-regime:
    ``W = q - 2 L0`` for q <= L0 and ``-L0^2 / q`` beyond (W(inf) = 0).
    "none": W = q.
    """
    from scipy import special
    q = np.asarray(q_m, dtype=float)
    if diffraction == "none":
        w = q.copy()
    elif diffraction == "gaussian":
        k = 0.5 * capture_distance_m**2
        sk = math.sqrt(k)
        w = -q * np.expm1(-k / q**2) - math.sqrt(math.pi) * sk * special.erf(sk / q)
    elif diffraction == "kulkarni":
        L0 = capture_distance_m
        w = np.where(q <= L0, q - 2.0 * L0, -(L0 * L0) / q)
    else:
        raise ValueError(f"diffraction must be 'none', 'gaussian' or 'kulkarni', got {diffraction!r}")
    return _out(w, q.ndim == 0)


def _gaussian_tail_m(q: NDArray[np.float64], k: float) -> NDArray[np.float64]:
    """``E(q) = q e^{-k/q^2} - sqrt(pi k) erfc(sqrt(k)/q)``: antiderivative of ``e^{-k/q^2} = 1 - F``.

    Small (no cancellation) for q below the capture distance, where F ~ 1.
    """
    from scipy import special
    sk = math.sqrt(k)
    return q * np.exp(-k / q**2) - math.sqrt(math.pi) * sk * special.erfc(sk / q)


def _work_difference_m(
    q0: float, q: NDArray[np.float64], scale: float, diffraction: DiffractionModel
) -> NDArray[np.float64]:
    """``W(q) - W(q0) = int_{q0}^{q} F`` (m), q >= q0, without cancellation.

    "kulkarni": exact piecewise ``[min(q,L0) - min(q0,L0)] + L0^2 (b - b0)/(b b0)``,
    ``b = max(q, L0)``. "gaussian": split at q_D; below it
    ``(q - q0) - [E(q) - E(q0)]`` (:func:`_gaussian_tail_m`), above it
    ``W(q) - W(q_D)`` (:func:`capture_work_m`, small there); intervals
    shorter than 0.05 q0 by 24-point Gauss-Legendre on F (exact to rounding:
    F is analytic and varies on the scale q0).
    """
    q = np.asarray(q, dtype=float)
    if diffraction == "none":
        return q - q0
    if diffraction == "kulkarni":
        L0 = scale
        b0 = max(q0, L0)
        b = np.maximum(q, L0)
        return (np.minimum(q, L0) - min(q0, L0)) + (L0 * L0) * (b - b0) / (b * b0)
    k = 0.5 * scale * scale
    lo_a, lo_b = min(q0, scale), np.minimum(q, scale)
    hi_a, hi_b = max(q0, scale), np.maximum(q, scale)
    out = (lo_b - lo_a) - (_gaussian_tail_m(lo_b, k) - _gaussian_tail_m(np.asarray(lo_a), k))
    out = out + (
        np.asarray(capture_work_m(hi_b, scale, diffraction)) - float(capture_work_m(hi_a, scale, diffraction))
    )
    short = (q - q0) < 0.05 * q0
    if short.any():
        x, wts = np.polynomial.legendre.leggauss(24)
        h = q[short] - q0
        nodes = q0 + 0.5 * h[:, None] * (x[None, :] + 1.0)
        out[short] = 0.5 * h * (np.asarray(capture_fraction(nodes, scale, diffraction)) @ wts)
    return out


# --------------------------------------------------------------------------
# 3. nonrelativistic DEP (Tung and Davoyan 2022) with diffraction
# --------------------------------------------------------------------------


def _acceleration_m_s2(power_W: float, mass_kg: float, reflect: float, absorb: float) -> float:
    """Full-capture nonrelativistic acceleration g0 = (2R + A) P / (M c) (m/s^2)."""
    return (
        thrust_factor(reflect, absorb)
        * _check_positive("power_W", power_W)
        / (_check_positive("mass_kg", mass_kg) * C_M_S)
    )


def nonrelativistic_dep_velocity_of_position(
    q_m: ArrayLike,
    protocol: LaunchProtocol | None = None,
    *,
    diffraction: DiffractionModel = "gaussian",
    reflect: float = 1.0,
    absorb: float = 0.0,
) -> float | NDArray[np.float64]:
    r"""Speed v(q) (m/s) of the nonrelativistic DEP sail, closed form (energy integral).

    ``M v dv/dq = (2R + A) P F(q) / c`` with v(q0) = 0 integrates to

    .. math:: v(q)^2 = 2 g_0 \,[W(q) - W(q_0)], \qquad g_0 = (2R + A) P / (M c),

    W from :func:`capture_work_m`. Parameters as in :func:`nonrelativistic_dep_launch`.
    """
    p = protocol if protocol is not None else LaunchProtocol()
    g0 = _acceleration_m_s2(p.power_W, p.total_mass_kg, reflect, absorb)
    q = np.asarray(q_m, dtype=float)
    if np.any(q < p.q0_m):
        raise ValueError("q_m must be >= protocol.q0_m")
    dw = _work_difference_m(p.q0_m, np.atleast_1d(q), _capture_scale(p, diffraction), diffraction)
    return _out(np.sqrt(2.0 * g0 * dw).reshape(q.shape), q.ndim == 0)


def nonrelativistic_dep_terminal_velocity_m_s(
    protocol: LaunchProtocol | None = None,
    *,
    diffraction: DiffractionModel = "gaussian",
    reflect: float = 1.0,
    absorb: float = 0.0,
) -> float:
    r"""Terminal speed (t -> inf) of the nonrelativistic DEP sail (m/s), closed form.

    ``v_inf = sqrt(-2 g0 W(q0))`` (W(inf) = 0). As q0 -> 0 this is
    ``sqrt(2 g0 L_eff)``: the Tung-Davoyan-type "accelerate over the capture
    distance" result ``v = sqrt(2 (2 P R/(M c)) L)`` with
    ``L_eff = sqrt(pi/2) q_D`` for the Gaussian capture and ``L_eff = 2 L0``
    for [KLZ18]_'s two-regime model. Infinite for ``diffraction="none"``.
    """
    p = protocol if protocol is not None else LaunchProtocol()
    if diffraction == "none":
        return math.inf
    g0 = _acceleration_m_s2(p.power_W, p.total_mass_kg, reflect, absorb)
    w0 = float(capture_work_m(p.q0_m, _capture_scale(p, diffraction), diffraction))
    return math.sqrt(-2.0 * g0 * w0)


@dataclass(frozen=True)
class NonrelativisticDEPResult:
    """Outcome of a nonrelativistic DEP launch (:func:`nonrelativistic_dep_launch`).

    Attributes
    ----------
    delta_v_m_s : float
        Speed gained after t_F (m/s) (the sail starts at rest).
    delta_v_over_c : float
        delta_v_m_s / c.
    final_position_m : float
        q(t_F) (m).
    final_capture_fraction : float
        F(q(t_F)).
    terminal_velocity_m_s : float
        Closed-form speed as t -> inf (inf without diffraction).
    method : str
        "ivp" (DOP853) or "quadrature" (closed-form v(q), t(q) by quad, root by brentq).
    diffraction : str
        The capture model used.
    """

    delta_v_m_s: float
    delta_v_over_c: float
    final_position_m: float
    final_capture_fraction: float
    terminal_velocity_m_s: float
    method: str
    diffraction: str


def _integrate_piecewise(
    rhs: Callable[[float, NDArray[np.float64]], NDArray[np.float64]],
    t_end: float,
    y0: NDArray[np.float64],
    t_eval: NDArray[np.float64] | None,
    break_event: Callable[[float, NDArray[np.float64]], float] | None,
    rtol: float,
    atol: float | NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """DOP853 from 0 to t_end, restarting at a kink of the force (terminal event).

    Returns (t, y) at ``t_eval`` (or just at t_end when ``t_eval`` is None).
    """
    from scipy import integrate
    pts = np.array([t_end]) if t_eval is None else np.asarray(t_eval, dtype=float)
    ys = np.empty((y0.size, pts.size))
    t0, y_start = 0.0, np.asarray(y0, dtype=float)
    events = None
    if break_event is not None:
        break_event.terminal = True  # type: ignore[attr-defined]
        events = [break_event]
    filled = np.zeros(pts.size, dtype=bool)
    for _segment in range(3):
        sol = integrate.solve_ivp(
            rhs,
            (t0, t_end),
            y_start,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            dense_output=True,
            events=events,
        )
        if not sol.success:  # pragma: no cover
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        t_stop = float(sol.t[-1])
        sel = (~filled) & (pts <= t_stop)
        if sel.any():
            ys[:, sel] = sol.sol(pts[sel])
            filled |= sel
        if t_stop >= t_end or filled.all():
            break
        t0, y_start = t_stop, sol.y[:, -1]
        events = None  # the kink is crossed once
    return pts, ys


def _nonrelativistic_by_ivp(
    q0: float, tF: float, g0: float, scale: float, diffraction: DiffractionModel, rtol: float
) -> tuple[float, float]:
    """(q(t_F) m, v(t_F) m/s) of M dv/dt = g0 M F(q) by DOP853, in scaled variables (see the caller)."""
    # scaled variables: s = t / tF, x = (q - q0) / (g0 tF^2), w = v / (g0 tF)
    L = g0 * tF * tF

    def rhs(s: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        f = float(capture_fraction(q0 + L * y[0], scale, diffraction))
        return np.array([y[1], f])

    event = None
    if diffraction == "kulkarni" and scale > q0:

        def event(s: float, y: NDArray[np.float64]) -> float:  # noqa: ARG001
            return q0 + L * y[0] - scale

    _, ys = _integrate_piecewise(rhs, 1.0, np.zeros(2), None, event, rtol, np.array([1e-30, 1e-30]))
    return q0 + L * float(ys[0, -1]), g0 * tF * float(ys[1, -1])


def _nonrelativistic_by_quadrature(
    q0: float, tF: float, g0: float, scale: float, diffraction: DiffractionModel
) -> tuple[float, float]:
    """(q(t_F) m, v(t_F) m/s) from the closed-form v(q) and t(q) = int dq / v (quad), solved for t = t_F (brentq)."""
    from scipy import integrate, optimize

    if diffraction == "none":
        return q0 + 0.5 * g0 * tF * tF, g0 * tF

    def speed(q: float) -> float:
        dw = float(_work_difference_m(q0, np.array([q]), scale, diffraction)[0])
        return math.sqrt(2.0 * g0 * dw)

    def time_of(s_end: float) -> float:
        if s_end <= 0.0:
            return 0.0

        def integrand(s: float) -> float:
            if s == 0.0:
                return 2.0 / math.sqrt(2.0 * g0 * float(capture_fraction(q0, scale, diffraction)))
            return 2.0 * s / speed(q0 + s * s)

        pts = None
        if diffraction == "kulkarni" and q0 < scale < q0 + s_end * s_end:
            pts = [math.sqrt(scale - q0)]
        val, _ = integrate.quad(
            integrand, 0.0, s_end, epsabs=0.0, epsrel=1e-13, limit=400, points=pts
        )
        return val

    s_hi = math.sqrt(0.5 * g0) * tF * (1.0 + 1e-9)  # F <= 1 bounds q - q0 by g0 tF^2 / 2
    s_final = optimize.brentq(
        lambda s: time_of(s) - tF, 0.0, s_hi, xtol=1e-300, rtol=4 * _EPS, maxiter=200
    )
    q_final = q0 + s_final * s_final
    return q_final, speed(q_final)


def nonrelativistic_dep_launch(
    protocol: LaunchProtocol | None = None,
    *,
    diffraction: DiffractionModel = "gaussian",
    reflect: float = 1.0,
    absorb: float = 0.0,
    method: Literal["ivp", "quadrature"] = "ivp",
    rtol: float = 1e-12,
) -> NonrelativisticDEPResult:
    r"""Nonrelativistic single-reflection launch with diffraction (the seed's "nonrelativistic DEP").

    What is implemented (exactly)
    -----------------------------
    .. math::

        M \frac{dv}{dt} = \frac{(2R + A)\, P_0\, F(q)}{c}, \qquad \frac{dq}{dt} = v,
        \qquad q(0) = q_0,\ v(0) = 0,

    integrated to t_F; returned Delta v = v(t_F). F is the Gaussian
    optimal-focus capture ``1 - exp(-(1/2)(d_S d_DE w_L/(4 phi c q))^2)`` of
    model.md section 4 (the seed's), [KLZ18]_'s two-regime ``min((L0/q)^2,
    1)``, or 1. No Doppler factor, no gamma, no retardation (constant laser
    power, so the light time q/c does not matter once the light has arrived).

    Source and assumptions
    ----------------------
    Tung and Davoyan [TD22]_ use the nonrelativistic photon thrust
    ``F = 2 R P / c`` on a sail of reflectance R (our ``(2R + A) P / c`` with
    A = 0) and accelerate the sail while it captures the diffraction-limited
    beam, which leads to ``v ~ sqrt(2 (2 R P/(m c)) L)`` over an acceleration
    distance L (:func:`nonrelativistic_dep_terminal_velocity_m_s` gives the
    exact counterpart for the capture models here). Their text, and hence
    their equation numbers and their exact capture law, could not be
    retrieved in this environment; assumed here: (i) the seed applies their
    nonrelativistic thrust together with the seed's own Gaussian capture F(q)
    (model.md section 4); (ii) absorption pushes with A P / c; (iii) M is the
    total mass m_S (1 + eta).

    Parameters
    ----------
    protocol : LaunchProtocol, optional
        Launch parameters (default: the seed's, model.md section 8).
    diffraction : {"gaussian", "kulkarni", "none"}
        Capture model.
    reflect, absorb : float
        Sail R and A (constant).
    method : {"ivp", "quadrature"}
        "ivp": ``solve_ivp`` DOP853 at ``rtol`` (absolute tolerances scaled
        to the problem), restarted at the kink of the Kulkarni model.
        "quadrature": closed-form v(q) (:func:`nonrelativistic_dep_velocity_of_position`),
        ``t(q) = int_{q0}^{q} dq'/v(q')`` by adaptive quadrature (``quad``,
        epsrel 1e-13, substitution q' = q0 + s^2 removing the 1/sqrt
        singularity), q(t_F) by ``brentq``. The two agree to ~1e-11 (tested).
    rtol : float
        Relative tolerance of the "ivp" method.

    Returns
    -------
    NonrelativisticDEPResult
    """
    p = protocol if protocol is not None else LaunchProtocol()
    g0 = _acceleration_m_s2(p.power_W, p.total_mass_kg, reflect, absorb)
    scale = _capture_scale(p, diffraction)
    q0, tF = p.q0_m, p.t_final_s
    v_inf = nonrelativistic_dep_terminal_velocity_m_s(
        p, diffraction=diffraction, reflect=reflect, absorb=absorb
    )
    if method == "ivp":
        q_final, v_final = _nonrelativistic_by_ivp(q0, tF, g0, scale, diffraction, rtol)
    elif method == "quadrature":
        q_final, v_final = _nonrelativistic_by_quadrature(q0, tF, g0, scale, diffraction)
    else:
        raise ValueError(f"method must be 'ivp' or 'quadrature', got {method!r}")

    return NonrelativisticDEPResult(
        delta_v_m_s=v_final,
        delta_v_over_c=v_final / C_M_S,
        final_position_m=q_final,
        final_capture_fraction=float(capture_fraction(q_final, scale, diffraction)),
        terminal_velocity_m_s=v_inf,
        method=method,
        diffraction=diffraction,
    )


def nonrelativistic_dep_delta_v(
    protocol: LaunchProtocol | None = None,
    *,
    diffraction: DiffractionModel = "gaussian",
    reflect: float = 1.0,
    absorb: float = 0.0,
    method: Literal["ivp", "quadrature"] = "ivp",
) -> float:
    """Delta v (m/s) after t_F of the nonrelativistic DEP model; see :func:`nonrelativistic_dep_launch`.

    With no argument: the seed's launch protocol (model.md section 8), Gaussian
    optimal-focus diffraction, R = 1.
    """
    return nonrelativistic_dep_launch(
        protocol, diffraction=diffraction, reflect=reflect, absorb=absorb, method=method
    ).delta_v_m_s


# --------------------------------------------------------------------------
# 4. reference ODE of the instantaneous equation of motion
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class ReferenceTrajectory:
    """Numerical reference solution (:func:`reference_ode_trajectory`).

    Attributes
    ----------
    t_s : numpy.ndarray
        Lab times (s).
    beta : numpy.ndarray
        Speed over c.
    position_m : numpy.ndarray
        q (m).
    velocity_m_s : numpy.ndarray
        c beta (m/s).
    relativistic : bool
        Whether the relativistic equation (Doppler D and gamma^-3) was used.
    rtol : float
        Relative tolerance of DOP853.
    """

    t_s: NDArray[np.float64]
    beta: NDArray[np.float64]
    position_m: NDArray[np.float64]
    velocity_m_s: NDArray[np.float64]
    relativistic: bool
    rtol: float


def reference_ode_trajectory(
    t_eval_s: ArrayLike,
    *,
    power_W: float,
    mass_kg: float,
    q0_m: float = 0.0,
    reflect: float = 1.0,
    absorb: float = 0.0,
    relativistic: bool = True,
    diffraction: DiffractionModel = "none",
    capture_distance_m: float = math.inf,
    rtol: float = 1e-13,
) -> ReferenceTrajectory:
    r"""Integrate the instantaneous (no-delay) equation of motion with DOP853.

    Relativistic (model.md section 2, one component, constant power)::

        d beta/dt = (1 - beta^2)^{3/2} (1 - beta)/(1 + beta) (2R + A) P F(q) / (M c^2)

    nonrelativistic (``relativistic=False``)::

        d beta/dt = (2R + A) P F(q) / (M c^2)

    with dq/dt = c beta, beta(0) = 0, q(0) = q0. Integrated in the scaled
    variables tau = a t, x = a (q - q0)/c (a from :func:`dep_rate_per_s`) with
    ``scipy.integrate.solve_ivp(method="DOP853", rtol=rtol, atol=1e-30)``
    and evaluated with the dense output. Used to check the closed forms; for
    the instantaneous cavity model pass ``power_W = instantaneous_power_W(P0, r)``.

    Parameters
    ----------
    t_eval_s : array_like
        Increasing times >= 0 (s).
    power_W, mass_kg, q0_m, reflect, absorb
        As in :func:`dep_time_of_beta`.
    relativistic : bool
        Relativistic (default) or Newtonian equation.
    diffraction : {"none", "gaussian", "kulkarni"}
        Capture model of the direct beam (lab frequency w_L), see :func:`capture_fraction`.
    capture_distance_m : float
        q_D or L0 matching ``diffraction`` (ignored for "none").
    rtol : float
        DOP853 relative tolerance (default 1e-13).
    """
    a = dep_rate_per_s(power_W, mass_kg, reflect, absorb)
    t = np.atleast_1d(np.asarray(t_eval_s, dtype=float))
    if t.size == 0 or np.any(t < 0.0) or np.any(np.diff(t) < 0.0):
        raise ValueError("t_eval_s must be a non-empty increasing sequence of times >= 0")
    q0 = float(q0_m)
    lc = C_M_S / a

    def rhs(tau: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        beta = y[0]
        f = (
            1.0
            if diffraction == "none"
            else float(capture_fraction(q0 + lc * y[1], capture_distance_m, diffraction))
        )
        if relativistic:
            g = (1.0 - beta) ** 2.5 * math.sqrt(1.0 + beta)  # (1-b^2)^{3/2} (1-b)/(1+b)
        else:
            g = 1.0
        return np.array([g * f, beta])

    event = None
    if diffraction == "kulkarni" and capture_distance_m > q0:

        def event(tau: float, y: NDArray[np.float64]) -> float:  # noqa: ARG001
            return q0 + lc * y[1] - capture_distance_m

    tau_eval = a * t
    if tau_eval[-1] > 0.0:
        _, ys = _integrate_piecewise(rhs, float(tau_eval[-1]), np.zeros(2), tau_eval, event, rtol, 1e-30)
    else:
        ys = np.zeros((2, t.size))
    beta = ys[0]
    return ReferenceTrajectory(
        t_s=t,
        beta=beta,
        position_m=q0 + lc * ys[1],
        velocity_m_s=C_M_S * beta,
        relativistic=relativistic,
        rtol=rtol,
    )


def relativistic_dep_delta_v(
    protocol: LaunchProtocol | None = None,
    *,
    diffraction: DiffractionModel = "gaussian",
    reflect: float = 1.0,
    absorb: float = 0.0,
    round_trip_reflectance: float = 0.0,
) -> float:
    """Delta v (m/s) after t_F of the relativistic single-reflection model (reference ODE).

    The simulator's DEP mode (R_DE = 0) with a constant laser and constant
    sail R, A must reproduce this: the direct beam carries ``P0 F_up(q, w_L)``
    (model.md section 3, component 0) and pushes with ``(2R + A) D P / c``.
    ``round_trip_reflectance`` r > 0 gives the instantaneous cavity model
    instead (P0 -> P0/(1 - r), capture applied once to the total power).
    Without diffraction this equals ``c * dep_beta_of_time(t_F, ...)``.
    """
    p = protocol if protocol is not None else LaunchProtocol()
    power = instantaneous_power_W(p.power_W, round_trip_reflectance)
    traj = reference_ode_trajectory(
        [p.t_final_s],
        power_W=power,
        mass_kg=p.total_mass_kg,
        q0_m=p.q0_m,
        reflect=reflect,
        absorb=absorb,
        relativistic=True,
        diffraction=diffraction,
        capture_distance_m=_capture_scale(p, diffraction),
    )
    return float(traj.velocity_m_s[-1])
