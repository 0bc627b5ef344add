"""Capture fractions of Gaussian beams between the array (M_DE) and the sail (model.md section 4).

A Gaussian beam of 1/e^2 intensity radius ``w`` on a circular mirror of
diameter ``d`` delivers ``F = 1 - exp(-(1/2) (d / w)^2)``. An emitter of
diameter ``d_tx`` launches a beam of waist radius ``W = d_tx / (2 phi)``; with
Rayleigh range ``z_R = omega W^2 / (2 c)`` and focus distance ``z_f`` the radius
at distance ``z`` is ``w(z) = W sqrt((1 - z/z_f)^2 + (z/z_R)^2)``.

Modes (integer codes used by the compiled kernel):

* ``NONE`` (0): F = 1.
* ``GAUSSIAN`` (1): optimal focus z_f = z (the seed's model), the same
  expression up and down, ``F = 1 - exp(-(1/2) (d_S d_DE omega / (4 phi c q))^2)``.
* ``GAUSSIAN_FOCUS`` (2): the array and M_DE focus at ``z_f = focus_ratio * q``
  (q: the sail's distance when the light arrives); the flat sail re-emits as an
  unfocused emitter (z_f = infinity) of diameter d_S.
* ``KULKARNI`` (3): the two-regime model of Kulkarni, Lubin & Zhang,
  Astron. J. 155, 155 (2018): ``f = min{(d_DE d_S omega / (4 pi 1.22 c q))^2, 1}``.
"""

from __future__ import annotations

import math

import numba

from mdep_env.core.constants import C_M_S

NONE = 0
GAUSSIAN = 1
GAUSSIAN_FOCUS = 2
KULKARNI = 3

MODES = {"none": NONE, "gaussian": GAUSSIAN, "gaussian_focus": GAUSSIAN_FOCUS, "kulkarni": KULKARNI}


@numba.njit(cache=True, inline="always")
def capture_gaussian(d_rx_m: float, radius_m: float) -> float:
    """Fraction of a Gaussian beam of 1/e^2 radius ``radius_m`` caught by a disc of diameter ``d_rx_m``."""
    x = d_rx_m / radius_m
    return -math.expm1(-0.5 * x * x)


@numba.njit(cache=True, inline="always")
def beam_radius_m(z_m: float, omega: float, d_tx_m: float, phi: float, z_focus_m: float) -> float:
    """1/e^2 radius at distance ``z_m`` of a beam from an emitter of diameter ``d_tx_m`` focused at ``z_focus_m``.

    ``z_focus_m = inf`` is an unfocused (collimated-waist) emitter.
    """
    w0 = d_tx_m / (2.0 * phi)
    z_r = omega * w0 * w0 / (2.0 * C_M_S)
    a = 1.0 - z_m / z_focus_m
    b = z_m / z_r
    return w0 * math.sqrt(a * a + b * b)


@numba.njit(cache=True, inline="always")
def f_optimal(q_m: float, omega: float, d_s_m: float, d_de_m: float, phi: float) -> float:
    """Seed's optimal-focus capture fraction F_up = F_down."""
    x = d_s_m * d_de_m * omega / (4.0 * phi * C_M_S * q_m)
    return -math.expm1(-0.5 * x * x)


@numba.njit(cache=True, inline="always")
def f_kulkarni(q_m: float, omega: float, d_s_m: float, d_de_m: float) -> float:
    """Kulkarni et al. (2018) two-regime capture fraction."""
    x = d_de_m * d_s_m * omega / (4.0 * math.pi * 1.22 * C_M_S * q_m)
    return min(x * x, 1.0)


@numba.njit(cache=True, inline="always")
def f_up(mode: int, q_m: float, omega: float, d_s_m: float, d_de_m: float, phi: float,
         focus_ratio: float) -> float:
    """Fraction of the beam leaving the array (or M_DE) that lands on the sail at distance ``q_m``."""
    if mode == NONE:
        return 1.0
    if mode == GAUSSIAN:
        return f_optimal(q_m, omega, d_s_m, d_de_m, phi)
    if mode == GAUSSIAN_FOCUS:
        return capture_gaussian(d_s_m, beam_radius_m(q_m, omega, d_de_m, phi, focus_ratio * q_m))
    return f_kulkarni(q_m, omega, d_s_m, d_de_m)


@numba.njit(cache=True, inline="always")
def f_down(mode: int, q_m: float, omega: float, d_s_m: float, d_de_m: float, phi: float) -> float:
    """Fraction of the beam reflected by the sail (at distance ``q_m``) that lands on M_DE."""
    if mode == NONE:
        return 1.0
    if mode == GAUSSIAN:
        return f_optimal(q_m, omega, d_s_m, d_de_m, phi)
    if mode == GAUSSIAN_FOCUS:
        return capture_gaussian(d_de_m, beam_radius_m(q_m, omega, d_s_m, phi, math.inf))
    return f_kulkarni(q_m, omega, d_s_m, d_de_m)
