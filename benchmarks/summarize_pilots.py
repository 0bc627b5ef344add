"""Summarise pilot training runs (issue 23) into one small JSON: learning curves and the multiplier, per run.

    python benchmarks/summarize_pilots.py runs/pilots/lag_da_s0 runs/pilots/lag_raw_s0 ... --out docs/learning_pilots.json

Per run: the config's algo and input wrapper, steps, wall time, steps/s, and every 8th update of
``progress.csv`` (env steps, training episode return of the last 100 launches, ``lagrangian/lambda``,
``lagrangian/ep_cost_mean``, the action std, and where logged the PID integral and the fraction of training
launches overheated) plus the evaluation callback's means.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

KEYS = {
    "steps": "time/total_timesteps",
    "ep_return": "rollout/ep_rew_mean",
    "lambda": "lagrangian/lambda",
    "ep_cost": "lagrangian/ep_cost_mean",
    "std": "train/std",
    "pid_integral": "lagrangian/pid_integral",
    "overheated_fraction": "lagrangian/overheated_fraction",
    "imitation_coef": "warm_start/imitation_coef",
}


def summary(run: Path, every: int = 8) -> dict:
    meta = json.loads((run / "meta.json").read_text())
    rows = [r for r in csv.DictReader(open(run / "progress.csv")) if r.get("lagrangian/lambda")]
    curve = [
        {k: (float(r[c]) if r.get(c) not in (None, "") else None) for k, c in KEYS.items()}
        for i, r in enumerate(rows)
        if i % every == 0 or i == len(rows) - 1
    ]
    return {
        "run": run.name,
        "algo": meta.get("algo"),
        "wrapper": meta.get("wrapper"),
        "warm_start": (meta.get("warm_start") or {}).get("student"),
        "status": meta.get("status"),
        "timesteps": meta.get("timesteps"),
        "wall_time_s": round(meta.get("wall_time_s") or 0.0, 1),
        "steps_per_s": round(meta.get("steps_per_s") or 0.0, 1),
        "eval_timesteps": meta.get("eval_timesteps"),
        "eval_return_mean": [round(x, 4) for x in meta.get("eval_return_mean") or []],
        "curve": curve,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    out = [summary(Path(r)) for r in a.runs]
    tmp = Path(a.out).with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1))
    tmp.replace(a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
