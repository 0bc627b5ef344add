"""The compiled kernel's time per env step, its heavy tail, and the ceiling it sets for a batched env (issue 24).

    python benchmarks/bench_kernel_tail.py                                   # MDEP-v0, Delayed, Identify
    python benchmarks/bench_kernel_tail.py --ids MDEP-v0 --episodes 40
    PYTHONPATH=/path/to/other/tree python benchmarks/bench_kernel_tail.py   # another tree's kernel, same script

One env per id, uniform random actions (numpy, fixed seeds), whole episodes. Each env step's
time inside the kernel (the Simulator's calls of ``kernel.advance``: every kernel call of the
step, thread CPU time, so other processes on the machine do not inflate it) is recorded with what
the kernel did in it: Runge-Kutta steps, rejections, right-hand-side evaluations, components at
the sail and history pieces stored. Printed per id: the median, mean, 90/99 % and max of the
kernel time per env step, the share of the total from the costliest 10 % of steps, what those
steps do differently (steps, evaluations, components, pieces: medians, costly tenth against the
rest), the time per evaluation, and the ceiling: ``cores / mean kernel time`` env steps/s, what
N episodes on that many cores can reach at best with no Python at all (the batched env's bar
is 20,000 steps/s on MDEP-v0 and 10,000 on Delayed and Identify at N = 64, 2 cores). Last, the CPU
time of one ``reset`` (mean of ``--resets`` resets with new seeds, the env stepped once between them),
the per-episode Python a batched env still runs on one thread.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

import mdep_env  # registers the ids
from mdep_env.physics import cavity
from mdep_env.physics import kernel as K


def profile(env_id: str, episodes: int, seed0: int) -> dict[str, np.ndarray]:
    """Per env step: kernel thread-CPU time (s), RK steps, rejections, evaluations, components, pieces."""
    spent = [0.0]
    original = cavity.Simulator._kernel_advance

    def timed(self, t_s, level):
        c = time.thread_time()
        try:
            return original(self, t_s, level)
        finally:
            spent[0] += time.thread_time() - c

    cavity.Simulator._kernel_advance = timed
    try:
        env = gym.make(env_id)
        space = env.action_space
        env.reset(seed=seed0)
        env.step(space.low * 0.0)  # the kernel's first call (cache load) outside the figures
        rows = []
        for ep in range(episodes):
            rng = np.random.default_rng(seed0 + ep)
            env.reset(seed=seed0 + ep)
            sim = env.unwrapped._sim  # (a randomised id may build a new one at reset)
            done = False
            while not done:
                a = rng.uniform(space.low, space.high).astype(space.dtype)
                st0 = sim._st.copy()
                spent[0] = 0.0
                _, _, term, trunc, _ = env.step(a)
                st = sim._st
                rows.append((spent[0], st[K.S_NSTEP] - st0[K.S_NSTEP], st[K.S_NREJ] - st0[K.S_NREJ],
                             st[K.S_NEVAL] - st0[K.S_NEVAL], st[K.S_NCOMP0], st[K.S_NPC]))
                done = term or trunc
        env.close()
    finally:
        cavity.Simulator._kernel_advance = original
    r = np.array(rows)
    return {"t": r[:, 0], "steps": r[:, 1], "rej": r[:, 2], "evals": r[:, 3], "comps": r[:, 4], "pieces": r[:, 5]}


def reset_cost_ms(env_id: str, resets: int, seed0: int) -> float:
    """Mean process CPU time of ``MDEPEnv.reset`` (ms), each after one step of the previous episode."""
    env = gym.make(env_id)
    zero = env.action_space.low * 0.0
    env.reset(seed=seed0)
    env.step(zero)
    spent = 0.0
    for k in range(resets):
        c = time.process_time()
        env.reset(seed=seed0 + 1 + k)
        spent += time.process_time() - c
        env.step(zero)
    env.close()
    return 1e3 * spent / resets


def report(env_id: str, p: dict[str, np.ndarray], cores: int) -> None:
    t = p["t"] * 1e6
    order = np.argsort(t)
    top = order[int(0.9 * len(t)):]
    rest = order[: int(0.9 * len(t))]
    share = t[top].sum() / t.sum()
    per_eval = t.sum() / p["evals"].sum()
    print(f"{env_id}: {len(t)} env steps; kernel time per env step (thread CPU): median {np.median(t):.0f} us, "
          f"mean {t.mean():.0f} us, 90 % {np.quantile(t, 0.9):.0f} us, 99 % {np.quantile(t, 0.99):.0f} us, "
          f"max {t.max():.0f} us; the costliest 10 % of steps hold {100 * share:.0f} % of the time")
    for name in ("steps", "rej", "evals", "comps", "pieces"):
        print(f"    {name:7s} median: costly tenth {np.median(p[name][top]):7.1f}, rest {np.median(p[name][rest]):7.1f}; "
              f"mean {p[name].mean():7.1f}")
    print(f"    {per_eval:.2f} us per right-hand-side evaluation; "
          f"corr(time, evaluations) {np.corrcoef(t, p['evals'])[0, 1]:.2f}, "
          f"corr(time/eval, components) {np.corrcoef(t / np.maximum(p['evals'], 1), p['comps'])[0, 1]:.2f}")
    print(f"    ceiling on {cores} cores with no Python: {cores / (t.mean() * 1e-6):,.0f} env steps/s")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ids", default="MDEP-v0,MDEP-Delayed-v0,MDEP-Identify-v0")
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--seed", type=int, default=500)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--resets", type=int, default=100)
    args = ap.parse_args(argv)
    print(f"CPUs: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    for env_id in args.ids.split(","):
        report(env_id, profile(env_id, args.episodes, args.seed), args.cores)
        print(f"    reset: {reset_cost_ms(env_id, args.resets, args.seed):.2f} ms CPU ({mdep_env.__file__})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
