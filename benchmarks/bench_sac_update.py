"""CPU cost of one SB3 SAC gradient step against one env step of the tasks (why configs/sac uses 2 per 4 env steps).

    nice python benchmarks/bench_sac_update.py

Prints the process CPU time per ``SAC.train`` gradient step (one torch thread, as agents.train
sets) for a 200-dimensional observation (the 10-frame stack of 20 entries) and a 3-dimensional
action, at several network widths and batch sizes (100 steps each, after 300 warm-up env steps on
a stand-in env), and the CPU time per env step of MDEP-Delayed-v0 and MDEP-Identify-v0 with random
actions (one 100-step launch each).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


class _Standin(gym.Env):
    """Observations of the stacked configs' shape; nothing simulated (only the update is timed)."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (200,))
    action_space = gym.spaces.Box(-1.0, 1.0, (3,))

    rng = np.random.default_rng(0)

    def reset(self, seed=None, options=None):
        return np.zeros(200, np.float32), {}

    def step(self, action):
        return self.rng.random(200).astype(np.float32), 0.0, False, False, {}


def main() -> int:
    import torch
    from stable_baselines3 import SAC

    import mdep_env  # noqa: F401

    torch.set_num_threads(1)
    for arch, batch in (([256, 256], 256), ([128, 128], 256), ([64, 64], 256), ([64, 64], 128)):
        m = SAC(
            "MlpPolicy", _Standin(), buffer_size=2000, learning_starts=0, batch_size=batch,
            policy_kwargs={"net_arch": arch}, device="cpu",
        )
        m.learn(300)
        t = time.process_time()
        m.train(gradient_steps=100, batch_size=batch)
        print(f"SAC gradient step, net {arch}, batch {batch}: {(time.process_time() - t) * 10:.1f} ms CPU", flush=True)
    for task in ("MDEP-Delayed-v0", "MDEP-Identify-v0"):
        env = gym.make(task)
        env.reset(seed=0)
        env.action_space.seed(0)
        t, n, done = time.process_time(), 0, False
        while not done:
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            n += 1
            done = term or trunc
        print(f"{task} env step (random actions): {(time.process_time() - t) / n * 1e3:.1f} ms CPU", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
