"""The one line a first run prints while numba compiles the simulator (instead of sitting silent).

numba compiles the kernels on their first call and caches the machine code on disk (``cache=True``):
in the ``__pycache__`` folders beside the package's sources, or, where those are not writable, in a
user cache folder; ``NUMBA_CACHE_DIR`` moves it (numba's own setting). A later process loads the
cache in about a second. :func:`compile_notice` prints one line to stderr when the cache for the
compiled function it guards is missing or stale (the first run, or a changed source); it looks
once per process and function (later calls cost a set lookup). While it compiles, Python's cyclic
garbage collector is paused, and numba's compile-option records compare faster (:func:`quick_flags`).
"""

from __future__ import annotations

import gc
import os
import sys
from contextlib import contextmanager
from typing import Any

import numba
from numba.core import targetconfig

__all__ = ["cache_dir", "compile_notice", "is_cached", "quick_flags"]

_CHECKED: set[str] = set()  # functions whose cache was looked at in this process


def cache_dir(func: Any) -> str:
    """Where numba keeps (or will keep) the compiled cache of a ``cache=True`` function."""
    if numba.config.CACHE_DIR:
        return str(numba.config.CACHE_DIR)
    try:
        return os.path.dirname(func._cache._cache_path)
    except AttributeError:  # a numba without this private attribute: its documented default
        return os.path.join(os.path.dirname(func.py_func.__code__.co_filename), "__pycache__")


def is_cached(func: Any) -> bool:
    """Whether ``func`` (a ``cache=True`` dispatcher) has compiled code cached for its present source.

    Reads numba's cache index (a private API: a numba that changed it counts as not cached, so
    the notice is printed rather than missed).
    """
    try:
        return bool(func._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - any failure to read the index means "will compile"
        return False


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


_QUICK = {"values": _values, "__eq__": _eq, "__hash__": _hash}
_ORIGINAL = {name: targetconfig.TargetConfig.__dict__.get(name) for name in _QUICK}
_QUICK_DEPTH = [0]


@contextmanager
def quick_flags():
    """numba's compile-option records (``numba.core.targetconfig.TargetConfig``, the ``Flags`` of each
    compile) compared and hashed by the same rules, faster, while the block runs; numba's own after.

    numba keys its cache of each overload's implementation by the compile's ``Flags``, and every
    resolution of an operator (``getitem``, ``mul``, ...) tries each of its overloads against that
    cache: about 250,000 ``Flags.values()`` calls in a cold ``gym.make``, each reading its 22 options
    through one property apiece, were ~12 s of a ~33 s compile (``benchmarks/bench_first_run.py``).
    The replacements return what numba's would: ``values`` reads the same dict with the same defaults,
    ``__eq__`` compares the options that differ from their defaults (equal exactly when every option's
    value is; a record of another class compares in full), ``__hash__`` is numba's (the sorted option
    names). Applied only if numba's class still has the three methods and the ``_values``/``options``
    it is built on; nested blocks restore once, at the outermost exit.
    """
    usable = all(_ORIGINAL.values()) and "_values" in getattr(targetconfig.TargetConfig, "__slots__", ())
    if not usable:
        yield
        return
    if _QUICK_DEPTH[0] == 0:
        for name, fn in _QUICK.items():
            setattr(targetconfig.TargetConfig, name, fn)
    _QUICK_DEPTH[0] += 1
    try:
        yield
    finally:
        _QUICK_DEPTH[0] -= 1
        if _QUICK_DEPTH[0] == 0:
            for name, fn in _ORIGINAL.items():
                setattr(targetconfig.TargetConfig, name, fn)


@contextmanager
def compile_notice(func: Any, what: str, about: str):
    """Print one line if ``func`` is not cached yet: ``what`` is being compiled, first run only, ``about`` long."""
    key = f"{func.py_func.__module__}.{func.py_func.__qualname__}"
    if key in _CHECKED:
        yield
        return
    _CHECKED.add(key)
    if is_cached(func):
        yield
        return
    print(f"mdep_env: compiling {what} (first run only, about {about}; cached in {cache_dir(func)}, "
          "NUMBA_CACHE_DIR moves it)", file=sys.stderr, flush=True)
    # numba's compile makes millions of short-lived objects, and the cyclic collector's passes over
    # them were 3-8 % of a cold compile's CPU (benchmarks/bench_first_run.py); it is paused for the
    # compile (~130 MB more at the peak) and runs again after it
    paused = gc.isenabled()
    gc.disable()
    try:
        with quick_flags():
            yield
    finally:
        if paused:
            gc.enable()
