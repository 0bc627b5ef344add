"""Start-up: ``import mdep_env`` and ``mdep simulate`` load only what they use (timings: benchmarks/bench_startup.py)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np

HEAVY = ("gymnasium", "scipy.optimize", "scipy.special", "matplotlib", "torch", "mdep_env.optics")


def _modules_after(code: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", code + f"\nimport json, sys; print(json.dumps({{m: m in sys.modules for m in {HEAVY!r}}}))"],
        capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_mdep_env_loads_no_gymnasium_and_registers_when_it_comes():
    assert not any(_modules_after("import mdep_env").values())
    out = subprocess.run(
        [sys.executable, "-c", "import mdep_env, gymnasium; print(gymnasium.make('MDEP-v0').spec.id)"],
        capture_output=True, text=True, check=True,
    )
    assert out.stdout.strip() == "MDEP-v0"


def test_simulate_loads_neither_gymnasium_nor_scipy_optimize_and_reports_the_solve_apart():
    code = (
        "import io, contextlib, mdep_env.cli as cli\n"
        "buf = io.StringIO()\n"
        "with contextlib.redirect_stdout(buf):\n"
        "    cli.main(['simulate', '--json'])\n"
        "import json; s = json.loads(buf.getvalue()); assert s['first_call_s'] > 0 and s['wall_time_s'] > 0"
    )
    assert not any(_modules_after(code).values())


def test_bernoulli_coefficients_match_scipy():
    from scipy.special import bernoulli, factorial

    from mdep_env.physics.thermal.radiation import _BERN

    ref = bernoulli(40) / factorial(np.arange(41), exact=False)
    np.testing.assert_allclose(_BERN, ref, rtol=1e-11, atol=0.0)
    assert _BERN[4] == -1.0 / 720.0 and math.isclose(_BERN[2], 1.0 / 12.0, rel_tol=0, abs_tol=1e-17)
