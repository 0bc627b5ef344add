"""Where learned policies overheat on the selection seeds: the step of the first violation and the peak.

    python benchmarks/study_student_violations.py RUN [RUN ...] [--task MDEP-Identify-v0] [--seeds 1000-1099]

Prints one JSON line per run folder: violations, mean safe Delta v/c, CPU s, and
``[seed, first step past the limit, peak K]`` for every overheated launch (ground view only, as
``agents.selection`` scores them). docs/benchmark.md, "Distilled students", quotes it.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import mdep_env  # noqa: F401
from agents.controllers.ground import run_ground_episode, setup_of
from agents.controllers.learned import LearnedPolicy
from agents.selection import _seed_range


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--task", default="MDEP-Identify-v0")
    ap.add_argument("--seeds", default="1000-1099")
    a = ap.parse_args()
    seeds = _seed_range(a.seeds)
    env = gym.make(a.task)
    setup = setup_of(env, a.task)
    for d in a.runs:
        t0 = time.process_time()
        pol = LearnedPolicy(Path(d))
        safe, bad = [], []
        for s in seeds:
            r = run_ground_episode(env, pol, s, a.task, setup)
            tp = np.array(r.T_peak_step_K, dtype=float)  # index 0: the reset; k: the step after decision k-1
            if r.violation:
                bad.append([s, int(np.argmax(tp > r.T_limit_K)), round(float(np.nanmax(tp)))])
            safe.append(0.0 if r.violation else r.delta_v_over_c)
        row = {"run": d, "violations": len(bad), "safe_delta_v_mean": float(np.mean(safe))}
        print(json.dumps({**row, "cpu_s": time.process_time() - t0, "overheated": bad}), flush=True)


if __name__ == "__main__":
    main()
