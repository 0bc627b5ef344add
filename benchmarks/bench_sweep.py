"""Benchmark of ``mdep sweep`` (issue 12): Ray tasks on the embedded instance against a serial loop; not a test.

    python benchmarks/bench_sweep.py [--launches 200] [--rounds 3] [--num-cpus 2]

The grid is ``--launches`` copies of the seed protocol (configs/scenarios/seed.yaml: 500 s, rtol 1e-11),
validated once, then run alternately by the serial loop (``mdep sweep --serial``'s
:func:`mdep_env.sweep.run_serial`) and as Ray tasks (:func:`mdep_env.sweep.run_ray`, what ``mdep sweep``
runs) on one embedded Ray instance with ``--num-cpus`` CPUs, after a warm-up of both (worker start,
JIT cache load). Ray runs its workers at niceness 15 (its ``worker_niceness``); on a machine shared with
other jobs that alone would favour the serial loop, so this process takes the workers' niceness first and
both compete equally with the rest of the machine (on a quiet machine it changes nothing).
Printed per round: both wall times and their ratio; then the median and range of the ratio, the
overhead per launch beyond perfect scaling, (T_ray - T_serial / n_cpus) / N, the median Simulator.run
time in the loop and in a worker, the round trip of an empty Ray task, and the machine's load average
(the figures are only as quiet as the machine).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from mdep_env import sweep  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--launches", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--num-cpus", type=int, default=2)
    a = ap.parse_args(argv)
    launches = sweep.validate(sweep.load_grid({"scenario": "seed", "points": [{}] * a.launches}))
    print(f"{a.launches} seed-protocol launches; embedded Ray with {a.num_cpus} CPUs; os.cpu_count() = {os.cpu_count()}")
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    sweep.start_ray(None, a.num_cpus)
    print(f"ray.init: {time.perf_counter() - t0:.1f} s")
    import ray

    try:
        worker_nice = ray.get(ray.remote(lambda: os.nice(0)).remote())
        own = os.nice(0)
        if worker_nice > own:
            os.nice(worker_nice - own)
        print(f"niceness: Ray workers {worker_nice}, this process (the serial loop) {os.nice(0)}")
        sweep.run_serial(launches[:2])  # JIT compilation (or cache load) in this process
        sweep.run_ray(launches[: 4 * a.num_cpus], progress=False)  # workers started, their JIT warm
        (ref,) = sweep.run_serial(launches[:1])
        print("| round | serial (s) | Ray tasks (s) | serial / Ray |")
        print("|---|---|---|---|")
        ratios, t_ser, t_ray, run_ser, run_ray = [], [], [], [], []
        for i in range(a.rounds):
            t = time.perf_counter()
            ser = sweep.run_serial(launches)
            t_ser.append(time.perf_counter() - t)
            t = time.perf_counter()
            par = sweep.run_ray(launches, progress=False)
            t_ray.append(time.perf_counter() - t)
            assert all(r.same_physics(ref) for r in ser + par), "a launch's numbers changed"
            ratios.append(t_ser[-1] / t_ray[-1])
            run_ser += [r.wall_time_s for r in ser]
            run_ray += [r.wall_time_s for r in par]
            print(f"| {i + 1} | {t_ser[-1]:.2f} | {t_ray[-1]:.2f} | {ratios[-1]:.2f} |")
        nodes = {r.node_id for r in par}
        noop = ray.remote(lambda: None)
        ray.get([noop.remote() for _ in range(a.num_cpus * 4)])
        t = time.perf_counter()
        ray.get([noop.remote() for _ in range(a.launches)])
        t_noop = time.perf_counter() - t
    finally:
        ray.shutdown()
    n = a.launches
    over = [(r - s / a.num_cpus) / n for s, r in zip(t_ser, t_ray, strict=True)]
    print(f"\nspeed-up serial / Ray: median {statistics.median(ratios):.2f} x, "
          f"range {min(ratios):.2f} - {max(ratios):.2f} x over {a.rounds} rounds (bar: >= 1.7 x on 2 cores)")
    print(f"serial: {1e3 * statistics.median(t_ser) / n:.1f} ms per launch (median round)")
    print(f"overhead per launch beyond perfect scaling on {a.num_cpus} CPUs: median {1e3 * statistics.median(over):.2f} ms "
          f"(range {1e3 * min(over):.2f} - {1e3 * max(over):.2f} ms)")
    print(f"Simulator.run per launch (median): {1e3 * statistics.median(run_ser):.1f} ms in the serial loop, "
          f"{1e3 * statistics.median(run_ray):.1f} ms in a Ray worker; Ray wall x CPUs / launches: "
          f"{1e3 * statistics.median(t_ray) * a.num_cpus / n:.1f} ms")
    print(f"empty Ray task round trip: {1e3 * t_noop / n:.2f} ms per task ({n} tasks at once)")
    print(f"every launch gave the same numbers serially and on Ray; Ray nodes used: {len(nodes)}")
    print(f"load average (1, 5, 15 min): before {load0[0]:.1f} {load0[1]:.1f} {load0[2]:.1f}, "
          f"after {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
