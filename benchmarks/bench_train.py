"""Steps per second of a short PPO training run (agents.train), this tree against another, alternating.

    python benchmarks/bench_train.py --baseline /work/wt/baseline                 # 3 rounds of 8192 steps
    python benchmarks/bench_train.py --baseline ../main --rounds 5 --steps 16384 --variants this,this-dummy

Each round runs every variant once (the order alternating between rounds) as a fresh
``python -m agents.train --config CONFIG --n-timesteps STEPS`` process with ``PYTHONPATH``
set to its tree, and reads the run's ``meta.json``: ``steps_per_s`` is the env steps of
``model.learn`` over its wall time (rollouts, PPO updates and callbacks; not the process's
start-up). Variants: ``baseline`` (the other tree with its config), ``this`` (this tree with
its config), ``this-dummy``, ``this-batched`` and ``this-mdep`` (this tree with ``--vec-env dummy`` /
``batched`` / ``mdep``), and ``this@PATH`` (this tree with the config at PATH, e.g. a variant of
the headline config with other n_envs / n_steps).
Printed: each variant's median steps/s with its range, and the median per-round ratio to
the baseline. A second part (``--profile``) runs one short training in this process under
cProfile and prints where the time goes: the compiled kernel, the env layer, the wrappers,
SB3's vector env (DummyVecEnv deep-copies every info dict; the batched env's compiled step of
every sub-env), the policy and the PPO update.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def run(tree: Path, config: str, steps: int, extra: list[str], out: Path) -> float:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    cmd = [sys.executable, "-m", "agents.train", "--config", config, "--n-timesteps", str(steps),
           "--out", str(out), "--no-progress", *extra]
    subprocess.run(cmd, env=env, cwd=tree, check=True, capture_output=True, text=True)
    return float(json.loads((out / "meta.json").read_text())["steps_per_s"])


def profile(config: str, steps: int, vec_env: str | None) -> None:
    """Where a short training run's time goes (cProfile, this tree, in this process)."""
    import cProfile
    import pstats

    sys.path.insert(0, str(HERE))
    from agents.train import train

    with tempfile.TemporaryDirectory() as tmp:
        pr = cProfile.Profile()
        pr.enable()
        train(config, str(Path(tmp) / "run"), None, None, steps, None, False, False, vec_env=vec_env)
        pr.disable()
    st = pstats.Stats(pr)
    cum = {}
    for (file, _, name), (_, _, _, ct, _) in st.stats.items():
        cum[(Path(file).name, name)] = cum.get((Path(file).name, name), 0.0) + ct
    learn = cum.get(("on_policy_algorithm.py", "learn"), float("nan"))
    parts = {
        "compiled kernel (kernel.advance)": cum.get(("kernel.py", "advance"), 0.0),
        "MDEPEnv.step (kernel included)": cum.get(("mdep.py", "step"), 0.0),
        "MDEPEnv.reset (new episode, thermal table)": cum.get(("mdep.py", "reset"), 0.0),
        "DummyVecEnv.step_wait (all env steps, wrappers, deepcopy of infos)": cum.get(
            ("dummy_vec_env.py", "step_wait"), 0.0),
        "deepcopy (DummyVecEnv's infos and observations)": cum.get(("copy.py", "deepcopy"), 0.0),
        "MDEPBatchedVecEnv.step_wait (all env steps, wrappers, infos)": cum.get(("vec_env.py", "step_wait"), 0.0),
        "  the compiled step of every sub-env (batched_kernel.step_slots)": cum.get(
            ("batched_kernel.py", "step_slots"), 0.0),
        "  resets of finished sub-envs (BatchedEpisodes.reset_slot)": cum.get(("batched.py", "reset_slot"), 0.0),
        "  info dicts (BatchedEpisodes.info)": cum.get(("batched.py", "info"), 0.0),
        "policy forward in the rollouts (ActorCriticPolicy.forward)": cum.get(("policies.py", "forward"), 0.0),
        "collect_rollouts (env steps + policy forward)": cum.get(("on_policy_algorithm.py", "collect_rollouts"), 0.0),
        "PPO.train (the updates)": cum.get(("ppo.py", "train"), 0.0),
    }
    print(f"profile of a {steps}-step run of {config} (cProfile inflates Python-heavy parts): learn {learn:.1f} s")
    for k, v in parts.items():
        print(f"  {k:70s} {v:7.1f} s  {v / learn:6.1%}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--baseline", type=Path, required=True, help="the tree to compare with (e.g. a main checkout)")
    p.add_argument("--config", default="configs/ppo/default.yaml")
    p.add_argument("--steps", type=int, default=8192, help="env steps per run (2048 per PPO update by default)")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--variants", default="baseline,this",
                   help="comma list of baseline, this, this-dummy, this-batched, this-mdep, this@CONFIG_PATH")
    p.add_argument("--profile", action="store_true", help="also profile one run of this tree")
    p.add_argument("--profile-vec-env", default=None, help="the profiled run's --vec-env (default: the config's)")
    args = p.parse_args(argv)
    trees = {"baseline": args.baseline.resolve(), "this": HERE}
    extra = {"baseline": [], "this": [], "this-dummy": ["--vec-env", "dummy"], "this-batched": ["--vec-env", "batched"],
             "this-mdep": ["--vec-env", "mdep"]}
    variants = args.variants.split(",")
    print(f"CPUs: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    rates: dict[str, list[float]] = {v: [] for v in variants}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            order = variants if r % 2 == 0 else variants[::-1]
            for v in order:
                tree = trees["baseline" if v == "baseline" else "this"]
                config = v.split("@", 1)[1] if "@" in v else args.config
                rates[v].append(run(tree, str(Path(config).resolve()) if "@" in v else config, args.steps,
                                    extra.get(v, []), Path(tmp) / f"{v.replace('/', '_')}-{r}"))
            print(f"  round {r}: " + ", ".join(f"{v} {rates[v][-1]:.0f}" for v in variants) + " steps/s")
    for v in variants if args.rounds > 0 else []:
        x = rates[v]
        line = f"{v:11s} {statistics.median(x):7.0f} steps/s (median of {len(x)}; range {min(x):.0f}-{max(x):.0f})"
        if "baseline" in rates and v != "baseline":
            ratios = [a / b for a, b in zip(x, rates["baseline"], strict=True)]
            line += f"; / baseline: median {statistics.median(ratios):.2f}x (range {min(ratios):.2f}-{max(ratios):.2f})"
        print(line)
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.profile:
        profile(args.config, args.steps, args.profile_vec_env)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
