"""Start-up cost of ``mdep simulate --json`` and ``import mdep_env`` as whole processes, against another tree.

    python benchmarks/bench_startup.py --baseline /work/wt/baseline          # 15 rounds
    python benchmarks/bench_startup.py --baseline ../main --rounds 30

Each round runs every command once per tree, the trees' order alternating between
rounds, each as a fresh ``python`` process with ``PYTHONPATH`` set to the tree (so
the same interpreter and packages, only the code differs). Printed per command and
tree: the median wall time of the process with its quartiles, and the median of the
per-round ratio baseline / this tree. One warm-up process per tree first: it fills
the numba cache if the tree has none, which is not what a user pays after the first
run. The solve itself is ``wall_time_s`` in the JSON; ``first_call_s`` is the kernel's
load from the cache.

Also printed: the floor any numba-compiled program pays here, a process that imports numba and
calls one trivial ``@njit(cache=True)`` function loaded from its cache (numba's import, and its
target context, which imports scipy.linalg when scipy is installed), against half the baseline's
``mdep simulate --json`` time (what a 2x speed-up needs).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

COMMANDS = {
    "mdep simulate --json": ["-m", "mdep_env.cli", "simulate", "--json"],
    "import mdep_env": ["-c", "import mdep_env"],
}


def run(tree: Path, args: list[str]) -> tuple[float, dict | None]:
    """Wall time of one process (s) and its JSON output (None if it printed none)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, *args], env=env, cwd=tree, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    line = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else ""
    return wall, (json.loads(line) if line.startswith("{") else None)


FLOOR_SRC = """
import numba, numpy as np
@numba.njit(cache=True)
def f(x):
    return x.sum()
f(np.ones(3))
"""


def floor_process(script: Path) -> float:
    """Wall time (s) of a process that imports numba and calls one cached njit function."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, str(script)], cwd=script.parent, capture_output=True, check=True)
    return time.perf_counter() - t0


def quartiles(x: list[float]) -> tuple[float, float, float]:
    q = statistics.quantiles(x, n=4) if len(x) > 1 else [x[0]] * 3
    return q[0], statistics.median(x), q[2]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--baseline", type=Path, required=True, help="the tree to compare with (e.g. a main checkout)")
    p.add_argument("--tree", type=Path, default=HERE, help="this tree (default: the one holding this script)")
    p.add_argument("--rounds", type=int, default=15)
    args = p.parse_args(argv)
    trees = {"baseline": args.baseline.resolve(), "this": args.tree.resolve()}
    print(f"CPUs: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    for name, tree in trees.items():
        wall, _ = run(tree, COMMANDS["mdep simulate --json"][:])
        print(f"warm-up {name} ({tree}): {wall:.2f} s")
    tmp = tempfile.TemporaryDirectory()
    floor_script = Path(tmp.name) / "numba_floor.py"
    floor_script.write_text(FLOOR_SRC)
    floor_process(floor_script)  # fills its cache
    floors: list[float] = []
    walls = {(c, t): [] for c in COMMANDS for t in trees}
    solve = {t: [] for t in trees}
    first = {t: [] for t in trees}
    for r in range(args.rounds):
        order = list(trees) if r % 2 == 0 else list(trees)[::-1]
        for cmd, cargs in COMMANDS.items():
            if cmd == "mdep simulate --json":
                floors.append(floor_process(floor_script))
            for t in order:
                wall, out = run(trees[t], cargs)
                walls[cmd, t].append(wall)
                if out is not None:
                    solve[t].append(out["wall_time_s"])
                    if "first_call_s" in out:
                        first[t].append(out["first_call_s"])
    for cmd in COMMANDS:
        ratios = [b / a for b, a in zip(walls[cmd, "baseline"], walls[cmd, "this"], strict=True)]
        for t in trees:
            lo, med, hi = quartiles(walls[cmd, t])
            print(f"{cmd:24s} {t:9s} process wall median {med:6.3f} s (quartiles {lo:.3f}-{hi:.3f})")
        lo, med, hi = quartiles(ratios)
        print(f"{cmd:24s} speed-up baseline / this: median {med:.2f}x (quartiles {lo:.2f}-{hi:.2f}, {args.rounds} rounds)")
    for t in trees:
        lo, med, hi = quartiles(solve[t])
        extra = ""
        if first[t]:
            extra = f"; first_call_s (kernel load) median {statistics.median(first[t]):.3f} s"
        print(f"wall_time_s reported by {t:9s}: median {med:.3f} s (quartiles {lo:.3f}-{hi:.3f}){extra}")
    lo, med, hi = quartiles(floors)
    half = statistics.median(walls["mdep simulate --json", "baseline"]) / 2
    print(f"numba floor (import numba + one cached njit call) process wall median {med:.3f} s "
          f"(quartiles {lo:.3f}-{hi:.3f}); half the baseline's mdep simulate: {half:.3f} s")
    tmp.cleanup()
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
