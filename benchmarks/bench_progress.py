"""Cost of the simulator's progress hook on the seed protocol (issue 13).

    PYTHONPATH=$PWD python benchmarks/bench_progress.py --rounds 12
    PYTHONPATH=$PWD python benchmarks/bench_progress.py --against /path/to/other/checkout --rounds 4

The first form alternates, in one process, runs without a callback and with one (that never fires on
a run shorter than its 2 s period) and prints the medians and the per-round ratio. The second runs
this checkout and another one (with ``PYTHONPATH`` set to it) in alternating subprocesses, each timing
5 runs after a warm-up, and prints each round's median wall time per checkout.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

_CHILD = """
import statistics, time
from mdep_env.physics.cavity import Simulator
from mdep_env.scenario import load_scenario
sim = Simulator(load_scenario("seed"), record="nodes")
sim.run()
w = []
for _ in range(5):
    t = time.perf_counter()
    sim.run()
    w.append(time.perf_counter() - t)
print(statistics.median(w))
"""


def in_process(rounds: int) -> None:
    from mdep_env.physics.cavity import Simulator
    from mdep_env.scenario import load_scenario

    sim = Simulator(load_scenario("seed"), record="nodes")
    sim.run()
    w: dict[str, list[float]] = {"none": [], "callback": []}
    for _ in range(rounds):
        for mode in w:
            t = time.perf_counter()
            sim.run(progress=(lambda p: None) if mode == "callback" else None)
            w[mode].append(time.perf_counter() - t)
    for mode, v in w.items():
        print(f"{mode:<9} median {statistics.median(v) * 1e3:.1f} ms, range {min(v) * 1e3:.1f}-{max(v) * 1e3:.1f} ms")
    r = [a / b for a, b in zip(w["callback"], w["none"], strict=True)]
    print(f"ratio callback / none per round: median {statistics.median(r):.3f}, range {min(r):.3f}-{max(r):.3f}")


def against(other: Path, rounds: int) -> None:
    here = Path(__file__).resolve().parent.parent
    for k in range(rounds):
        row = []
        for name, root in (("other", other), ("this", here)):
            out = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, check=True,
                                 env=dict(os.environ, PYTHONPATH=str(root)), cwd=root).stdout
            row.append(f"{name} {float(out) * 1e3:.1f} ms")
        print(f"round {k + 1}: " + ", ".join(row))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=12)
    ap.add_argument("--against", type=Path, default=None, help="another checkout to compare in subprocesses")
    a = ap.parse_args()
    if a.against is not None:
        against(a.against, a.rounds)
    else:
        in_process(a.rounds)


if __name__ == "__main__":
    main()
