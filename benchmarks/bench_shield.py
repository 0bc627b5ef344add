"""The ground shield's cost per env step, as a ratio to a plain step in the same process (alternated).

    python benchmarks/bench_shield.py [--steps 1000] [--rounds 3]

Random actions (generator seed 0) on MDEP-Delayed-v0, plain and behind ``agents.wrappers.GroundShield``
(defaults), CPU time per step of each and their ratio, per round and the median.
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium as gym
import numpy as np

import mdep_env  # noqa: F401
from agents.wrappers import GroundShield

TASK = "MDEP-Delayed-v0"


def cpu_per_step(env: gym.Env, n: int) -> float:
    """CPU seconds per step over ``n`` random-action steps (launches restarted as they end)."""
    rng = np.random.default_rng(0)
    env.reset(seed=1)
    t0 = time.process_time()
    for _ in range(n):
        _, _, te, tr, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        if te or tr:
            env.reset()
    return (time.process_time() - t0) / n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/bench_shield.py")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    if args.steps < 1 or args.rounds < 1:
        print("error: --steps and --rounds must be >= 1", file=sys.stderr)
        return 2
    plain, shielded = gym.make(TASK), GroundShield(gym.make(TASK))
    ratios = []
    for _ in range(args.rounds):
        a, b = cpu_per_step(plain, args.steps), cpu_per_step(shielded, args.steps)
        ratios.append(b / a)
        print(f"plain {a * 1e3:.3f} ms/step, shielded {b * 1e3:.3f} ms/step, ratio {b / a:.2f}")
    print(f"median ratio {np.median(ratios):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
