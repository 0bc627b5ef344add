"""The Dormand-Prince 5(4) pair: its tableau, error estimate and dense output; the quadrature nodes of the history.

Hairer, Norsett, Wanner, Solving ODEs I, section II.5 (the tableau) and II.6 (``contd5``, the
continuous extension). Pure functions of the stage derivatives: nothing here knows the cavity.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from mdep_env.physics.kernel.layout import I_ARR, I_GDEP, I_GLOST, IB, IQ, S_REJ_B, S_REJ_E, S_REJ_Q, SMALL_PIECE

A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = -71 / 57600, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40
C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
D1, D3, D4 = -12715105075 / 11282082432, 87487479700 / 32700410799, -10690763975 / 1880347072
D5, D6, D7 = 701980252875 / 199316789632, -1453857185 / 822651844, 69997945 / 29380423

# Lobatto 4-point nodes on [0, 1]: the samples of a history piece
L1 = 0.5 - 0.5 / math.sqrt(5.0)
L2 = 0.5 + 0.5 / math.sqrt(5.0)

# Gauss-Legendre 5-point on [0, 1]: the energy of a history piece
GL_X = np.array([0.04691007703066800, 0.23076534494715845, 0.5, 0.76923465505284155, 0.95308992296933200])
GL_W = np.array([0.11846344252809454, 0.23931433524968324, 0.28444444444444444, 0.23931433524968324,
                 0.11846344252809454])


@numba.njit(**SMALL_PIECE)
def rk_error(h, y, ynew, ks, rtol):
    """Error norm of a Dormand-Prince step of ``h`` from ``y`` to ``ynew`` (stage derivatives ``ks``), and its cause.

    The trajectory (q, beta) is controlled relative to itself; the light the ground processes
    (lost and re-emitted energies) is read from stored pieces that can be much shorter than the
    step, so its quadrature is controlled too, relative to the energy arrived so far. A step
    reaching beta >= 1 (or not finite) has norm 1e10. Returns ``(norm, S_REJ_* index)``.
    """
    k1, _k2, k3, k4, k5, k6, k7 = ks
    if ynew[IB] >= 1.0 or not math.isfinite(ynew[IB]):
        return 1e10, S_REJ_B
    eq = h * (E1 * k1[IQ] + E3 * k3[IQ] + E4 * k4[IQ] + E5 * k5[IQ] + E6 * k6[IQ] + E7 * k7[IQ])
    eb = h * (E1 * k1[IB] + E3 * k3[IB] + E4 * k4[IB] + E5 * k5[IB] + E6 * k6[IB] + E7 * k7[IB])
    sq = rtol * max(abs(y[IQ]), abs(ynew[IQ]))
    sb = rtol * max(abs(y[IB]), abs(ynew[IB])) + 1e-300
    err = max(abs(eq) / sq, abs(eb) / sb)
    cause = S_REJ_Q if abs(eq) / sq >= abs(eb) / sb else S_REJ_B
    se = rtol * max(ynew[I_ARR], 1e-300)
    for ii in (I_GLOST, I_GDEP):
        ee = h * (E1 * k1[ii] + E3 * k3[ii] + E4 * k4[ii] + E5 * k5[ii] + E6 * k6[ii] + E7 * k7[ii])
        if abs(ee) / se > err:
            err = abs(ee) / se
            cause = S_REJ_E
    return err, cause


@numba.njit(cache=True)
def dense(y0, y1, k1, k3, k4, k5, k6, k7, h, th, out, n):
    """Dormand-Prince 4th-order continuous extension of the first ``n`` state entries at fraction ``th``.

    Hairer, Norsett, Wanner, Solving ODEs I, section II.6 (``contd5``). A cubic Hermite through the
    step's ends is one order lower: its error, not the Runge-Kutta one, then sets the history samples
    and the band-edge crossings.
    """
    th1 = 1.0 - th
    for i in range(n):
        r2 = y1[i] - y0[i]
        r3 = h * k1[i] - r2
        r4 = r2 - h * k7[i] - r3
        r5 = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])
        out[i] = y0[i] + th * (r2 + th1 * (r3 + th * (r4 + th1 * r5)))


@numba.njit(cache=True)
def kink_quadrature_error(a):
    """Error of the Dormand-Prince 5th-order quadrature over a unit step of max(0, x - a).

    The integrand's slope jumps by 1 at the fraction ``a`` of the step. Multiplied by the slope
    jump (W/s) and h^2 it is the energy error (J) of a step that straddles such a kink; the embedded
    4th-order estimate sees 1-15 % of it (median 5 %), so a kink must be found, not estimated.
    """
    e = 0.5 * (1.0 - a) ** 2
    e -= B3 * max(0.0, C3 - a) + B4 * max(0.0, C4 - a) + B5 * max(0.0, C5 - a) + B6 * (1.0 - a)
    return abs(e)
