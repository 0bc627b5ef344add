"""The first run's one line (mdep_env.physics.first_compile): printed when the cache is cold, not when it is warm."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    import numba
    from mdep_env.physics.first_compile import compile_notice, is_cached

    @numba.njit(cache=True)
    def twice(x):
        return 2.0 * x

    import gc
    print("cached before:", is_cached(twice))
    with compile_notice(twice, "a test function", "1 s"):
        print("collector on while compiling:", gc.isenabled())
        twice(1.0)
    print("collector on after:", gc.isenabled())
    with compile_notice(twice, "a test function", "1 s"):  # looked at once per process
        twice(2.0)
    print("cached after:", is_cached(twice))
""")


def _run(tmp_path: Path, cache: Path) -> subprocess.CompletedProcess:
    script = tmp_path / "probe.py"
    script.write_text(_SCRIPT)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    return subprocess.run([sys.executable, str(script), str(ROOT)], env=env, capture_output=True, text=True,
                          check=True, timeout=120)


def test_one_line_on_a_cold_cache_none_on_a_warm_one(tmp_path):
    cache = tmp_path / "cache"
    cold = _run(tmp_path, cache)
    assert "cached before: False" in cold.stdout and "cached after: True" in cold.stdout
    # the cyclic collector is paused while a cold cache compiles, and back on after
    assert "collector on while compiling: False" in cold.stdout and "collector on after: True" in cold.stdout
    lines = [ln for ln in cold.stderr.splitlines() if ln.startswith("mdep_env: compiling")]
    assert lines == [f"mdep_env: compiling a test function (first run only, about 1 s; cached in {cache}, "
                     "NUMBA_CACHE_DIR moves it)"]
    warm = _run(tmp_path, cache)
    assert "cached before: True" in warm.stdout
    assert "collector on while compiling: True" in warm.stdout
    assert "mdep_env: compiling" not in warm.stderr
