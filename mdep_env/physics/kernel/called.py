"""Called (not inlined) compiled copies of the mirror and capture-fraction helpers, for the kernel's colder call sites.

:func:`mdep_env.core.mirrors.mirror_ra`, :func:`mdep_env.physics.diffraction.f_up` and ``f_down`` are
numba-inlined where they are called (``inline="always"``): on the env step's hot path, in
:func:`mdep_env.physics.kernel.rhs.evaluate`, that is worth ~8 % of the step (called there, the step was
0.94x as fast; ``benchmarks/bench_env.py --only compare``). But numba inlines by copying the helper's
code, and a capture fraction's four helpers, at every call site, on every cold first run; at the sites
that run seldom (the kink scan at piece junctions, the ledger's window, the lumped tail's test, which
never runs in the env's tasks) these copies of the same source are called instead
(``benchmarks/bench_first_run.py``). Same source, same arithmetic: results bit for bit the same.
They are not cached themselves (numba's cache keys would not tell them from the inlined originals):
their code is cached inside their callers'.
"""

from __future__ import annotations

import numba

from mdep_env.core.mirrors import mirror_ra
from mdep_env.physics.diffraction import f_down, f_up
from mdep_env.physics.kernel.layout import PIECE

__all__ = ["f_down_called", "f_up_called", "mirror_ra_called"]

_CALLED = {k: v for k, v in PIECE.items() if k != "cache"}  # the kernel's pieces' options, not cached
mirror_ra_called = numba.njit(**_CALLED)(mirror_ra.py_func)
f_up_called = numba.njit(**_CALLED)(f_up.py_func)
f_down_called = numba.njit(**_CALLED)(f_down.py_func)
