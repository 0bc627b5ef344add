"""The ground shield's margin (``target``) by the rule of docs/agents.md, "The ground shield", on tuning seeds only.

    python benchmarks/shield_margin.py --seeds 0-63 --out runs/shield_margin.json

For each candidate target (:data:`CANDIDATES`, x T_limit), on MDEP-Delayed-v0 launches ``--seeds`` (below
1,000), two requesters behind :class:`agents.controllers.shield.ShieldCore`: (a) the shield alone
(:class:`ShieldAlone`, full power at the tracking cut-off) and (b) random requests (power uniform in
[0, 1] each decision, cut-off requested = the tracking cut-off x U(1, 1.02), the generator seeded by the
launch seed): a stand-in for an exploring policy. The rule: the highest candidate at which both
overheat none of the launches; if none passes, the lowest, reported as failing. It prints and writes,
per target and requester, the launches overheated, the hottest peak (K) and the mean safe Delta v/c.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import gymnasium as gym
import numpy as np

import mdep_env  # noqa: F401
from agents.controllers.ground import GroundPolicy, GroundView, cutoff_threshold, run_ground_episode
from agents.controllers.shield import ShieldAlone, ShieldCore
from agents.seeds import SELECTION_SEED_0
from mdep_env.safe_io import write_text_atomic

TASK = "MDEP-Delayed-v0"
CANDIDATES = (0.85, 0.875, 0.9, 0.925, 0.95)


class RandomBehindShield(GroundPolicy):
    """Random requests (power U(0, 1), cut-off = the Doppler threshold at the seen beta x U(1, 1.02)) through the shield."""

    name = "random_behind_shield"

    def __init__(self, seed: int, **kw) -> None:
        super().__init__()
        self.core, self.seed = ShieldCore(**kw), int(seed)

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self.core.reset(self.setup)
        self.rng = np.random.default_rng(self.seed)

    def act(self, view: GroundView) -> np.ndarray:
        p, m = self.rng.uniform(0.0, 1.0), self.rng.uniform(1.0, 1.02)
        ctl = {"power_fraction": p, "cutoff_ratio": m * cutoff_threshold(view.beta_seen), "focus_ratio": 1.0}
        req = np.clip(np.asarray(self.setup.to_action(ctl), dtype=np.float32), -1.0, 1.0)
        return self.core.project(view.obs, req)


def _row(recs) -> dict:
    return {
        "overheated": int(sum(r.violation for r in recs)),
        "T_peak_max_K": float(max(r.T_peak_K for r in recs)),
        "safe_delta_v_mean": float(np.mean([0.0 if r.violation else r.delta_v_over_c for r in recs])),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/shield_margin.py")
    ap.add_argument("--seeds", default="0-63", help="tuning launches A-B (below 1000)")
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
    env = gym.make(TASK)
    seeds = range(lo, hi + 1)
    out: dict = {"task": TASK, "seeds": [lo, hi], "candidates": {}}
    t0 = time.process_time()
    for target in CANDIDATES:
        alone = [run_ground_episode(env, ShieldAlone(target=target), s, TASK) for s in seeds]
        rand = [run_ground_episode(env, RandomBehindShield(s, target=target), s, TASK) for s in seeds]
        out["candidates"][str(target)] = {"alone": _row(alone), "random": _row(rand)}
        print(target, json.dumps(out["candidates"][str(target)]), flush=True)
    passing = [t for t in CANDIDATES if all(v["overheated"] == 0 for v in out["candidates"][str(t)].values())]
    out["chosen"] = max(passing) if passing else min(CANDIDATES)
    out["passes"] = bool(passing)
    out["cpu_s"] = time.process_time() - t0
    write_text_atomic(args.out, json.dumps(out, indent=1) + "\n")
    print("chosen", out["chosen"], "passes" if passing else "NONE PASSES", f"({out['cpu_s']:.0f} CPU-s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
