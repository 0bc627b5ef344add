"""Cold first ``gym.make`` (a fresh numba cache) and the second process, this tree against another, same run.

    python benchmarks/bench_first_run.py --baseline /work/wt/base1923            # MDEP-Delayed-v0, 1 round
    python benchmarks/bench_first_run.py --baseline ../main --ids MDEP-v0,MDEP-Delayed-v0 --rounds 2
    python benchmarks/bench_first_run.py --profile                               # this tree: compile time per function
    python benchmarks/bench_first_run.py --baseline ../before --cache-root /work/runs/me   # caches kept there
    python benchmarks/bench_first_run.py --baseline ../before --also ../variant  # a third tree, same rounds

Each measurement is a fresh ``python -c`` process with ``PYTHONPATH`` set to its tree and
``NUMBA_CACHE_DIR`` an empty folder (a temporary one, or a new ``ncache_<n>`` under ``--cache-root``;
so nothing compiled before is found, in either tree): the wall time of ``import mdep_env;
gym.make(id)`` (cold), then of the same in a second process on that cache (warm).
The lines the cold process printed to stderr are shown (this
tree prints one while it compiles). Rounds alternate the order of the trees; printed: the
cold and warm times of each and the ratio of this tree's cold make to the other's. The machine's
load average is printed: compile time is CPU time, so concurrent jobs stretch both trees alike.
``--profile`` prints numba's compile time of each function of a cold make in this tree (numba's
event API), largest first.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

_MAKE = """
import json, sys, time
t0 = time.perf_counter()
import gymnasium as gym
import mdep_env
env = gym.make(sys.argv[1])
print(json.dumps({"make_s": time.perf_counter() - t0, "module": mdep_env.__file__}))
"""

_PROFILE = """
import sys, time
from numba.core import event as ev
rec = ev.RecordingListener()
ev.register("numba:compile", rec)
t0 = time.perf_counter()
import gymnasium as gym
import mdep_env
env = gym.make(sys.argv[1])
print(f"gym.make {time.perf_counter() - t0:.1f} s")
starts, out = {}, []
for ts, e in rec.buffer:
    d = e.data["dispatcher"].py_func
    key = (f"{d.__module__}.{d.__name__}", str(e.data.get("args")))
    if e.is_start:
        starts.setdefault(key, []).append(ts)
    else:
        out.append((ts - starts[key].pop(), key))
for t, (name, args) in sorted(out, reverse=True)[:20]:
    print(f"{t:7.2f} s  {name}  {args[:110]}")
print(f"{len(out)} compilations (nested ones include their callees)")
"""


def make(tree: Path, env_id: str, cache: str) -> tuple[dict, str]:
    env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", _MAKE, env_id], env=env, cwd=tree, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1]), out.stderr.strip()


@contextmanager
def fresh_cache(root: Path | None) -> Iterator[str]:
    """An empty numba cache folder: a temporary one, or the first unused ``root/ncache_<n>`` (kept)."""
    if root is None:
        with tempfile.TemporaryDirectory() as cache:
            yield cache
        return
    n = 1
    while (root / f"ncache_{n}").exists():
        n += 1
    (root / f"ncache_{n}").mkdir(parents=True)
    yield str(root / f"ncache_{n}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--baseline", type=Path, default=None, help="another tree (e.g. main at 1923ba1)")
    p.add_argument("--also", type=Path, action="append", default=[],
                   help="a further tree to measure in the same rounds (repeatable; e.g. a variant of this one)")
    p.add_argument("--ids", default="MDEP-Delayed-v0")
    p.add_argument("--rounds", type=int, default=1)
    p.add_argument("--profile", action="store_true")
    p.add_argument("--cache-root", type=Path, default=None,
                   help="keep each measurement's fresh cache as ncache_<n> here (default: temporary folders)")
    args = p.parse_args(argv)
    print(f"CPUs: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.profile:
        with fresh_cache(args.cache_root) as cache:
            env = {**os.environ, "PYTHONPATH": str(HERE), "NUMBA_CACHE_DIR": cache}
            for env_id in args.ids.split(","):
                print(f"{env_id}: compile profile (fresh cache)")
                subprocess.run([sys.executable, "-c", _PROFILE, env_id], env=env, cwd=HERE, check=True)
        return 0
    trees = {"this": HERE}
    if args.baseline is not None:
        trees["baseline"] = args.baseline.resolve()
    for k, tree in enumerate(args.also):
        trees[f"also{k + 1}"] = tree.resolve()
    for env_id in args.ids.split(","):
        res: dict[str, list[tuple[float, float]]] = {k: [] for k in trees}
        for r in range(args.rounds):
            for name in list(trees) if r % 2 == 0 else list(trees)[::-1]:
                with fresh_cache(args.cache_root) as cache:
                    cold, said = make(trees[name], env_id, cache)
                    warm, _ = make(trees[name], env_id, cache)
                res[name].append((cold["make_s"], warm["make_s"]))
                print(f"  {env_id} round {r} {name:8s} cold {cold['make_s']:6.1f} s, second process "
                      f"{warm['make_s']:5.1f} s ({cold['module']})")
                for line in said.splitlines():
                    print(f"      stderr: {line}")
        for name, x in res.items():
            cold = sorted(c for c, _ in x)[len(x) // 2]
            warm = sorted(w for _, w in x)[len(x) // 2]
            line = f"{env_id}: {name:8s} cold gym.make {cold:6.1f} s, second process {warm:5.1f} s (median)"
            if name != "baseline" and "baseline" in res:
                ratios = sorted(a[0] / b[0] for a, b in zip(x, res["baseline"], strict=True))
                line += f"; cold / baseline's {ratios[len(ratios) // 2]:.2f}"
            print(line)
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
