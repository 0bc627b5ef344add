"""Cold first ``gym.make`` (a fresh numba cache) and the second process, this tree against another, same run.

    python benchmarks/bench_first_run.py --baseline /work/wt/base1923            # MDEP-Delayed-v0, 1 round
    python benchmarks/bench_first_run.py --baseline ../main --ids MDEP-v0,MDEP-Delayed-v0 --rounds 2
    python benchmarks/bench_first_run.py --profile                               # this tree: compile time per function
    python benchmarks/bench_first_run.py --baseline ../before --cache-root /work/runs/me   # caches kept there
    python benchmarks/bench_first_run.py --baseline ../before --also ../variant  # a third tree, same rounds
    python benchmarks/bench_first_run.py --baseline ../before --vec 4            # gym.make_vec + reset + step

Each measurement is a fresh ``python -c`` process with ``PYTHONPATH`` set to its tree and
``NUMBA_CACHE_DIR`` an empty folder (a temporary one, or a new ``ncache_<n>`` under ``--cache-root``;
so nothing compiled before is found, in either tree): the wall time and the process's CPU time
(user + sys, ``resource.getrusage``) of ``import mdep_env; gym.make(id)`` (cold), then of the same in
a second process on that cache (warm). numba compiles on one thread, so on a shared machine the CPU
time is the measure of the compile (it is close to the wall time on a quiet one); the wall time there
also holds the waits for the other jobs.
The lines the cold process printed to stderr are shown (this
tree prints one while it compiles). Rounds alternate the order of the trees; printed: the
cold and warm times of each and the ratio of this tree's cold make to the other's. The machine's
load average is printed: compile time is CPU time, so concurrent jobs stretch both trees alike.
``--profile`` prints, for a cold make in this tree (then ``reset`` and one step; with ``--batched``
also ``gym.make_vec(id, num_envs=4)``, its reset and a step), the thread CPU time numba spent on each
function, exclusive of the functions it compiled inside (numba's event API: compile and pass events;
a pass's time is the function's whose compile holds it), split into type inference and lowering
(LLVM's optimisation and machine code included), largest first, the passes' totals, the functions
compiled more than once and the number of function-type resolutions asked of numba's typing
context (``a[i]``, ``x * y``, calls); with ``--llvm`` also
LLVM's time per compiled library (numba links every callee's code into its caller's library and
optimises the whole again, so a deep call tree is optimised once per level).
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
import json, resource, sys, time
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
t0, c0 = time.perf_counter(), cpu()
import gymnasium as gym
import mdep_env
if int(sys.argv[2]) > 0:  # the batched env: make_vec, reset and one step (its step compiles on first use)
    env = gym.make_vec(sys.argv[1], num_envs=int(sys.argv[2]))
    env.reset(seed=0)
    env.step(env.action_space.sample())
else:
    env = gym.make(sys.argv[1])
print(json.dumps({"make_s": time.perf_counter() - t0, "cpu_s": cpu() - c0, "module": mdep_env.__file__}))
"""

_PROFILE = """
import resource, sys, time
from collections import defaultdict
from numba.core import event as ev
BUF = []
class Rec(ev.Listener):
    def on_start(self, event): BUF.append((time.thread_time(), event))
    def on_end(self, event): BUF.append((time.thread_time(), event))
for kind in ("numba:compile", "numba:run_pass"):
    ev.register(kind, Rec())
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
LLVM = defaultdict(lambda: defaultdict(float))  # library -> LLVM step -> thread CPU s
if sys.argv[4] == "1":  # time numba's LLVM work per compiled library (numba.core.codegen, private methods)
    from numba.core import codegen
    def timed(cls, meth, step):
        orig = getattr(cls, meth)
        def run(self, *a, **k):
            t0 = time.thread_time()
            try:
                return orig(self, *a, **k)
            finally:
                LLVM[self.name][step] += time.thread_time() - t0
        setattr(cls, meth, run)
    timed(codegen.CPUCodeLibrary, "_optimize_functions", "function passes")
    timed(codegen.CPUCodeLibrary, "_optimize_final_module", "module passes")
    timed(codegen.JITCodeLibrary, "_finalize_specific", "machine code")
from numba.core.typing.context import BaseContext as _Ctx
RES = [0]  # function-type resolutions asked of numba's typing context (a[i], x * y, calls), counted
_resolve = _Ctx.resolve_function_type
def _counted(self, *a, **k):
    RES[0] += 1
    return _resolve(self, *a, **k)
_Ctx.resolve_function_type = _counted  # (above numba's Function.get_call_type, which quick_compile replaces)
import gymnasium as gym
import mdep_env
def phase(name, make):
    c0, n0 = cpu(), len(BUF)
    env = make()
    env.reset(seed=0)
    env.step(env.action_space.sample())
    report(name, cpu() - c0, BUF[n0:])
def report(name, cpu_s, buf):
    stack, own, passes, count = [], defaultdict(float), defaultdict(float), defaultdict(int)
    split = defaultdict(lambda: [0.0, 0.0])  # function -> [type inference, lowering] s
    for ts, e in buf:
        if e.is_start:
            if e.kind == "numba:compile":
                f = e.data["dispatcher"].py_func
                key = f"{f.__module__}.{f.__name__}".replace("mdep_env.", "")
                count[key] += 1
            else:
                key = e.data["name"]
            stack.append([e.kind, key, ts, 0.0])
            continue
        kind, key, t0, inner = stack.pop()
        if stack:
            stack[-1][3] += ts - t0
        if kind == "numba:compile":
            continue
        # a pass's exclusive time is the function's whose compile holds it (the innermost on the stack)
        fn = next((s[1] for s in reversed(stack) if s[0] == "numba:compile"), key)
        pname = key.split(" [")[0]
        own[fn] += ts - t0 - inner
        passes[pname] += ts - t0 - inner
        if pname == "nopython_type_inference":
            split[fn][0] += ts - t0 - inner
        elif pname == "native_lowering":
            split[fn][1] += ts - t0 - inner
    print(f"{name}: process CPU {cpu_s:.1f} s, {sum(count.values())} compilations, numba's share {sum(own.values()):.1f} s"
          f"; function-type resolutions {RES[0]}")
    for key, t in sorted(own.items(), key=lambda kv: -kv[1])[:int(sys.argv[3])]:
        ti, lo = split[key]
        print(f"  {t:6.2f} s  {key}  (typing {ti:.2f}, lowering with LLVM {lo:.2f})"
              + (f"  (x{count[key]})" if count[key] > 1 else ""))
    print("  passes: " + ", ".join(f"{k} {v:.1f} s" for k, v in sorted(passes.items(), key=lambda kv: -kv[1])[:6]))
    if LLVM:
        rows = sorted(LLVM.items(), key=lambda kv: -sum(kv[1].values()))
        print(f"  LLVM: {sum(sum(d.values()) for _, d in rows):.1f} s in {len(rows)} libraries; largest:")
        for lib, d in rows[:8]:
            print(f"    {sum(d.values()):5.2f} s  {lib}  (" + ", ".join(f"{k} {v:.2f}" for k, v in d.items()) + ")")
        LLVM.clear()
    RES[0] = 0
phase(f"gym.make({sys.argv[1]!r})", lambda: gym.make(sys.argv[1]))
if sys.argv[2] == "1":
    phase(f"gym.make_vec({sys.argv[1]!r}, num_envs=4)", lambda: gym.make_vec(sys.argv[1], num_envs=4))
"""


def make(tree: Path, env_id: str, cache: str, vec: int = 0) -> tuple[dict, str]:
    env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", _MAKE, env_id, str(vec)], env=env, cwd=tree, check=True,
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
    p.add_argument("--vec", type=int, default=0,
                   help="time gym.make_vec(id, num_envs=VEC), its reset and one step instead of gym.make (the batched env)")
    p.add_argument("--profile", action="store_true")
    p.add_argument("--batched", action="store_true", help="with --profile: also the batched env (make_vec)")
    p.add_argument("--top", type=int, default=25, help="with --profile: functions listed")
    p.add_argument("--llvm", action="store_true",
                   help="with --profile: also LLVM's CPU time per compiled library (optimisation, machine code)")
    p.add_argument("--cache-root", type=Path, default=None,
                   help="keep each measurement's fresh cache as ncache_<n> here (default: temporary folders)")
    args = p.parse_args(argv)
    print(f"CPUs: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.profile:
        with fresh_cache(args.cache_root) as cache:
            env = {**os.environ, "PYTHONPATH": str(HERE), "NUMBA_CACHE_DIR": cache}
            for env_id in args.ids.split(","):
                print(f"{env_id}: compile profile (fresh cache; thread CPU time)")
                subprocess.run([sys.executable, "-c", _PROFILE, env_id, str(int(args.batched)), str(args.top),
                                str(int(args.llvm))],
                               env=env, cwd=HERE, check=True)
        return 0
    trees = {"this": HERE}
    if args.baseline is not None:
        trees["baseline"] = args.baseline.resolve()
    for k, tree in enumerate(args.also):
        trees[f"also{k + 1}"] = tree.resolve()
    for env_id in args.ids.split(","):
        res: dict[str, list[tuple[float, float, float, float]]] = {k: [] for k in trees}
        for r in range(args.rounds):
            for name in list(trees) if r % 2 == 0 else list(trees)[::-1]:
                with fresh_cache(args.cache_root) as cache:
                    cold, said = make(trees[name], env_id, cache, args.vec)
                    warm, _ = make(trees[name], env_id, cache, args.vec)
                res[name].append((cold["make_s"], warm["make_s"], cold["cpu_s"], warm["cpu_s"]))
                print(f"  {env_id} round {r} {name:8s} cold {cold['make_s']:6.1f} s wall, {cold['cpu_s']:6.1f} s CPU; "
                      f"second process {warm['make_s']:5.1f} s wall, {warm['cpu_s']:5.1f} s CPU ({cold['module']}; "
                      f"load {os.getloadavg()[0]:.1f})")
                for line in said.splitlines():
                    print(f"      stderr: {line}")
        for name, x in res.items():
            med = [sorted(col)[len(col) // 2] for col in zip(*x, strict=True)]
            what = f"make_vec x{args.vec}" if args.vec else "gym.make"
            line = (f"{env_id}: {name:8s} cold {what} {med[0]:6.1f} s wall, {med[2]:6.1f} s CPU; second process "
                    f"{med[1]:5.1f} s wall, {med[3]:5.1f} s CPU (medians)")
            if name != "baseline" and "baseline" in res:
                ratios = sorted(a[2] / b[2] for a, b in zip(x, res["baseline"], strict=True))
                line += f"; cold CPU / baseline's {ratios[len(ratios) // 2]:.2f} (per round: "
                line += ", ".join(f"{q:.2f}" for q in ratios) + ")"
            print(line)
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
