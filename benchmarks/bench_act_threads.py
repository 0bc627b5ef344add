"""The CPU cost of one policy decision with torch's default thread count against one thread.

    python benchmarks/bench_act_threads.py                  # the other cores kept busy (the usual case here)
    python benchmarks/bench_act_threads.py --busy 0         # an otherwise idle machine

Builds untrained SB3 models of the benchmark's three learned kinds on MDEP-Delayed-v0's
observation (PPO [64, 64] on 10 stacked frames as the distilled students, SAC [128, 128] on 10
frames, RecurrentPPO with its 64-unit LSTMs on one frame) and times
``agents.controllers.learned.SB3Actor.act`` on one observation at a time, as the benchmark drives
it: process CPU and wall per decision, first with torch's default threads, then with one
(``use_one_torch_thread``). ``--busy N`` starts N spinning processes first, so that the other cores
are as busy as when a training runs beside an evaluation. Untrained weights cost the same as
trained ones: the work is the same matrix products.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _spin(stop) -> None:
    while not stop.is_set():
        pass


def _models():
    import gymnasium as gym
    from sb3_contrib import RecurrentPPO
    from stable_baselines3 import PPO, SAC

    import mdep_env  # noqa: F401  (registers the ids)

    one = gym.make("MDEP-Delayed-v0")
    ten = gym.wrappers.FrameStackObservation(gym.make("MDEP-Delayed-v0"), 10, padding_type="zero")
    yield "ppo, 10 frames, [64, 64]", PPO("MlpPolicy", ten, n_steps=64, device="cpu"), False, 10
    yield "sac, 10 frames, [128, 128]", SAC(
        "MlpPolicy", ten, buffer_size=1, policy_kwargs={"net_arch": [128, 128]}, device="cpu"
    ), False, 10
    yield "recurrent_ppo, LSTM 64", RecurrentPPO("MlpLstmPolicy", one, n_steps=64, device="cpu"), True, 1


def _per_decision(actor, obs: np.ndarray, n: int) -> tuple[float, float]:
    actor.reset()
    for _ in range(20):
        actor.act(obs)
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(n):
        actor.act(obs)
    return (time.process_time() - c0) / n, (time.perf_counter() - w0) / n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--busy", type=int, default=max((os.cpu_count() or 1) - 1, 0), help="spinning processes")
    ap.add_argument("--decisions", type=int, default=300)
    a = ap.parse_args()
    import torch

    from agents.controllers.learned import FrameHistory, SB3Actor, use_one_torch_thread

    default_threads = torch.get_num_threads()
    models = list(_models())
    stop = mp.Event()
    spinners = [mp.Process(target=_spin, args=(stop,), daemon=True) for _ in range(a.busy)]
    for p in spinners:
        p.start()
    try:
        obs = np.random.default_rng(0).normal(size=20).astype(np.float32)
        rows = {}
        for threads in (default_threads, 1):
            if threads == 1:
                use_one_torch_thread()
            for name, model, recurrent, stack in models:
                actor = SB3Actor(model, recurrent, None, FrameHistory(stack))
                rows.setdefault(name, {})[threads] = _per_decision(actor, obs, a.decisions)
    finally:
        stop.set()
        for p in spinners:
            p.join()
    print(f"{os.cpu_count()} cores, {a.busy} kept busy; torch default threads {default_threads}; per decision:")
    for name, r in rows.items():
        (cd, wd), (c1, w1) = r[default_threads], r[1]
        print(
            f"  {name}: {default_threads} threads {cd * 1e3:.2f} ms CPU ({wd * 1e3:.2f} wall), "
            f"1 thread {c1 * 1e3:.2f} ms CPU ({w1 * 1e3:.2f} wall): {cd / c1:.1f} x the CPU"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
