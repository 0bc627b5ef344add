"""Peak temperature and Delta v/c of constant commands on a few MDEP-Delayed-v0 launches (docs/learning.md, round 4).

    python benchmarks/probe_constant_power.py --seeds 1000-1003 --powers 0.05 0.1 0.2 0.5 1.0 --cutoff 0.65

Each launch is flown at one constant command (power fraction, M_DE cut-off ratio, focus 1) to the end;
the row gives, per launch, the highest step peak temperature (K, against the 1000 K limit) and the
Delta v/c. The absorptance only changes the temperature, not the trajectory, so Delta v/c is the same
on every launch; the spread of the peaks is what a policy that does not read the temperature must
stay under on the hottest launch.
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym

import mdep_env  # noqa: F401  (registers the ids)

TASK = "MDEP-Delayed-v0"


def fly(env: gym.Env, seed: int, controls: dict[str, float]) -> tuple[float, float]:
    """(highest step peak temperature in K, Delta v/c) of one launch at constant ``controls``."""
    env.reset(seed=seed)
    a = env.unwrapped.controls_to_action(controls)
    t_max = 0.0
    while True:
        _, _, terminated, truncated, info = env.step(a)
        t_max = max(t_max, float(info["T_peak_step_K"]))
        if terminated or truncated:
            return t_max, float(info["beta"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/probe_constant_power.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="1000-1003", help="launches A-B (selection range 1000-1099)")
    ap.add_argument("--powers", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.5, 1.0])
    ap.add_argument("--cutoff", type=float, default=0.65, help="M_DE cut-off ratio (the env's range 0.3-1)")
    a = ap.parse_args(argv)
    lo, _, hi = a.seeds.partition("-")
    seeds = list(range(int(lo), int(hi or lo) + 1))
    if not (1000 <= seeds[0] and seeds[-1] < 1100):
        print(f"probe_constant_power: error: --seeds {a.seeds!r}: allowed a range within 1000-1099", file=sys.stderr)
        return 2
    env = gym.make(TASK)
    for p in a.powers:
        rows = [fly(env, s, {"power_fraction": p, "cutoff_ratio": a.cutoff, "focus_ratio": 1.0}) for s in seeds]
        peaks = ", ".join(f"{t:.0f}" for t, _ in rows)
        print(f"power {p:.2f} cut-off {a.cutoff:.2f}: peaks {peaks} K; Delta v/c {rows[0][1]:.4f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
