"""Screen training runs on selection launches (1000-1099), paired against the tuned thermostat.

    python benchmarks/select_pilots.py RUN_DIR [RUN_DIR ...] --seeds 1000-1049 --out runs/select.json

The benchmark (``agents.benchmark``) evaluates on held-out launches only (10,000 up) and scores against
the oracle, whose per-launch optimisation is not cached for selection launches; a choice between
training configs must not be made on held-out launches, so the screen is here: each run (its
``model.zip``, on the ground view through :class:`agents.controllers.learned.LearnedPolicy`) and the
tuned thermostat play the same launches; the table gives the mean Delta v/c, the overheated launches
and the mean safe Delta v/c (0 for an overheated launch), with the paired difference of the safe
Delta v/c against the thermostat and its 95 % bootstrap interval (:func:`agents.stats.paired_difference`).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from agents.seeds import HELD_OUT_SEED_0
from agents.stats import mean_interval, paired_difference
from mdep_env.safe_io import write_text_atomic

TASK = "MDEP-Delayed-v0"
HELD_OUT_START = HELD_OUT_SEED_0


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    a, b = int(lo), int(hi or lo)
    if not 1000 <= a <= b < 1100:
        raise ValueError(f"--seeds {text!r}: allowed a range within 1000-1099 (the selection launches)")
    return list(range(a, b + 1))


def _play(env, policy, seeds: list[int], setup) -> dict[str, np.ndarray]:
    from agents.controllers.ground import run_ground_episode

    dv, viol = [], []
    for s in seeds:
        r = run_ground_episode(env, policy, s, TASK, setup)
        dv.append(r.delta_v_over_c)
        viol.append(bool(r.violation))
    dv_a, viol_a = np.array(dv), np.array(viol)
    return {"delta_v": dv_a, "violation": viol_a, "safe": np.where(viol_a, 0.0, dv_a)}


def screen(run_dirs: list[Path], seeds: list[int]) -> dict[str, dict]:
    """The thermostat's and each run's row on ``seeds`` (keys: the run folders' names)."""
    import gymnasium as gym

    import mdep_env  # noqa: F401
    from agents.controllers import thermostat
    from agents.controllers.ground import setup_of
    from agents.controllers.learned import LearnedPolicy

    env = gym.make(TASK)
    setup = setup_of(env, TASK)
    ref = _play(env, thermostat.tuned(TASK, "thermostat"), seeds, setup)
    out = {"_seeds": [seeds[0], seeds[-1]]}
    for name, d in [("thermostat", None), *((Path(d).name, Path(d)) for d in run_dirs)]:
        t0 = time.process_time()
        res = ref if d is None else _play(env, LearnedPolicy(d), seeds, setup)
        row = {
            "delta_v_mean": float(res["delta_v"].mean()),
            "violations": int(res["violation"].sum()),
            "episodes": len(seeds),
            "safe_delta_v": mean_interval(res["safe"]).as_dict(),
        }
        if d is not None:
            iv, frac = paired_difference(res["safe"], ref["safe"])
            row.update(paired_vs_thermostat=iv.as_dict(), better_fraction=frac, cpu_s=time.process_time() - t0)
        out[name] = row
        pd = row.get("paired_vs_thermostat")
        pds = f"{pd['point']:+.4f} [{pd['low']:+.4f}, {pd['high']:+.4f}]" if pd else ""
        print(f"{name:32s} dv {row['delta_v_mean']:.4f}  overheated {row['violations']:2d}/{len(seeds)}  "
              f"safe {row['safe_delta_v']['point']:.4f}  paired {pds}", flush=True)
    env.close()
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/select_pilots.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="run folders (model.zip, statistics, config.yaml)")
    ap.add_argument("--seeds", default="1000-1049", help="selection launches A-B within 1000-1099")
    ap.add_argument("--out", default=None, help="write the table here as JSON")
    a = ap.parse_args(argv)
    try:
        seeds = _seeds(a.seeds)
    except ValueError as exc:
        print(f"select_pilots: error: {exc}", file=sys.stderr)
        return 2
    from agents.controllers.learned import use_one_torch_thread

    use_one_torch_thread()
    res = screen([Path(r) for r in a.runs], seeds)
    if a.out:
        write_text_atomic(Path(a.out), json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
