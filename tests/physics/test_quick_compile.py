"""physics.quick_compile: numba's compile-option records compare, hash and list their values as numba's own
methods do while the shortcuts are on, a function compiles to the same code with them as without, and numba's
methods are back after (nested blocks too)."""

from __future__ import annotations

import re

import numba
import numpy as np
from numba.core import targetconfig
from numba.core.compiler import Flags
from numba.core.types import functions

from mdep_env.physics import quick_compile as qc


class _Other(targetconfig.TargetConfig):
    """A second record class: records of different classes compare in full."""

    nrt = targetconfig.Option(type=bool, default=False, doc="as Flags.nrt")


def _records() -> list[targetconfig.TargetConfig]:
    out: list[targetconfig.TargetConfig] = [Flags()]
    for setting in ({"nrt": True}, {"nrt": False}, {"nrt": True, "no_cpython_wrapper": True},
                    {"release_gil": True}, {"error_model": "numpy"}, {"error_model": "python"},
                    {"nrt": True, "release_gil": True, "no_cfunc_wrapper": True}):
        f = Flags()
        for k, v in setting.items():
            setattr(f, k, v)
        out.append(f)
    out.append(_Other())
    o = _Other()
    o.nrt = True
    out.append(o)
    return out


def _observed(records: list[targetconfig.TargetConfig]) -> tuple:
    return ([[a == b for b in records] for a in records], [[a != b for b in records] for a in records],
            [hash(a) for a in records], [a.values() for a in records])


def _assert_numbas_own() -> None:
    for cls, name, fn in qc._ORIGINAL:
        assert cls.__dict__.get(name) is fn, (cls, name)


def test_records_give_numbas_answers_and_numba_is_restored():
    records = _records()
    before = _observed(records)
    # the explicit default (nrt=False) equals the unset record, a set option does not
    assert before[0][0][2] and not before[0][0][1]
    with qc.quick_compile():
        assert targetconfig.TargetConfig.__eq__ is qc._eq
        during = _observed(records)
        with qc.quick_compile():
            pass
        assert functions.Function.get_call_type is qc._memo_get_call_type  # the outer block still runs
    _assert_numbas_own()
    assert not qc._MEMO
    assert during == before


def _kernel_like(a, b, n):
    s = 0.0
    for i in range(n):
        s += a[i, 0] * b[i] - max(a[i, 1], 0.5) / (1.0 + abs(b[i]))
    t = (s, n)
    return t[0] * 2 + a[0, 1] + a[n - 1, 1]


def _ir(dispatcher) -> str:
    """The function's LLVM IR with numba's per-dispatcher symbol names blanked."""
    return re.sub(r"_ZN[0-9A-Za-z_$]+", "SYM", dispatcher.inspect_llvm(dispatcher.signatures[0]))


def test_same_compiled_code_with_the_shortcuts_as_without():
    a = np.arange(12.0).reshape(6, 2)
    b = np.linspace(-1.0, 1.0, 6)
    plain = numba.njit(_kernel_like)
    want = plain(a, b, 6)
    with qc.quick_compile():
        quick = numba.njit(_kernel_like)
        got = quick(a, b, 6)
        assert qc._MEMO  # resolutions were kept (the shortcut ran)
    _assert_numbas_own()
    assert got == want
    assert _ir(quick) == _ir(plain)


def test_a_numba_release_not_verified_gets_numbas_own_methods(monkeypatch):
    monkeypatch.setattr(numba, "__version__", "0.99.0")
    before = targetconfig.TargetConfig.__dict__["values"]
    with qc.quick_compile():
        assert targetconfig.TargetConfig.__dict__["values"] is before
        assert "get_call_type" not in functions.Function.__dict__
