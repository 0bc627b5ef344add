#!/usr/bin/env bash
# The main job, on a fresh machine: set up .venv, then on the default scenario (MDEP-v0) the shipped PPO
# policy against the baselines (the nominal episode once: its episodes are all the same; 100 randomised
# launches), the seed protocol's figures of merit, the seed paper's figures; a summary of what was written
# where and PASS/FAIL against the headline numbers (agents/main_job.py). Arguments go to `mdep simulate`.
# Expected times are for 2 cores; a loaded machine takes up to twice as long.
set -euo pipefail
cd "$(dirname "$0")"
OUT=out
T0=$SECONDS
stage() { printf '\n== stage %s (expected %s; %d s so far)\n' "$1" "$2" "$((SECONDS - T0))"; }

stage "1/6: set up .venv (CPU torch 2.13.0, then the package)" "2-6 min fresh (132 s on a quiet machine, 348 s loaded), ~20 s when installed"
bash ./setup.sh

stage "2/6: compile the simulator and env kernels (numba; cached in __pycache__ after the first run)" \
      "40 s-4 min the first time (40 s quiet, 219 s loaded), ~5 s after"
echo "compiling numba kernels: nothing else prints until this finishes ..."
.venv/bin/python - <<'PY'
import time
t0 = time.perf_counter()
import gymnasium as gym
import numpy as np
import mdep_env  # noqa: F401
env = gym.make("MDEP-v0")
env.reset(seed=0)
env.step(np.zeros(env.action_space.shape, dtype=np.float32))
print(f"kernels ready ({time.perf_counter() - t0:.0f} s)")
PY

stage "3/6: the nominal MDEP-v0 episode, every policy (deterministic: one episode each)" "~30 s, mostly loading"
.venv/bin/python -m agents.evaluate --episodes 1 --scenarios MDEP-v0 --out "$OUT/agents/nominal"

stage "4/6: 100 randomised launches (MDEP-Randomized-v0, seeds 0-99), every policy" "40 s-3 min"
.venv/bin/python -m agents.evaluate --episodes 100 --scenarios MDEP-Randomized-v0 --out "$OUT/agents/randomized"

stage "5/6: the seed protocol's figures of merit (mdep simulate)" "~5 s"
.venv/bin/mdep simulate "$@"
.venv/bin/mdep simulate seed --json > "$OUT/simulate_seed.json"

stage "6/6: the seed paper's figures 1-6 (mdep figures)" "25-70 s"
.venv/bin/mdep figures --out "$OUT/figures" --quiet

printf '\n== done in %d s\n' "$((SECONDS - T0))"
.venv/bin/python -m agents.main_job --out "$OUT"
