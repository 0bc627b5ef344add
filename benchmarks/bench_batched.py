"""Throughput of the batched env (issue 24's bar) against one env, of this tree and of another, in the same run.

    python benchmarks/bench_batched.py                                   # N = 64, the three task ids
    python benchmarks/bench_batched.py --baseline /work/wt/base1923 --rounds 3 --seconds 6
    python benchmarks/bench_batched.py --ids MDEP-v0 --num-envs 8,32,64 --threads 1,2

Each round measures, in alternating order, uniform random actions (drawn beforehand) over whole
episodes (every finished episode is reset, its reset included in the time):

* ``single``: one :class:`MDEPEnv` of this tree (``env.step`` / ``env.reset``);
* ``baseline`` (with ``--baseline TREE``): the same loop in a child process with ``PYTHONPATH=TREE``
  (the other tree's env, e.g. main at 1923ba1); the child prints which ``mdep_env`` it imported;
* ``batched``: :class:`~mdep_env.envs.batched.BatchedEpisodes` of N slots (the compiled step of
  every slot in one call, slots reset as they finish), for each thread count of ``--threads``;
* ``gym``: the Gymnasium face, ``gymnasium.make_vec(id, num_envs=N)`` (NextStep autoreset, its
  info dict of arrays built every step);
* ``sb3``: the SB3 face, ``agents.vec_env.MDEPBatchedVecEnv`` (info dicts, ``terminal_observation``).

Printed per id: env steps/s (wall, median over rounds) and CPU s per 1,000 steps of each
variant, and the median per-round ratio of each to ``single`` (and to ``baseline``). Before
timing, the batched slots are checked bit for bit against single envs over a whole episode.
The machine's load average is printed: other processes on the 2 cores lower every figure,
the two-thread ones most; CPU s per step is the figure least moved by them.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]

_SINGLE_LOOP = """
import json, sys, time
import numpy as np
import mdep_env
from mdep_env.envs.mdep import MDEPEnv
from mdep_env.envs.registration import ENV_IDS
env_id, seconds, seed = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
env = MDEPEnv(**ENV_IDS[env_id])
env.reset(seed=seed)
rng = np.random.default_rng(seed)
acts = rng.uniform(-1, 1, (4096,) + env.action_space.shape).astype(np.float32)
for a in acts[:50]:
    if any(env.step(a)[2:4]):
        env.reset()
n, t0, c0 = 0, time.perf_counter(), time.process_time()
while time.perf_counter() - t0 < seconds:
    for a in acts[:200]:
        _, _, te, tr, _ = env.step(a)
        n += 1
        if te or tr:
            env.reset()
print(json.dumps({"steps": n, "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
                  "module": mdep_env.__file__}))
"""


def single(env_id: str, seconds: float, seed: int, tree: Path | None = None) -> dict:
    """One env's random-action loop in a child process (this tree, or ``tree``)."""
    env = {**os.environ, "PYTHONPATH": str(tree or HERE)}
    out = subprocess.run([sys.executable, "-c", _SINGLE_LOOP, env_id, str(seconds), str(seed)], env=env,
                         cwd=tree or HERE, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def batched(env_id: str, n: int, seconds: float, seed: int, face: str, threads: int) -> dict:
    """N slots stepped together for ``seconds`` (``face``: core, gym or sb3), in this process."""
    import numba

    numba.set_num_threads(threads)
    rng = np.random.default_rng(seed)
    if face == "core":
        from mdep_env.envs.batched import BatchedEpisodes
        from mdep_env.envs.registration import ENV_IDS

        b = BatchedEpisodes(n, ENV_IDS[env_id])
        for i in range(n):
            b.reset_slot(i, seed=seed + i)
        acts = rng.uniform(-1, 1, (256, n) + b.action_space.shape).astype(np.float32)

        def step(a):
            b.step(a)
            for i in np.flatnonzero(b.out[:, 1] + b.out[:, 2] > 0).tolist():
                b.reset_slot(i)
    elif face == "gym":
        import gymnasium as gym

        v = gym.make_vec(env_id, num_envs=n)
        v.reset(seed=seed)
        acts = rng.uniform(-1, 1, (256,) + v.action_space.shape).astype(np.float32)
        step = v.step
    else:
        from agents.vec_env import MDEPBatchedVecEnv

        v = MDEPBatchedVecEnv(env_id, n)
        v.seed(seed)
        v.reset()
        acts = rng.uniform(-1, 1, (256, n) + v.action_space.shape).astype(np.float32)

        def step(a):
            v.step_async(a)
            v.step_wait()
    for a in acts[:5]:
        step(a)
    k, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        step(acts[k % len(acts)])
        k += 1
    return {"steps": k * n, "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


def check_bit_for_bit(env_id: str, n: int = 4, steps: int = 105) -> bool:
    """Slots against single envs, the same seeds and actions, through an episode end and reset."""
    from mdep_env.envs.batched import BatchedEpisodes
    from mdep_env.envs.mdep import MDEPEnv
    from mdep_env.envs.registration import ENV_IDS

    kw = ENV_IDS[env_id]
    b = BatchedEpisodes(n, kw)
    envs = [MDEPEnv(**kw) for _ in range(n)]
    for i in range(n):
        b.reset_slot(i, seed=100 + i)
        envs[i].reset(seed=100 + i)
    rng = np.random.default_rng(5)
    for _ in range(steps):
        a = rng.uniform(-1, 1, (n,) + b.action_space.shape).astype(np.float32)
        b.step(a)
        for i, e in enumerate(envs):
            o, r, te, tr, _ = e.step(a[i])
            if not (np.array_equal(o, b.obs[i]) and r == b.out[i, 0]):
                return False
            if te or tr:
                e.reset()
                b.reset_slot(i)
    return True


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ids", default="MDEP-v0,MDEP-Delayed-v0,MDEP-Identify-v0")
    p.add_argument("--num-envs", default="64", help="comma list of N")
    p.add_argument("--threads", default="2", help="comma list of numba thread counts for the core")
    p.add_argument("--faces", default="core,gym,sb3", help="comma list of core, gym, sb3")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--seconds", type=float, default=5.0, help="per variant and round")
    p.add_argument("--baseline", type=Path, default=None, help="another tree (e.g. main at 1923ba1)")
    args = p.parse_args(argv)
    sys.path.insert(0, str(HERE))
    print(f"CPUs: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    for env_id in args.ids.split(","):
        print(f"{env_id}: batched slots bit for bit the single env: {check_bit_for_bit(env_id)}")
        variants = ["single"] + (["baseline"] if args.baseline else [])
        threads = [int(x) for x in args.threads.split(",")]
        for n in map(int, args.num_envs.split(",")):
            for face in args.faces.split(","):
                for th in threads if face == "core" else [max(threads)]:
                    variants.append(f"{face} N={n} threads={th}")
        res: dict[str, list[dict]] = {v: [] for v in variants}
        for r in range(args.rounds):
            for v in variants if r % 2 == 0 else variants[::-1]:
                if v == "single":
                    res[v].append(single(env_id, args.seconds, r))
                elif v == "baseline":
                    res[v].append(single(env_id, args.seconds, r, args.baseline.resolve()))
                else:
                    face, n_s, th_s = v.split()
                    res[v].append(batched(env_id, int(n_s[2:]), args.seconds, r, face, int(th_s[8:])))
        if args.baseline:
            print(f"  baseline imported {res['baseline'][0]['module']}")
        for v in variants:
            rates = [x["steps"] / x["wall_s"] for x in res[v]]
            cpu = statistics.median(1000 * x["cpu_s"] / x["steps"] for x in res[v])
            line = f"  {v:26s} {statistics.median(rates):8.0f} steps/s (range {min(rates):.0f}-{max(rates):.0f}), " \
                   f"{cpu:.3f} CPU s / 1000 steps"
            for ref in ("single", "baseline"):
                if ref in res and v != ref:
                    ratios = [(a["steps"] / a["wall_s"]) / (b["steps"] / b["wall_s"])
                              for a, b in zip(res[v], res[ref], strict=True)]
                    line += f"; / {ref} {statistics.median(ratios):.2f}x"
            print(line)
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
