"""Benchmark of the cavity simulator (issues 2 and 14): prints its figures; not a test.

    python benchmarks/bench_simulator.py [--baseline /work/wt/baseline] [--rounds 9] [--quick]

1. Step control on the seed protocol, rtol 1e-6 .. 1e-12: steps, rejected steps (and which error
   estimate rejected them), evaluations, Delta v error against rtol 1e-13, ledger residual.
2. Speed against another checkout (default: the current main in /work/wt/baseline), both at their
   default tolerance: the two run in two worker processes, alternated in short rounds, and every
   round's ratio is printed (2 shared cores: read the range, not one number).
3. Cost as t_F grows and as q0 shrinks (more components), and the thermal model's overhead.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SEED_VARIANTS = {
    "seed (einstein, exact)": {},
    "seed convention": {"model.convention": "seed"},
    "approximate delay": {"model.delay": "approx"},
}


def worker() -> None:
    """Line protocol on stdin/stdout: one JSON request {"ov": overrides, "n": repeats} per line."""
    from mdep_env.physics.cavity import Simulator
    from mdep_env.scenario import load_scenario

    for line in sys.stdin:
        req = json.loads(line)
        sim = Simulator(load_scenario("seed", req["ov"]), record=None)
        times = []
        for _ in range(req["n"]):
            t0 = time.perf_counter()
            r = sim.run()
            times.append(time.perf_counter() - t0)
        print(json.dumps({"best": min(times), "dv": r.delta_v_over_c, "steps": r.n_steps, "rej": r.n_rejected,
                          "evals": r.n_evaluations, "res": r.ledger.relative_residual,
                          "rtol": sim.scenario.solver.rtol}), flush=True)


class Worker:
    """A simulator process importing the code under ``root``."""

    def __init__(self, root: str) -> None:
        env = dict(os.environ, PYTHONPATH=root)
        self.p = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--worker"], cwd=root, env=env,
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def run(self, ov: dict, n: int = 1) -> dict:
        self.p.stdin.write(json.dumps({"ov": ov, "n": n}) + "\n")
        self.p.stdin.flush()
        return json.loads(self.p.stdout.readline())

    def close(self) -> None:
        self.p.stdin.close()
        self.p.wait()


def step_control_table(w: Worker) -> None:
    ref = w.run({"solver.rtol": 1e-13})["dv"]
    print(f"seed protocol, converged Delta v / c = {ref:.12f} (rtol 1e-13)")
    print("| rtol | steps | rejected | rejected / accepted | evaluations | rel. error of Delta v | ledger residual |")
    print("|---|---|---|---|---|---|---|")
    worst = 0.0
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
        r = w.run({"solver.rtol": rtol})
        frac = r["rej"] / r["steps"]
        worst = max(worst, frac)
        print(f"| {rtol:.0e} | {r['steps']} | {r['rej']} | {frac:.0%} | {r['evals']} | "
              f"{r['dv'] / ref - 1:+.1e} | {r['res']:+.1e} |")
    print(f"BAR rejected <= 25 % of accepted at every rtol 1e-6..1e-12: worst {worst:.0%} "
          f"-> {'PASS' if worst <= 0.25 else 'FAIL'}")


def speed_against(new: Worker, old: Worker, rounds: int) -> None:
    print()
    print("seed protocol at each checkout's default tolerance (record=None, after JIT warm-up)")
    for w in (new, old):
        w.run({}, 2)
    ratios = []
    t_new, t_old = [], []
    for k in range(rounds):
        pair = (new, old) if k % 2 == 0 else (old, new)
        res = {id(w): w.run({}, 3)["best"] for w in pair}
        t_new.append(res[id(new)])
        t_old.append(res[id(old)])
        ratios.append(res[id(old)] / res[id(new)])
    rn, ro = new.run({}), old.run({})
    print(f"this checkout: rtol {rn['rtol']:.0e}, {rn['steps']} steps, {rn['rej']} rejected, {rn['evals']} "
          f"evaluations, wall ms per round (best of 3): {', '.join(f'{t * 1e3:.1f}' for t in t_new)}")
    print(f"baseline:      rtol {ro['rtol']:.0e}, {ro['steps']} steps, {ro['rej']} rejected, {ro['evals']} "
          f"evaluations, wall ms per round (best of 3): {', '.join(f'{t * 1e3:.1f}' for t in t_old)}")
    print(f"speed-up per round (baseline / this): {', '.join(f'{r:.2f}' for r in ratios)}; "
          f"median {statistics.median(ratios):.2f}, range {min(ratios):.2f}-{max(ratios):.2f}")
    print(f"BAR >= 2x faster at the default tolerance: median {statistics.median(ratios):.2f} -> "
          f"{'PASS' if statistics.median(ratios) >= 2 else 'FAIL'}")
    print("| variant | Delta v / c this | Delta v / c baseline | difference | ledger residual this |")
    print("|---|---|---|---|---|")
    worst = 0.0
    for name, ov in SEED_VARIANTS.items():
        a, b = new.run(ov), old.run(ov)
        worst = max(worst, abs(a["dv"] - b["dv"]))
        print(f"| {name} | {a['dv']:.12f} | {b['dv']:.12f} | {a['dv'] - b['dv']:+.1e} | {a['res']:+.1e} |")
    print(f"BAR Delta v within 1e-9 of the baseline's: worst {worst:.1e} -> {'PASS' if worst <= 1e-9 else 'FAIL'}")


def timed(sim, repeats: int = 7) -> tuple[float, object]:
    best = float("inf")
    res = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = sim.run()
        best = min(best, time.perf_counter() - t0)
    return best, res


def cost_scaling() -> None:
    from mdep_env.physics.cavity import Simulator
    from mdep_env.scenario import load_scenario

    print()
    print("cost scaling (rtol 1e-8)")
    print("| t_F s | q0 m | steps | evaluations | sum over steps of live components | wall ms | us per step x component |")
    print("|---|---|---|---|---|---|---|")
    for tf, q0 in [(100, 3.5e7), (500, 3.5e7), (1000, 3.5e7), (2000, 3.5e7), (5000, 3.5e7),
                   (500, 3.5e6), (500, 3.5e5)]:
        s = load_scenario("seed", {"solver.rtol": 1e-8, "launch.t_final_s": float(tf), "launch.q0_m": q0})
        sim = Simulator(s, record="nodes")
        sim.run()
        wall, r = timed(sim, 3)
        work = int(sum(r.components_alive)) + r.n_steps
        print(f"| {tf} | {q0:.1e} | {r.n_steps} | {r.n_evaluations} | {work} | {wall * 1e3:.1f} | "
              f"{wall * 1e6 / work:.2f} |")


def thermal_overhead() -> None:
    """Cost of the thermal model on the seed protocol (issue 4: at most +30 %)."""
    from mdep_env.physics.cavity import Simulator
    from mdep_env.physics.sail_thermal import thermal_for_scenario
    from mdep_env.scenario import load_scenario

    s = load_scenario("seed", {"solver.rtol": 1e-8})
    data = s.to_dict()
    data["thermal"] = {"model": "band"}
    st = load_scenario(data)
    th = thermal_for_scenario(st)
    plain = Simulator(s, record=None, sail=th.mirror)
    hot = Simulator(st, record=None, thermal=th.table, sail=th.mirror)
    plain.run()
    hot.run()
    t_plain = min(timed(plain, 9)[0] for _ in range(3))
    t_hot = min(timed(hot, 9)[0] for _ in range(3))
    print(f"thermal model overhead on the seed protocol: {t_plain * 1e3:.2f} ms -> {t_hot * 1e3:.2f} ms "
          f"({(t_hot / t_plain - 1) * 100:+.1f} %)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--baseline", default="/work/wt/baseline", help="checkout to compare with")
    ap.add_argument("--rounds", type=int, default=9, help="alternating timing rounds")
    ap.add_argument("--quick", action="store_true", help="skip the cost-scaling and thermal tables")
    a = ap.parse_args()
    if a.worker:
        worker()
        return
    new = Worker(HERE)
    old = Worker(a.baseline) if os.path.isdir(a.baseline) else None
    try:
        step_control_table(new)
        if old is not None:
            speed_against(new, old, a.rounds)
        else:
            print(f"(no baseline checkout at {a.baseline}: speed comparison skipped)")
    finally:
        new.close()
        if old is not None:
            old.close()
    if not a.quick:
        sys.path.insert(0, HERE)
        cost_scaling()
        print()
        thermal_overhead()


if __name__ == "__main__":
    main()
