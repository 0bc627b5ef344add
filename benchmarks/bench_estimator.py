"""CPU per decision of the robust MPC, split into the estimator's update and the look-ahead (issue 22).

    python benchmarks/bench_estimator.py --task MDEP-Identify-v0 --seeds 0-7

runs the tuned robust MPC on tuning seeds and prints, per launch and over all, the process CPU per
decision of the estimator (its cells' simulators driven to the present and scored, including the
grid's construction at the first decision) and of the look-ahead, their means, the slowest decision,
and the first decision alone (the grid's construction). One process, one core; the figures move
with the machine's load, so compare runs made at the same time.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import mdep_env  # noqa: F401
from agents.controllers.estimator import GridPosterior
from agents.controllers.ground import run_ground_episode, setup_of
from agents.controllers.robust_mpc import RobustMPC, tuned_settings


class _Timed(RobustMPC):
    def reset(self, setup=None) -> None:
        super().reset(setup)
        self.t_est: list[float] = []
        self.t_all: list[float] = []

    def controls(self, view):
        t0 = time.process_time()
        if self.est is None:
            self.est = GridPosterior(self.setup, **self.estimator_kwargs)
        self.est.update(view)
        t1 = time.process_time()
        update = self.est.update
        self.est.update = lambda v: None  # already updated: time the look-ahead alone
        try:
            c = super().controls(view)
        finally:
            self.est.update = update
        self.t_est.append(t1 - t0)
        self.t_all.append(time.process_time() - t0)
        return c


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="MDEP-Identify-v0")
    ap.add_argument("--seeds", default="0-7")
    a = ap.parse_args(argv)
    lo, hi = (int(x) for x in a.seeds.split("-"))
    env = gym.make(a.task)
    setup = setup_of(env, a.task)
    settings = tuned_settings(a.task)
    est, tot, first = [], [], []
    for s in range(lo, hi + 1):
        pol = _Timed(**settings)  # every tuned setting (the neighbours too, when the tuning cache sets them)
        run_ground_episode(env, pol, s, a.task, setup)
        est += pol.t_est
        tot += pol.t_all
        first.append(pol.t_all[0])
        print(f"seed {s}: {1e3 * np.mean(pol.t_all):.1f} ms/decision (estimator {1e3 * np.mean(pol.t_est):.1f}), "
              f"slowest {1e3 * max(pol.t_all):.0f} ms", flush=True)
    print(f"{a.task}, {len(first)} launches: {1e3 * np.mean(tot):.1f} ms CPU per decision "
          f"(estimator {1e3 * np.mean(est):.1f}, look-ahead {1e3 * (np.mean(tot) - np.mean(est)):.1f}); "
          f"99th percentile {1e3 * np.percentile(tot, 99):.0f} ms; first decision (the grid) {1e3 * np.mean(first):.0f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
