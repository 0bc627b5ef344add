"""The kernel's Lagrange weights (tuples, inlined into the hot paths): exact on cubics."""

from __future__ import annotations

import numpy as np

from mdep_env.physics import kernel as K


def test_lagrange4_reproduces_a_cubic_and_its_slope():
    nodes = (0.3, 0.7, 1.9, 2.2)
    coef = np.array([0.5, -1.25, 2.0, 0.75])  # c0 + c1 x + c2 x^2 + c3 x^3
    vals = np.polyval(coef[::-1], nodes)
    dcoef = np.polyder(coef[::-1])
    for x in np.linspace(0.0, 2.5, 11):
        w = K.lagrange4(*nodes, x)
        ws = K.lagrange4_slope(*nodes, x)
        assert abs(sum(w) - 1.0) < 1e-13 and abs(sum(ws)) < 1e-12
        assert abs(float(np.dot(w, vals)) - np.polyval(coef[::-1], x)) < 1e-12
        assert abs(float(np.dot(ws, vals)) - np.polyval(dcoef, x)) < 1e-11
    assert K.lagrange4(*nodes, nodes[2]) == (0.0, 0.0, 1.0, 0.0)
