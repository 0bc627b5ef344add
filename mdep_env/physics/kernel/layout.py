"""What the kernel's flat arrays hold: the state vector, the parameters, the integrator scalars, the statuses.

The arrays are owned by :class:`mdep_env.physics.cavity.Simulator` (and, through it, by the batched
env); the indices below are the one place their layout is written down.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

# State vector y ----------------------------------------------------------
IQ = 0  # sail distance q, m
IB = 1  # beta
I_ARR = 2  # energy arriving at the sail plane (before spill), J
I_SPILL = 3  # energy that missed the sail (F_up < 1), J
I_ABS = 4  # energy absorbed by the sail, J
I_TRANS = 5  # energy transmitted through the sail, J
I_REFL = 6  # energy reflected by the sail, J
I_GLOST = 7  # energy lost at the ground (missed M_DE or not reflected), processed up to v, J
I_GDEP = 8  # energy re-emitted by M_DE, processed up to v, J
NY = 9

# Parameters -------------------------------------------------------------
P_M = 0  # total mass, kg
P_WL = 1  # laser angular frequency, rad/s
P_K = 2  # power exponent k
P_DELAY = 3  # 0 exact, 1 approximate
P_DIFF = 4  # diffraction mode
P_DS = 5  # sail diameter, m
P_DDE = 6  # array diameter, m
P_PHI = 7
P_B = 8  # fill factor
P_RTOL = 9
P_PTOL = 10  # absolute drop tolerance, W
P_HMAX = 11  # max step, s
P_DOPP = 12  # 1: Doppler shift in the recursion
P_P0 = 13  # maximum laser power, W
P_THERM = 14  # 1: thermal table present
P_MERGE = 15  # components beyond this many may be lumped into one tail (0: never)
P_TF = 16  # the launch's final sail time, s (the lumping's look-ahead)
NPAR = 17

# Integrator scalars -------------------------------------------------------
S_V = 0  # current ground time v, s
S_H = 1  # proposed step, s
S_DROP = 2  # dropped energy, J
S_TMAX = 3  # peak temperature, K
S_NCREATED = 4  # components that ever carried power
S_NSTEP = 5
S_NREJ = 6
S_NEVAL = 7
S_FSAL = 8  # 1 if k1 holds the right-side derivative at v
S_FRHEAD = 9  # index of the next pending front
S_NFR = 10  # number of fronts stored
S_NPC = 11  # number of pieces stored
S_HINT = 12  # piece search hint
S_NREC = 13  # records stored
S_T_NODE = 14  # temperature at the current node, K
S_HEAT = 15  # absorbed (sail-frame) power at the node, W
S_PSAIL = 16  # beam power at the sail at the node, W
S_NALIVE = 17  # live components at the node
S_FORCE = 18  # force at the node, N
S_NCOMP0 = 19  # components at the sail at the step start (right limit)
S_TPEAK_STEP = 20  # peak temperature since the last reset_peak, K
S_REJ_Q = 21  # rejections decided by the Runge-Kutta estimate of q
S_REJ_B = 22  # ... of beta (or beta >= 1)
S_REJ_E = 23  # ... of the ground-energy quadrature
S_REJ_H = 24  # rejections by the history-interpolant check
S_ERRPREV = 25  # error norm of the previous accepted step
S_REJFLAG = 26  # 1 if the step now being taken followed a rejection
S_MERR = 27  # bound on the energy a lumped tail misplaced at a mirror edge, J
S_NMERGE = 28  # components absorbed into a lumped tail
S_LUMPN = 29  # slots the pieces keep after lumping until the next front (0: decide at the next piece; -1: none)
S_NZERO = 30  # zero-length steps taken in a row at the present node
NS = 31
ZERO_STEPS_MAX = 1000  # more zero-length steps than this at one node: the events never clear, fail

# Per-sample channels of smp (see rhs.evaluate) and of aux; the sample slots of a step
NSMP = 7
NAUX = 5

# Statuses of advance (the caller enlarges the full array and calls again on ST_GROW_*)
ST_DONE = 0
ST_GROW_PIECES = 1
ST_GROW_COMPS = 2
ST_GROW_FRONTS = 3
ST_GROW_REC = 4
ST_FAIL = 5
ST_STUCK = 6
GO_ON = -1  # (internal) no status yet: take the next step

EPS_SIDE = 1e-11  # one-sided limits: a relative frequency offset beyond the dense-output error

# Typed (not literal) constant arguments: numba compiles a callee once per literal value it is
# called with, and literal sides, slots and flags made several copies of the right-hand side and of
# the piece search, most of a cold first run's compile time (benchmarks/bench_first_run.py --profile).
# A numpy scalar global is typed int64 / bool, not Literal.
RIGHT, INSIDE, LEFT = np.int64(1), np.int64(0), np.int64(-1)
YES, NO = np.bool_(True), np.bool_(False)
SLOT_START, SLOT_INNER, SLOT_END, SLOT_MID = np.int64(0), np.int64(1), np.int64(3), np.int64(4)
NO_BAND = np.int64(0)  # nbst = 0: no frozen band statuses
ZERO = np.int64(0)  # a counter's start: ``n = 0`` types n Literal[int](0) until unified, and a callee it
# reaches first is compiled once more for that literal (lump_tail was, from store.piece_keys' ``keep``)

COMPILED_ONLY = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
"""numba options of a function only compiled code calls: no Python entry. numba otherwise builds, lowers,
optimises and compiles a CPython wrapper (unboxing every argument: for ~20 arrays, some in tuples, a
large function) and a C wrapper for each compiled function; for the kernel's pieces that was ~20 % of a
cold first run's compile (``benchmarks/bench_first_run.py``). Such a function cannot be called from
Python: called from Python it crashes the interpreter (numba gives it no entry to check the call), so
a test calls :func:`python_entry` of it."""


def python_entry(piece: Any) -> Any:
    """A copy of a :data:`COMPILED_ONLY` kernel function that Python can call, for tests: the same source,
    compiled (on its first call, not cached: numba's cache keys ignore the wrapper options) with the
    CPython entry the kernel's own copy lacks."""
    drop = {"no_cpython_wrapper", "no_cfunc_wrapper", "cache", "nopython"}
    return numba.njit(**{k: v for k, v in piece.targetoptions.items() if k not in drop})(piece.py_func)

PIECE = {"cache": True, "nogil": True, "_nrt": False, **COMPILED_ONLY}
"""numba options of the stepper's pieces that do real work (they call the right-hand side or scan the
history): compiled once each and called, from compiled code only. They allocate nothing, so they run
without reference counting (of their ~20 array arguments each); the scratch is the caller's
(``step.new_scratch``). Every kernel function only compiled code calls has these options (the
right-hand side, the limits, the history's look-ups, the lumped tail, ``called``'s copies): numba
compiles an overload a function uses (``max``, ``min``, ...) once per set of compile options, and
five sets compiled ``max``/``min``'s implementation 21 times in a cold make
(``benchmarks/bench_first_run.py --profile``)."""
SMALL_PIECE = {"cache": True, "nogil": True, "_nrt": False, "inline": "always"}
"""numba options of the small pieces, inlined where they are called: a call passes every array of its
bundles (~10 machine words an array), which for a piece of a few lines costs more than its work
(all pieces called: 0.92x the unsplit kernel's speed; ``benchmarks/bench_env.py --only compare``).
(Inlined, they are never compiled on their own in the kernel; they keep their Python entry for the tests.)"""
