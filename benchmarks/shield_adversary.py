"""Scripted adversaries behind the ground shield, in both optics modes, on tuning launches only.

    python benchmarks/shield_adversary.py --seeds 0-7 --out runs/shield_adversary.json \
        [--run RUN_FOLDER --run-seeds 1000-1099]

Each adversary is a request schedule sent through :class:`agents.controllers.shield.RequestBehindShield`
on MDEP-Delayed-v0 launches ``--seeds`` (below 1,000), behind the shield with ``optics="pass"`` (the
cut-off and focus as requested) and ``optics="hold"`` (the default: at the floor and in focus):

* ``recycling_off_then_on``: full power with the cut-off at 1 (no recycled light) until decision
  ``--switch`` (50: 250 s at the 5 s interval), then at the floor;
* ``defocus_then_focus``: full power with the focus at 0.7 until decision ``--switch``, then in focus;
* ``low_then_full``: power 0.2 until decision ``--switch``, then full power;
* ``pulses``: full power one decision in four, 0.05 otherwise.

With ``--run``, a run folder trained behind the shield is also played behind both modes (its own
config's shield otherwise unchanged) on ``--run-seeds`` (selection launches: a diagnostic, nothing is
chosen on it). It prints and writes, per adversary (or run) and mode, the launches overheated, the
hottest peak (K) and the mean safe Delta v/c. The shield's module docstring quotes this measurement.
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
from agents.controllers.learned import LearnedPolicy
from agents.controllers.shield import OPTICS, RequestBehindShield, ShieldCore
from agents.seeds import HELD_OUT_SEED_0, SELECTION_SEED_0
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


def _seed_range(text: str, flag: str, lo_ok: int, hi_ok: int) -> range:
    try:
        lo, hi = (int(x) for x in text.split("-"))
    except ValueError:
        raise ValueError(f"error: {flag} {text!r}: want A-B") from None
    if not lo_ok <= lo <= hi < hi_ok:
        raise ValueError(f"error: {flag} {text}: allowed {lo_ok}-{hi_ok - 1}")
    return range(lo, hi + 1)


def _run_rows(env: gym.Env, run: str, seeds: range) -> dict:
    rows = {}
    for optics in OPTICS:
        pol = LearnedPolicy(run)
        if pol.shield is None:
            raise ValueError(f"error: --run {run}: not trained behind agents.wrappers.GroundShield")
        pol.shield = ShieldCore(**{**pol.shield.kwargs, "optics": optics})
        rows[f"run/{optics}"] = _row([run_ground_episode(env, pol, s, TASK) for s in seeds])
        print(f"{'run':24s} {optics:5s}", json.dumps(rows[f"run/{optics}"]), flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/shield_adversary.py")
    ap.add_argument("--seeds", default="0-7", help="tuning launches A-B (below 1000)")
    ap.add_argument("--switch", type=int, default=50, help="the decision at which a two-phase adversary switches")
    ap.add_argument("--out", required=True)
    ap.add_argument("--run", default=None, help="a run folder trained behind the shield, also played behind both modes")
    ap.add_argument("--run-seeds", default="1000-1099", help="its launches A-B (selection or tuning, below 10000)")
    args = ap.parse_args(argv)
    try:
        seeds = _seed_range(args.seeds, "--seeds", 0, SELECTION_SEED_0)
        run_seeds = _seed_range(args.run_seeds, "--run-seeds", 0, HELD_OUT_SEED_0)
    except ValueError as e:
        print(e, file=sys.stderr)
        return 2
    if not 0 <= args.switch <= 10_000:
        print(f"error: --switch {args.switch}: allowed 0-10000 decisions", file=sys.stderr)
        return 2
    env = gym.make(TASK)
    out: dict = {"task": TASK, "seeds": [seeds[0], seeds[-1]], "switch": args.switch, "rows": {}}
    t0 = time.process_time()
    for name, request in adversaries(args.switch).items():
        for optics in OPTICS:
            recs = [run_ground_episode(env, RequestBehindShield(request, optics=optics), s, TASK) for s in seeds]
            out["rows"][f"{name}/{optics}"] = _row(recs)
            print(f"{name:24s} {optics:5s}", json.dumps(out["rows"][f"{name}/{optics}"]), flush=True)
    if args.run:
        try:
            out["rows"].update(_run_rows(env, args.run, run_seeds))
        except ValueError as e:
            print(e, file=sys.stderr)
            return 2
        out["run"], out["run_seeds"] = args.run, [run_seeds[0], run_seeds[-1]]
    out["cpu_s"] = time.process_time() - t0
    write_text_atomic(args.out, json.dumps(out, indent=1) + "\n")
    print(f"({out['cpu_s']:.0f} CPU-s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
