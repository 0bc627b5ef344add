"""Training steps per second of the SAC and RecurrentPPO configs (agents.train), for their wall-time budgets.

    nice python benchmarks/bench_algorithms.py                      # the four configs
    nice python benchmarks/bench_algorithms.py configs/sac/delayed.yaml --sac-steps 2000

Each config trains in this process, in a temporary run folder, for a fixed number of env steps:
RecurrentPPO two whole rollout + update cycles (``n_envs x n_steps`` each), SAC ``--sac-warmup``
steps without updates (its ``learning_starts`` lowered to that) and then ``--sac-steps`` with
its gradient steps, as the bulk of a full run. A callback records the env steps, the process's
CPU time and the wall time at every rollout start; printed per config: env steps per CPU-second
and per wall-second over the measured part (RecurrentPPO: from the first rollout start to the
last, so the updates are in; SAC: after the warm-up), and the CPU time the config's
``n_timesteps`` would take at that rate (SAC: its own ``learning_starts`` at the warm-up rate,
the rest at the measured one). One torch thread (agents.train's setting); the CPU rate is what
an uncontended core gives, the wall rate depends on what else the machine runs.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(HERE))

CONFIGS = (
    "configs/sac/delayed.yaml",
    "configs/sac/identify.yaml",
    "configs/recurrent_ppo/delayed.yaml",
    "configs/recurrent_ppo/identify.yaml",
)


def measure(config: Path, sac_warmup: int, sac_steps: int) -> dict:
    from stable_baselines3.common.callbacks import BaseCallback

    from agents.train import train
    from agents.train_config import load_config, read_config_mapping

    class Clock(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.marks: list[tuple[int, float, float]] = []

        def _on_rollout_start(self) -> None:
            self.marks.append((self.num_timesteps, time.process_time(), time.perf_counter()))

        def _on_training_end(self) -> None:
            self._on_rollout_start()

        def _on_step(self) -> bool:
            return True

    env_id, hp, agent = load_config(config)
    data, _ = read_config_mapping(config)
    data.setdefault("agents", {})["algo"] = agent["algo"]
    if agent["algo"] == "sac":
        start = sac_warmup
        data[env_id]["learning_starts"] = sac_warmup
        steps = sac_warmup + sac_steps
    else:
        cycle = int(hp["n_envs"]) * int(hp["n_steps"])
        start, steps = 0, 2 * cycle
    clock = Clock()
    with tempfile.TemporaryDirectory() as tmp:
        train(data, out=Path(tmp) / "run", n_timesteps=steps, verbose=0, progress="none", callbacks=[clock])
    marks = np.array(clock.marks)
    first = marks[np.flatnonzero(marks[:, 0] >= start)[0]]
    last = marks[-1]
    cpu_rate = (last[0] - first[0]) / (last[1] - first[1])
    wall_rate = (last[0] - first[0]) / (last[2] - first[2])
    total = int(hp["n_timesteps"])
    cpu_s = total / cpu_rate
    warm_rate = None
    if agent["algo"] == "sac":
        w = marks[marks[:, 0] <= start]
        warm_rate = (w[-1, 0] - w[0, 0]) / (w[-1, 1] - w[0, 1]) if len(w) > 1 and w[-1, 1] > w[0, 1] else None
        ls = min(int(hp.get("learning_starts", 100)), total)
        cpu_s = ls / warm_rate + (total - ls) / cpu_rate if warm_rate else cpu_s
    return {
        "config": str(config.relative_to(HERE)) if config.is_relative_to(HERE) else str(config),
        "algo": agent["algo"],
        "measured_steps": int(last[0] - first[0]),
        "steps_per_cpu_s": float(cpu_rate),
        "steps_per_wall_s": float(wall_rate),
        "warmup_steps_per_cpu_s": warm_rate,
        "n_timesteps": total,
        "full_run_cpu_min": cpu_s / 60.0,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=list(CONFIGS))
    ap.add_argument("--sac-warmup", type=int, default=500, help="SAC learning_starts during the measurement")
    ap.add_argument("--sac-steps", type=int, default=1000, help="SAC env steps measured after the warm-up")
    a = ap.parse_args(argv)
    for c in a.configs:
        r = measure(HERE / c if not Path(c).is_absolute() else Path(c), a.sac_warmup, a.sac_steps)
        warm = f" (warm-up {r['warmup_steps_per_cpu_s']:.0f})" if r["warmup_steps_per_cpu_s"] else ""
        print(
            f"{r['config']}: {r['algo']}, {r['measured_steps']} steps measured: {r['steps_per_cpu_s']:.1f} steps per "
            f"CPU-s{warm}, {r['steps_per_wall_s']:.1f} per wall-s; {r['n_timesteps']} steps -> "
            f"{r['full_run_cpu_min']:.0f} CPU-min",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
