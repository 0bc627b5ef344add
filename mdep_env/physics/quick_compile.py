"""Two shortcuts inside numba's compiler for a cold compile: the same answers as numba's own code, found faster.

A cold ``gym.make`` compiles the simulator's kernel, and a third of numba's time went into two
pieces of bookkeeping that answer the same questions again and again (``benchmarks/bench_first_run.py``):

* **The compile options' records** (``numba.core.targetconfig.TargetConfig``, the ``Flags`` of a
  compile) key numba's cache of each overload's implementation, and every resolution of an operator
  tries each of its overloads against that cache: ~250,000 ``Flags.values()`` calls in a cold make,
  each reading its 22 options through one property apiece, were ~12 s of a ~33 s compile.
  Replaced by :func:`_values`, :func:`_eq`, :func:`_hash`: the same results, fewer steps.
* **Function-type resolution** (``numba.core.types.Function.get_call_type``): numba types
  ``a[i]``, ``x * y``, ... by trying the operator's templates in order, every time it meets the
  expression (each pass of type inference, then again when lowering): ~9,900 resolutions of ~600
  distinct ones. :func:`_memo_get_call_type` keeps the answer of a resolution whose winning template
  is numba's plain kind (its implementation key the template's own, so not an overload compiled for
  the present options, whose answer is left to numba each time) and hands it out again for the same
  function, argument types, target and template list; failures are not kept.

:func:`quick_compile` applies both for the duration of a block (the first run's
:func:`mdep_env.physics.first_compile.compile_notice`) and puts numba's own methods back after, so
nothing else in the process sees a changed numba. It applies nothing if numba's classes lack what the
replacements are built on. The compiled code is the same (``tests/physics/test_quick_compile.py``
compiles a function both ways and compares the machine code; the kernel's digests hold).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numba
from numba.core import targetconfig
from numba.core.target_extension import get_local_target
from numba.core.types import functions

__all__ = ["quick_compile"]


def _values(self: Any) -> dict[str, Any]:
    """``TargetConfig.values``: every option's value, the default where unset (read from the dict, not
    through one property per option)."""
    explicit = self._values
    return {k: explicit.get(k, option.default) for k, option in self.options.items()}


def _explicit(self: Any) -> dict[str, Any]:
    """The options set to something other than their default: equal for two records of one class exactly
    when their :func:`_values` are."""
    return {k: v for k, v in self._values.items() if v != self.options[k].default}


def _eq(self: Any, other: Any) -> Any:
    """``TargetConfig.__eq__`` (equal values of every option), without building the records' full dicts."""
    if self is other:
        return True
    if not isinstance(other, targetconfig.TargetConfig):
        return NotImplemented
    if type(self) is type(other):
        return self._values == other._values or _explicit(self) == _explicit(other)
    return _values(self) == _values(other)


def _hash(self: Any) -> int:
    """``TargetConfig.__hash__``: numba's hashes the sorted option names (the sorted keys of ``values()``)."""
    return hash(tuple(sorted(self.options)))


_BASE_GET_CALL_TYPE = functions.BaseFunction.get_call_type
_MEMO: dict[tuple, Any] = {}  # (function type, target, typing context, argument types, keywords, templates) -> sig


def _memo_get_call_type(self: Any, context: Any, args: Any, kws: Any) -> Any:
    """``Function.get_call_type``, its answer kept where numba's plain templates gave it (see the module)."""
    try:
        key = (self, get_local_target(context), context, tuple(args), tuple(kws.items()), len(self.templates))
        sig = _MEMO.get(key)
    except TypeError:  # an unhashable argument type: numba's own resolution
        return _BASE_GET_CALL_TYPE(self, context, args, kws)
    if sig is not None:
        return sig
    sig = _BASE_GET_CALL_TYPE(self, context, args, kws)
    if sig is not None:
        impl = self._impl_keys.get(sig.args)
        if any(impl is getattr(t, "key", None) for t in self.templates):
            _MEMO[key] = sig
    return sig


_QUICK = ((targetconfig.TargetConfig, "values", _values), (targetconfig.TargetConfig, "__eq__", _eq),
          (targetconfig.TargetConfig, "__hash__", _hash), (functions.Function, "get_call_type", _memo_get_call_type))
_ORIGINAL = [(cls, name, cls.__dict__.get(name)) for cls, name, _fn in _QUICK]
_DEPTH = [0]
VERIFIED = ("0.68.",)
"""The numba releases whose compiled kernel was checked equal with and without the shortcuts
(``tests/physics/test_quick_compile.py``, the digests); any other runs numba's own code, since the
replacements mirror private methods that a release may change without breaking their names."""


def _usable() -> bool:
    """numba still has what the replacements are built on (else they are not applied)."""
    tc = targetconfig.TargetConfig
    return (numba.__version__.startswith(VERIFIED)
            and all(tc.__dict__.get(n) is not None for n in ("values", "__eq__", "__hash__"))
            and "_values" in getattr(tc, "__slots__", ()) and "get_call_type" not in functions.Function.__dict__
            and "_impl_keys" in _BASE_GET_CALL_TYPE.__code__.co_names)


@contextmanager
def quick_compile() -> Iterator[None]:
    """numba's compiler with the module's two shortcuts while the block runs; numba's own methods after
    (nested blocks restore once, at the outermost exit; the kept resolutions are dropped then)."""
    if not _usable() and _DEPTH[0] == 0:
        yield
        return
    if _DEPTH[0] == 0:
        for cls, name, fn in _QUICK:
            setattr(cls, name, fn)
    _DEPTH[0] += 1
    try:
        yield
    finally:
        _DEPTH[0] -= 1
        if _DEPTH[0] == 0:
            _MEMO.clear()
            for cls, name, fn in _ORIGINAL:
                if fn is None:
                    delattr(cls, name)
                else:
                    setattr(cls, name, fn)
