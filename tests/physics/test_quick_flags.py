"""first_compile.quick_flags: numba's compile-option records compare, hash and list their values as numba's own
methods do while it is active, and numba's methods are back after it (nested blocks too)."""

from __future__ import annotations

from numba.core import targetconfig
from numba.core.compiler import Flags

from mdep_env.physics.first_compile import _ORIGINAL, quick_flags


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


def test_same_answers_as_numbas_methods_and_restored_after():
    records = _records()
    before = _observed(records)
    # the explicit default (nrt=False) equals the unset record, a set option does not
    assert before[0][0][2] and not before[0][0][1]
    with quick_flags():
        assert targetconfig.TargetConfig.__eq__ is not _ORIGINAL["__eq__"]
        during = _observed(records)
        with quick_flags():
            pass
        assert targetconfig.TargetConfig.__eq__ is not _ORIGINAL["__eq__"]  # the outer block still runs
    for name, fn in _ORIGINAL.items():
        assert targetconfig.TargetConfig.__dict__[name] is fn
    assert during == before
