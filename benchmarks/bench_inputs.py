"""Cost of rejecting hostile scenario files, and of ``Scenario.replace`` (called at every randomised reset).

Run it against this tree and against another checkout to compare::

    PYTHONPATH=$PWD python benchmarks/bench_inputs.py
    PYTHONPATH=/work/wt/baseline python benchmarks/bench_inputs.py

Each hostile file is loaded in a subprocess under ``RLIMIT_AS`` (default 2 GB) and a timeout
(default 60 s), so a loader without limits fails there instead of taking the machine down.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_LOAD = """
import resource, sys, time
resource.setrlimit(resource.RLIMIT_AS, ({limit},) * 2)
from mdep_env.scenario import ScenarioError, load_scenario
t0 = time.perf_counter()
try:
    load_scenario(sys.argv[1])
    outcome = "accepted"
except ScenarioError as exc:
    outcome = "ScenarioError: " + str(exc)[:70]
except MemoryError:
    outcome = "MemoryError"
took = time.perf_counter() - t0
# VmHWM: this process's peak resident memory (ru_maxrss would carry the parent's over exec)
hwm = [ln.split()[1] for ln in open("/proc/self/status") if ln.startswith("VmHWM")][0]
print(f"{{took:.3f}} s, peak RSS {{int(hwm) / 1024:.0f}} MB, {{outcome}}")
"""


def _bomb(levels: int = 9, width: int = 9) -> str:
    rows = ["&a0 [" + ", ".join(["lol"] * width) + "]"]
    rows += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "sail:\n  mirror: [" + ", ".join(rows) + "]\n"


def load_cost(path: Path, limit_mb: int, timeout_s: float) -> str:
    code = _LOAD.format(limit=limit_mb * 2**20)
    try:
        # cwd: not this checkout, so that PYTHONPATH decides which mdep_env is measured
        p = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True,
                           timeout=timeout_s, cwd=path.parent)
    except subprocess.TimeoutExpired:
        return f"no answer after {timeout_s:g} s"
    return p.stdout.strip() or f"exit code {p.returncode}: {p.stderr.strip().splitlines()[-1:]}"


def replace_cost_us(rounds: int = 10, n: int = 200) -> list[float]:
    from mdep_env.scenario import load_scenario

    s = load_scenario("mdep_randomized")
    for _ in range(20):
        s.replace({"launch.q0_m": 3.6e7})
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(n):
            s.replace({"launch.q0_m": 3.6e7})
        out.append((time.perf_counter() - t0) / n * 1e6)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit-mb", type=int, default=2048)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--big-mb", type=int, default=127, help="size of the big file, MB")
    ap.add_argument("--replace-only", action="store_true", help="only time Scenario.replace")
    a = ap.parse_args()
    if a.replace_only:
        t = replace_cost_us()
        print(f"Scenario.replace on mdep_randomized: median {statistics.median(t):.0f} us, "
              f"range {min(t):.0f}-{max(t):.0f} us over {len(t)} rounds")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        bomb = Path(tmp) / "bomb.yaml"
        bomb.write_text(_bomb())
        big = Path(tmp) / "big.yaml"
        with open(big, "w") as fh:
            fh.write("sail:\n  mass_kg: 0.01\n")
            chunk = ("# " + "x" * 98 + "\n") * 10_000  # 1 MB
            for _ in range(a.big_mb):
                fh.write(chunk)
        print(f"alias bomb ({bomb.stat().st_size} bytes, 9**9 values): {load_cost(bomb, a.limit_mb, a.timeout)}")
        print(f"big file ({big.stat().st_size / 1e6:.0f} MB): {load_cost(big, a.limit_mb, a.timeout)}")
    t = replace_cost_us()
    print(f"Scenario.replace on mdep_randomized: median {statistics.median(t):.0f} us, "
          f"range {min(t):.0f}-{max(t):.0f} us over {len(t)} rounds")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
