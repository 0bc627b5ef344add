"""The one line a first run prints while numba compiles the simulator (instead of sitting silent).

numba compiles the kernels on their first call and caches the machine code on disk (``cache=True``):
in the ``__pycache__`` folders beside the package's sources, or, where those are not writable, in a
user cache folder; ``NUMBA_CACHE_DIR`` moves it (numba's own setting). A later process loads the
cache in about a second. :func:`compile_notice` prints one line to stderr when the cache for the
compiled function it guards is missing or stale (the first run, or a changed source); it looks
once per process and function (later calls cost a set lookup). While it compiles, Python's cyclic
garbage collector is paused and numba's compiler takes two shortcuts
(:func:`mdep_env.physics.quick_compile.quick_compile`).
"""

from __future__ import annotations

import gc
import os
import sys
from contextlib import contextmanager
from typing import Any

import numba

from mdep_env.physics.quick_compile import quick_compile

__all__ = ["cache_dir", "compile_notice", "is_cached"]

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
        with quick_compile():
            yield
    finally:
        if paused:
            gc.enable()
