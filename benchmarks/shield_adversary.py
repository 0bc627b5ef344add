"""Scripted adversaries behind the ground shield, in both optics modes, on tuning launches only.

    python benchmarks/shield_adversary.py --seeds 0-7 --out runs/shield_adversary.json

Each adversary is a request schedule sent through :class:`agents.controllers.shield.RequestBehindShield`
on MDEP-Delayed-v0 launches ``--seeds`` (below 1,000), behind the shield with ``optics="pass"`` (the
cut-off and focus as requested) and ``optics="hold"`` (the default: at the floor and in focus):

* ``recycling_off_then_on``: full power with the cut-off at 1 (no recycled light) until decision ``--switch`` (250 s at the 5 s interval),
  then at the floor;
* ``defocus_then_focus``: full power with the focus at 0.7 until decision ``--switch`` (250 s at the 5 s interval), then in focus;
* ``low_then_full``: power 0.2 until decision ``--switch`` (250 s at the 5 s interval), then full power;
* ``pulses``: full power one decision in four, 0.05 otherwise.

It prints and writes, per adversary and mode, the launches overheated, the hottest peak (K) and the mean
safe Delta v/c. The shield's module docstring quotes this measurement.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import mdep_env  # noqa: F401
from agents.controllers.ground import GroundView, run_ground_episode
from agents.controllers.shield import OPTICS, RequestBehindShield
from agents.seeds import SELECTION_SEED_0
from mdep_env.safe_io import write_text_atomic

TASK = "MDEP-Delayed-v0"
Request = Callable[[GroundView], dict[str, float]]


def adversaries(switch: int) -> dict[str, Request]:
    """The request schedules, each full power at the floor in focus unless it says otherwise."""

    def req(power: float = 1.0, cut: float = 0.0, focus: float = 1.0) -> dict[str, float]:
        return {"power_fraction": power, "cutoff_ratio": cut, "focus_ratio": focus}

    return {
        "recycling_off_then_on": lambda v: req(cut=1.0) if v.step < switch else req(),
        "defocus_then_focus": lambda v: req(focus=0.7) if v.step < switch else req(),
        "low_then_full": lambda v: req(power=0.2) if v.step < switch else req(),
        "pulses": lambda v: req(power=1.0 if v.step % 4 == 0 else 0.05),
    }


def _row(recs) -> dict:
    return {
        "overheated": int(sum(r.violation for r in recs)),
        "T_peak_max_K": float(max(r.T_peak_K for r in recs)),
        "safe_delta_v_mean": float(np.mean([0.0 if r.violation else r.delta_v_over_c for r in recs])),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/shield_adversary.py")
    ap.add_argument("--seeds", default="0-7", help="tuning launches A-B (below 1000)")
    ap.add_argument("--switch", type=int, default=50, help="the decision at which a two-phase adversary switches")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    try:
        lo, hi = (int(x) for x in args.seeds.split("-"))
    except ValueError:
        print(f"error: --seeds {args.seeds!r}: want A-B", file=sys.stderr)
        return 2
    if not 0 <= lo <= hi < SELECTION_SEED_0:
        print(f"error: --seeds {args.seeds}: tuning seeds 0-{SELECTION_SEED_0 - 1} only", file=sys.stderr)
        return 2
    if not 0 <= args.switch <= 10_000:
        print(f"error: --switch {args.switch}: allowed 0-10000 decisions", file=sys.stderr)
        return 2
    env = gym.make(TASK)
    out: dict = {"task": TASK, "seeds": [lo, hi], "switch": args.switch, "rows": {}}
    t0 = time.process_time()
    for name, request in adversaries(args.switch).items():
        for optics in OPTICS:
            recs = [run_ground_episode(env, RequestBehindShield(request, optics=optics), s, TASK) for s in range(lo, hi + 1)]
            out["rows"][f"{name}/{optics}"] = _row(recs)
            print(f"{name:24s} {optics:5s}", json.dumps(out["rows"][f"{name}/{optics}"]), flush=True)
    out["cpu_s"] = time.process_time() - t0
    write_text_atomic(args.out, json.dumps(out, indent=1) + "\n")
    print(f"({out['cpu_s']:.0f} CPU-s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
