"""Throughput and memory of the MDEP Gymnasium env (issue 5's speed bar).

    python benchmarks/bench_env.py                  # all sections
    python benchmarks/bench_env.py --steps 20000 --episodes 10000
    python benchmarks/bench_env.py --only single,async
    python benchmarks/bench_env.py --only compare --baseline /work/wt/baseline   # against main, same run

Prints:
* compare (with ``--baseline TREE``): this tree against another in the same run, in
  alternating rounds of whole episodes: random-action steps/s on MDEP-v0 (wall and CPU),
  the step-cost percentiles and their ratios, and whether observations and rewards are
  bit for bit the same for the same seeds and actions;
* single process: env steps per second with uniform random actions on MDEP-v0
  (through ``gymnasium.make``, i.e. with its wrappers), wall and CPU time, and the
  share of the time spent inside the simulator (its compiled kernel, and all
  Simulator calls);
* MDEPVectorEnv (``gymnasium.make_vec("MDEP-v0", num_envs=N)``, 2 workers: the main
  process and one worker process) for each N of ``--num-envs``: env steps per second
  and the ratio to the same N sub-envs stepped in one process with the same seeds and
  actions (bar: >= 1.7), in alternating rounds; the median ratio of the rounds is
  printed with its quartiles, and the ratio's factors: the work of the blocks against
  the one process (two busy cores, the info codec), the slowest block against the mean
  (the batch waits for it), and the wall time against the slowest block (the barrier);
* the tail: the distribution of one step's wall time (a synchronous batch waits for
  its slowest sub-env);
* the ceiling: two independent processes doing the same work at once, against one
  (what 2 cores give with no barrier and no messages);
* Gymnasium's AsyncVectorEnv (``vectorization_mode="async"``, one process per env)
  and SyncVectorEnv, for comparison;
* memory: RSS at the start and end of 10,000 episodes (each cut after
  ``--episode-steps`` steps so the run stays short; every episode goes through
  a full reset of the env and the simulator).

Random actions are drawn with numpy beforehand (Box.sample costs ~30 us per call,
as much as the env layer). The machine's load from other processes is printed:
with two cores, concurrent jobs lower every figure, the async ratio most.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def rss_mb() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def _proc_cpu_s(pid: int) -> float:
    """User + system CPU time of a live process, s (from /proc/PID/stat)."""
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _actions(n: int, dim: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, dim)).astype(np.float32)


def single(env_id: str, steps: int, kwargs: dict) -> tuple[float, float]:
    import gymnasium as gym

    from mdep_env.physics import cavity

    env = gym.make(env_id, **kwargs)
    acts = _actions(4096, env.action_space.shape[0])
    env.reset(seed=0)

    def run(n: int) -> tuple[int, int]:
        k = 0
        eps = 0
        lengths = 0
        while k < n:
            _, _, term, trunc, _ = env.step(acts[k % 4096])
            k += 1
            lengths += 1
            if term or trunc:
                env.reset()
                eps += 1
        return eps, lengths

    run(500)  # warm-up (JIT cache load, first allocations)
    t0, c0 = time.perf_counter(), time.process_time()
    eps, _ = run(steps)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sps = steps / wall
    print(
        f"single process ({env_id}, {kwargs or 'defaults'}): {steps} steps, {eps} episodes "
        f"(mean length {steps / max(eps, 1):.1f})"
    )
    print(f"  {sps:8.0f} steps/s wall   {steps / cpu:8.0f} steps/s CPU   {1e6 / sps:7.1f} us/step")

    # where the time goes: time every Simulator call (a second, instrumented pass)
    timers = {"advance_to": 0.0, "other simulator calls": 0.0}
    kernel = [0.0]
    depth = [0]
    orig = {}
    names = (
        "advance_to",
        "set_controls",
        "reset",
        "spectrum",
        "ledger",
        "pop_peak_temperature_K",
        "emitted_J",
    )
    for name in names:
        f = getattr(cavity.Simulator, name)
        orig[name] = f

        def wrap(*a, _f=f, _n=name, **k):
            if depth[0]:  # nested call (ledger -> emitted_J, set_controls -> state): counted by the outer one
                return _f(*a, **k)
            depth[0] += 1
            t = time.perf_counter()
            try:
                return _f(*a, **k)
            finally:
                depth[0] -= 1
                dt = time.perf_counter() - t
                timers["advance_to" if _n == "advance_to" else "other simulator calls"] += dt

        setattr(cavity.Simulator, name, wrap)
    state_prop = cavity.Simulator.state

    def state_get(self):
        if depth[0]:
            return state_prop.fget(self)
        t = time.perf_counter()
        try:
            return state_prop.fget(self)
        finally:
            timers["other simulator calls"] += time.perf_counter() - t

    cavity.Simulator.state = property(state_get)
    try:
        inner = env.unwrapped
        t0 = time.perf_counter()
        n = min(steps, 5000)
        k = 0
        while k < n:
            sim = inner.simulator
            w0 = sim._wall
            _, _, term, trunc, _ = env.step(acts[k % 4096])
            kernel[0] += sim._wall - w0
            k += 1
            if term or trunc:
                env.reset()
        total = time.perf_counter() - t0
    finally:
        for name, f in orig.items():
            setattr(cavity.Simulator, name, f)
        cavity.Simulator.state = state_prop
    sim_all = timers["advance_to"] + timers["other simulator calls"]
    print(
        f"  share of time (instrumented pass, {n} steps): compiled kernel {kernel[0] / total:5.1%}, "
        f"Simulator.advance_to {timers['advance_to'] / total:5.1%}, "
        f"all Simulator calls {sim_all / total:5.1%}, "
        f"env layer + wrappers {1 - sim_all / total:5.1%} ({(total - sim_all) / n * 1e6:.0f} us/step)"
    )
    env.close()
    return sps, steps / cpu


def vector(env_id: str, steps: int, workers: int, mode: str, kwargs: dict) -> tuple[float, float]:
    """Env steps per second of a Gymnasium vector env; also the CPU-bound projection for idle cores.

    The projection accounts the CPU time of the main process (process_time) and of the
    workers (their user + system time, read after they exit): with ``workers`` idle cores
    the wall time per vector step is at least max(worker CPU per step, total CPU / cores).
    """
    import gymnasium as gym

    venv = gym.make_vec(env_id, num_envs=workers, vectorization_mode=mode, **kwargs)
    acts = _actions(4096, venv.single_action_space.shape[0])
    batch = np.stack([acts[np.arange(i * workers, (i + 1) * workers) % 4096] for i in range(4096)])
    venv.reset(seed=0)
    n_vec = steps // workers
    for i in range(200):
        venv.step(batch[i])
    pids = [p.pid for p in getattr(venv, "processes", [])]
    w0 = sum(_proc_cpu_s(p) for p in pids)
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(n_vec):
        venv.step(batch[i % 4096])
    wall, main_cpu = time.perf_counter() - t0, time.process_time() - c0
    w1 = sum(_proc_cpu_s(p) for p in pids)
    venv.close()
    sps = n_vec * workers / wall
    print(f"{mode} vector env, {workers} workers: {n_vec * workers} env steps, {sps:8.0f} env steps/s (wall)")
    proj = float("nan")
    if mode == "async":
        per_step = (w1 - w0) / (n_vec * workers)  # the workers' CPU over the timed steps only
        main_per_vec = main_cpu / n_vec
        wall_vec = max(per_step, (workers * per_step + main_per_vec) / min(workers, os.cpu_count() or 1))
        proj = workers / wall_vec
        print(
            f"  CPU: worker {per_step * 1e6:.0f} us per env step, main process {main_per_vec * 1e6:.0f} us "
            f"per vector step -> {proj:8.0f} env steps/s on {workers} idle cores"
        )
    return sps, proj


def _one_process(envs: list, batches: np.ndarray, seed: int) -> float:
    """Env steps per second of ``envs`` stepped in this process, as a vector env with NextStep autoreset would."""
    for i, e in enumerate(envs):
        e.reset(seed=seed + i)
    ended = [False] * len(envs)
    t0 = time.perf_counter()
    for batch in batches:
        for i, e in enumerate(envs):
            if ended[i]:
                e.reset()
                ended[i] = False
            else:
                _, _, term, trunc, _ = e.step(batch[i])
                ended[i] = term or trunc
    return batches.shape[0] * len(envs) / (time.perf_counter() - t0)


def mdep_vector(env_id: str, episodes: int, workers: int, num_envs: list[int], rounds: int) -> None:
    """MDEPVectorEnv against the same sub-envs, seeds and actions stepped in one process.

    Rounds alternate (one process, vector env, one process, ...); each round resets both
    with the same seeds and plays the same action batches for ``episodes`` whole episodes
    per sub-env, so both do the same physics (the cost of a step varies ~10x along a
    launch and ~2x between launches: comparing different episodes would measure the
    episodes, not the vector env). Many short rounds and their median ratio keep the
    figure steady on a shared machine, whose speed drifts by +-20 % within seconds.
    """
    import gymnasium as gym

    for n in num_envs:
        envs = [gym.make(env_id) for _ in range(n)]
        dim = envs[0].action_space.shape[0]
        n_vec = episodes * (envs[0].unwrapped.n_steps + 1)  # + 1: the NextStep reset after each episode
        venv = gym.make_vec(env_id, num_envs=n, num_workers=workers)
        inner = venv.unwrapped
        ratios, rates, singles, work, imbalance, barrier = [], [], [], [], [], []
        for r in range(rounds):
            batches = _actions(n_vec * n, dim, seed=100 + r).reshape(n_vec, n, dim)
            s1 = _one_process(envs, batches, seed=1000 * r)
            venv.reset(seed=1000 * r)
            busy_sum = busy_max = 0.0
            t0 = time.perf_counter()
            for batch in batches:
                venv.step(batch)
                b = inner.block_seconds
                busy_sum += b.sum()
                busy_max += b.max()
            wall = time.perf_counter() - t0
            v = n_vec * n / wall
            singles.append(s1)
            rates.append(v)
            ratios.append(v / s1)
            work.append(busy_sum * s1 / (n_vec * n))  # the blocks' stepping time / the one process's time
            imbalance.append(busy_max / (busy_sum / inner.num_workers))
            barrier.append(wall / busy_max)
        venv.close()
        for e in envs:
            e.close()
        print(
            f"MDEPVectorEnv, {n} envs on {workers} workers: {np.median(rates):8.0f} env steps/s; the same "
            f"{n} envs in one process {np.median(singles):6.0f}; ratio {np.median(ratios):.2f} "
            f"(median of {rounds} rounds of {n_vec * n} steps; quartiles {np.quantile(ratios, 0.25):.2f}-"
            f"{np.quantile(ratios, 0.75):.2f})"
        )
        print(
            f"  ratio = {inner.num_workers} / (work x imbalance x barrier): work in the blocks / one process "
            f"{np.median(work):.3f}, slowest block / mean block {np.median(imbalance):.3f} "
            f"(quartiles {np.quantile(imbalance, 0.25):.2f}-{np.quantile(imbalance, 0.75):.2f}), "
            f"wall / slowest block {np.median(barrier):.3f}"
        )


def step_costs(env_id: str, episodes: int) -> None:
    """The distribution of one env step's wall time with random actions: what a synchronous batch waits for."""
    import gymnasium as gym

    env = gym.make(env_id)
    acts = _actions(episodes * 100 + 100, env.action_space.shape[0], seed=5)
    env.reset(seed=0)
    env.step(acts[0])
    cost, alive = [], []
    k = 0
    for ep in range(episodes):
        env.reset(seed=ep)
        while True:
            t0 = time.perf_counter()
            _, _, term, trunc, info = env.step(acts[k % len(acts)])
            cost.append(time.perf_counter() - t0)
            alive.append(info["components_alive"])
            k += 1
            if term or trunc:
                break
    env.close()
    c = np.array(cost) * 1e6
    a = np.array(alive)
    top = np.argsort(c)[-max(1, len(c) // 200) :]  # the costliest 0.5 %
    print(
        f"step cost over {episodes} episodes ({len(c)} steps): median {np.median(c):.0f} us, "
        f"90 % {np.quantile(c, 0.9):.0f} us, 99 % {np.quantile(c, 0.99):.0f} us, max {c.max():.0f} us; "
        f"the costliest 0.5 % have {int(a[top].min())}-{int(a[top].max())} live components "
        f"(median over all steps {int(np.median(a))})"
    )


def _compare_worker(env_id: str) -> None:
    """Serve episodes over stdin/stdout for :func:`compare` (runs with PYTHONPATH set to one tree)."""
    import hashlib
    import json
    import sys

    import gymnasium as gym

    import mdep_env  # noqa: F401  (registers the ids)
    from mdep_env.physics import kernel

    env = gym.make(env_id)
    dim = env.action_space.shape[0]
    env.reset(seed=0)
    env.step(np.zeros(dim, np.float32))  # the kernel's first call (cache load) outside the timings
    # CPU time inside the compiled kernel: the Simulator looks kernel.advance up at each call
    in_kernel = [0.0]
    advance = kernel.advance

    def timed_advance(*a):
        c = time.process_time()
        try:
            return advance(*a)
        finally:
            in_kernel[0] += time.process_time() - c

    kernel.advance = timed_advance
    for line in sys.stdin:
        cmd = json.loads(line)
        costs, costs_cpu, obs_all, rew_all = [], [], [], []
        wall = cpu = 0.0
        in_kernel[0] = 0.0
        for ep in range(cmd["episodes"]):
            seed = cmd["seed"] + ep
            acts = _actions(env.unwrapped.n_steps + 1, dim, seed=seed)
            w0, c0 = time.perf_counter(), time.process_time()
            obs, _ = env.reset(seed=seed)
            obs_all.append(obs)
            k = 0
            while True:
                t0, c0s = time.perf_counter(), time.process_time()
                obs, rew, term, trunc, _ = env.step(acts[k])
                costs.append(time.perf_counter() - t0)
                costs_cpu.append(time.process_time() - c0s)
                obs_all.append(obs)
                rew_all.append(rew)
                k += 1
                if term or trunc:
                    break
            wall += time.perf_counter() - w0
            cpu += time.process_time() - c0
        o = np.array(obs_all, np.float32)
        r = np.array(rew_all, np.float64)
        reply = {
            "wall": wall,
            "cpu": cpu,
            "kernel": in_kernel[0],
            "costs_cpu": costs_cpu,
            "costs": costs,
            "digest": hashlib.sha256(o.tobytes() + r.tobytes()).hexdigest(),
        }
        if cmd.get("dump"):
            reply["obs"] = o.tolist()
            reply["rew"] = r.tolist()
        print(json.dumps(reply), flush=True)


def compare(env_id: str, baseline: str, rounds: int, episodes: int) -> None:
    """This tree against another (e.g. the current main) in the same run: steps/s, the step-cost tail, identity.

    One worker process per tree (``PYTHONPATH`` set to it, the same interpreter); each round
    both play the same ``episodes`` whole episodes (same seeds and random actions; the
    order of the two alternates between rounds). Printed: random-action steps/s of each
    (median over rounds of steps / wall, and CPU), the median and quartiles of the per-round
    ratio, the step-cost percentiles over all rounds with their ratios, and whether the
    observations and rewards are bit for bit the same (else the largest difference).
    """
    import json
    import subprocess
    import sys
    from pathlib import Path

    trees = {"baseline": str(Path(baseline).resolve()), "this": str(Path(__file__).resolve().parents[1])}
    procs = {}
    for name, tree in trees.items():
        procs[name] = subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve()), "--compare-worker", "--env", env_id],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": tree},
        )

    def ask(name: str, cmd: dict) -> dict:
        p = procs[name]
        p.stdin.write(json.dumps(cmd) + "\n")
        p.stdin.flush()
        return json.loads(p.stdout.readline())

    rate = {n: [] for n in trees}
    rate_cpu = {n: [] for n in trees}
    costs = {n: [] for n in trees}
    costs_cpu = {n: [] for n in trees}
    outside = {n: [] for n in trees}  # per-step time outside the kernel loop (env layer, facade, wrappers)
    ratios, ratios_cpu, same = [], [], True
    for r in range(rounds):
        cmd = {"episodes": episodes, "seed": 1000 * r}
        order = list(trees) if r % 2 == 0 else list(trees)[::-1]
        out = {n: ask(n, cmd) for n in order}
        for n, o in out.items():
            steps = len(o["costs"])
            rate[n].append(steps / o["wall"])
            rate_cpu[n].append(steps / o["cpu"])
            costs[n].extend(o["costs"])
            costs_cpu[n].extend(o["costs_cpu"])
            outside[n].append((o["cpu"] - o["kernel"]) / steps)
        ratios.append(rate["this"][-1] / rate["baseline"][-1])
        ratios_cpu.append(rate_cpu["this"][-1] / rate_cpu["baseline"][-1])
        if out["this"]["digest"] != out["baseline"]["digest"]:
            same = False
            d = {n: ask(n, {**cmd, "dump": True}) for n in trees}
            a, b = np.array(d["this"]["obs"]), np.array(d["baseline"]["obs"])
            diff = np.abs(a - b).max() if a.shape == b.shape else float("inf")
            rd = np.abs(np.array(d["this"]["rew"]) - np.array(d["baseline"]["rew"])).max() if a.shape == b.shape else 0
            print(f"  round {r}: observations differ, max |obs diff| {diff:.3g}, max |reward diff| {rd:.3g}")
    for p in procs.values():
        p.stdin.close()
        p.wait(timeout=30)
    n_steps = len(costs["this"]) // rounds
    print(f"{env_id}, this tree against {trees['baseline']}: {rounds} alternating rounds of {episodes} episodes "
          f"({n_steps} steps each)")
    for n in trees:
        print(f"  {n:9s} {np.median(rate[n]):7.0f} steps/s wall, {np.median(rate_cpu[n]):7.0f} steps/s CPU (medians)")
    print(f"  speed-up this / baseline: {np.median(ratios):.2f}x wall (quartiles {np.quantile(ratios, 0.25):.2f}-"
          f"{np.quantile(ratios, 0.75):.2f}), {np.median(ratios_cpu):.2f}x CPU (quartiles "
          f"{np.quantile(ratios_cpu, 0.25):.2f}-{np.quantile(ratios_cpu, 0.75):.2f})")
    for n in trees:
        print(f"  {n:9s} CPU per step outside the compiled kernel (env layer, Simulator facade, wrappers, "
              f"resets): {np.median(outside[n]) * 1e6:5.1f} us (median over rounds)")
    for label, data in (("wall", costs), ("CPU", costs_cpu)):
        pct = {n: np.percentile(np.array(data[n]) * 1e6, [50, 90, 99, 100]) for n in trees}
        for n in trees:
            m, p90, p99, mx = pct[n]
            print(f"  {n:9s} step cost ({label}): median {m:6.0f} us, 90 % {p90:6.0f} us, 99 % {p99:6.0f} us, "
                  f"max {mx:6.0f} us")
        b, t = pct["baseline"], pct["this"]
        print(f"  step cost ({label}) baseline / this: median {b[0] / t[0]:.2f}x, 99 % {b[2] / t[2]:.2f}x, "
              f"max {b[3] / t[3]:.2f}x")
    print(f"  observations and rewards for the same seeds and actions: "
          f"{'bit for bit identical' if same else 'DIFFERENT (see above)'}")


def _ceiling_worker(env_id: str, n: int, seed: int, barrier, out) -> None:
    import gymnasium as gym

    envs = [gym.make(env_id) for _ in range(n)]
    dim = envs[0].action_space.shape[0]
    batches = _actions(2 * (envs[0].unwrapped.n_steps + 1) * n, dim, seed=100 + seed).reshape(-1, n, dim)
    _one_process(envs, batches[:20], seed=seed)  # warm-up
    barrier.wait()
    t0 = time.perf_counter()  # CLOCK_MONOTONIC: comparable between processes
    _one_process(envs, batches, seed=1000 * seed)
    out.put((t0, time.perf_counter()))


def ceiling(env_id: str, n: int, rounds: int) -> None:
    """What two cores give two independent processes doing the same work (no barrier, no messages).

    Each round runs ``n`` sub-envs for 2 episodes in one process, then the same in two
    processes started together; the ratio is twice the lone wall time over the pair's
    (first start to last end). It bounds what any 2-worker vector env can reach here.
    """
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    ratios = []
    for r in range(rounds):
        walls = []
        for k in (1, 2):
            q = ctx.Queue()
            bar = ctx.Barrier(k)
            ps = [ctx.Process(target=_ceiling_worker, args=(env_id, n, r, bar, q)) for _ in range(k)]
            for p in ps:
                p.start()
            spans = [q.get() for _ in range(k)]
            for p in ps:
                p.join()
            walls.append(max(e for _, e in spans) - min(s for s, _ in spans))
        ratios.append(2.0 * walls[0] / walls[1])
    print(
        f"two independent processes, {n} envs each, against one: {np.median(ratios):.2f}x "
        f"(median of {rounds} rounds; quartiles {np.quantile(ratios, 0.25):.2f}-{np.quantile(ratios, 0.75):.2f})"
    )


def async_without_info(env_id: str, steps: int, workers: int) -> float:
    """Env steps per second of AsyncVectorEnv when every info dict is dropped: the IPC floor."""
    import gymnasium as gym

    class NoInfo(gym.Wrapper):
        def step(self, action):
            obs, rew, term, trunc, _ = self.env.step(action)
            return obs, rew, term, trunc, {}

        def reset(self, **kw):
            return self.env.reset(**kw)[0], {}

    venv = gym.vector.AsyncVectorEnv([lambda: NoInfo(gym.make(env_id)) for _ in range(workers)])
    venv.reset(seed=0)
    act = np.zeros(venv.action_space.shape, np.float32)
    for _ in range(100):
        venv.step(act)
    n_vec = steps // workers
    t0 = time.perf_counter()
    for _ in range(n_vec):
        venv.step(act)
    sps = n_vec * workers / (time.perf_counter() - t0)
    venv.close()
    print(f"async vector env without infos, {workers} workers: {sps:8.0f} env steps/s (wall)")
    return sps


def memory(env_id: str, episodes: int, episode_steps: int, kwargs: dict) -> None:
    import gymnasium as gym

    env = gym.make(env_id, **kwargs)
    acts = _actions(4096, env.action_space.shape[0])
    env.reset(seed=0)
    for i in range(20):
        env.step(acts[i])
    marks = {}
    start = rss_mb()
    t0 = time.perf_counter()
    k = 0
    for ep in range(episodes):
        env.reset(seed=ep)
        for _ in range(episode_steps):
            _, _, term, trunc, _ = env.step(acts[k % 4096])
            k += 1
            if term or trunc:
                break
        if ep + 1 in (episodes // 10, episodes // 2):
            marks[ep + 1] = rss_mb()
    end = rss_mb()
    wall = time.perf_counter() - t0
    mid = "  ".join(f"after {e}: {m:.1f} MB" for e, m in marks.items())
    print(
        f"memory over {episodes} episodes (<= {episode_steps} steps each, {k} steps, {wall:.1f} s): "
        f"RSS start {start:.1f} MB  {mid}  end {end:.1f} MB  (change {end - start:+.1f} MB)"
    )
    env.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--env", default="MDEP-v0")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--episodes", type=int, default=10000)
    p.add_argument("--episode-steps", type=int, default=3)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--num-envs", default="2,8,16", help="comma list of MDEPVectorEnv sizes")
    p.add_argument("--rounds", type=int, default=15, help="alternating one-process/vector rounds per size")
    p.add_argument("--round-episodes", type=int, default=2, help="episodes per sub-env in a round")
    p.add_argument(
        "--only",
        default="single,tail,mdep,ceiling,async,memory",
        help="comma list of: compare (needs --baseline), single, tail, mdep, ceiling, sync, async, async_noinfo, memory",
    )
    p.add_argument("--ledger-every-step", action="store_true", help="also time info_ledger='step'")
    p.add_argument("--baseline", help="a tree to compare with in the 'compare' section (e.g. a main checkout)")
    p.add_argument("--compare-rounds", type=int, default=20)
    p.add_argument("--compare-episodes", type=int, default=2)
    p.add_argument("--compare-worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument(
        "--fixed-focus", action="store_true", help="also time MDEP-v0 with the focus fixed at optimum"
    )
    args = p.parse_args(argv)
    if args.compare_worker:
        _compare_worker(args.env)
        return 0
    import mdep_env.envs.registration  # noqa: F401  (registers the ids if mdep_env does not)

    print(f"CPUs: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    parts = set(args.only.split(","))
    sps = sps_cpu = None
    if "compare" in parts:
        if not args.baseline:
            p.error("the compare section needs --baseline TREE")
        compare(args.env, args.baseline, args.compare_rounds, args.compare_episodes)
    if "single" in parts:
        sps, sps_cpu = single(args.env, args.steps, {})
        if args.fixed_focus:
            single(args.env, args.steps, {"fixed": {"focus_ratio": 1.0}})
        if args.ledger_every_step:
            single(args.env, args.steps, {"info_ledger": "step"})
    if "tail" in parts:
        step_costs(args.env, 80)
    if "mdep" in parts:
        sizes = [int(x) for x in args.num_envs.split(",")]
        mdep_vector(args.env, args.round_episodes, args.workers, sizes, args.rounds)
    if "ceiling" in parts:
        ceiling(args.env, 8, min(args.rounds, 7))
    for mode in ("sync", "async"):
        if mode in parts:
            v, proj = vector(args.env, args.steps, args.workers, mode, {})
            if sps:
                print(f"  ratio to single process: {v / sps:.2f} (wall)", end="")
                print(f", {proj / sps_cpu:.2f} (CPU-bound projection)" if proj == proj else "")
    if "async_noinfo" in parts:
        v = async_without_info(args.env, args.steps, args.workers)
        if sps:
            print(f"  ratio to single process: {v / sps:.2f} (wall)")
    if "memory" in parts:
        memory(args.env, args.episodes, args.episode_steps, {})
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
