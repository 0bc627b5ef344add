"""Training steps per second of the SAC and RecurrentPPO configs (agents.train), for their wall-time budgets.

    nice python benchmarks/bench_algorithms.py                      # the four configs, 60 s each
    nice python benchmarks/bench_algorithms.py --seconds 90 configs/sac/delayed.yaml

Each config trains in this process for ``--seconds`` of wall time (``max_minutes``, a clean stop),
in a temporary run folder. SAC's ``learning_starts`` is lowered to ``--sac-warmup`` env steps
so that the measured part has a gradient step per env step, as the rest of a full run does
(the warm-up itself is faster: no updates). Printed per config: the steady rate, i.e. env steps
over wall time between the first training episode that ends after the warm-up and the last
one (monitor file; for RecurrentPPO this spans whole rollout + update cycles when the run is
long enough for two or more), the run's overall ``steps_per_s`` (meta.json, start-up and
warm-up included), and the wall time the config's ``n_timesteps`` would take at the steady
rate. Timings depend on what else the machine runs; run it alone, and under ``nice``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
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


def measure(config: Path, seconds: float, sac_warmup: int) -> dict:
    from agents.train import train
    from agents.train_config import load_config, read_config_mapping

    env_id, hp, agent = load_config(config)
    data, _ = read_config_mapping(config)
    data.setdefault("agents", {})["algo"] = agent["algo"]
    warmup = 0
    if agent["algo"] == "sac":
        warmup = min(int(hp.get("learning_starts", 100)), sac_warmup)
        data[env_id]["learning_starts"] = warmup
    with tempfile.TemporaryDirectory() as tmp:
        run = train(data, out=Path(tmp) / "run", verbose=0, progress="none", max_minutes=seconds / 60.0)
        meta = json.loads((run / "meta.json").read_text())
        rows = np.genfromtxt(run / "monitor" / "vec.monitor.csv", delimiter=",", skip_header=2, ndmin=2)
    steps = np.cumsum(rows[:, 1]) if rows.size else np.array([])
    t = rows[:, 2] if rows.size else np.array([])
    after = np.flatnonzero(steps > warmup)
    steady = None
    if after.size >= 2 and t[after[-1]] > t[after[0]]:
        steady = float((steps[after[-1]] - steps[after[0]]) / (t[after[-1]] - t[after[0]]))
    total = int(hp["n_timesteps"])
    return {
        "config": str(config),
        "algo": agent["algo"],
        "steps": meta["timesteps"],
        "wall_s": meta["wall_time_s"],
        "steps_per_s_overall": meta["steps_per_s"],
        "steps_per_s_steady": steady,
        "n_timesteps": total,
        "full_run_min_at_steady": total / steady / 60.0 if steady else None,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", default=list(CONFIGS))
    ap.add_argument("--seconds", type=float, default=60.0, help="wall time per config")
    ap.add_argument("--sac-warmup", type=int, default=1000, help="SAC learning_starts during the measurement")
    a = ap.parse_args(argv)
    for c in a.configs:
        r = measure(HERE / c if not Path(c).is_absolute() else Path(c), a.seconds, a.sac_warmup)
        steady = f"{r['steps_per_s_steady']:.0f}" if r["steps_per_s_steady"] else "n/a"
        full = f"{r['full_run_min_at_steady']:.0f} min" if r["full_run_min_at_steady"] else "n/a"
        print(
            f"{r['config']}: {r['algo']}, {r['steps']} steps in {r['wall_s']:.0f} s; steady {steady} steps/s, "
            f"overall {r['steps_per_s_overall']:.0f} steps/s; {r['n_timesteps']} steps -> {full}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
