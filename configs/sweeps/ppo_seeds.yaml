# The shipped policy's recipe (configs/ppo/default.yaml, 2e6 steps) over five training seeds and two
# learning rates: ten trials, each evaluated on 20 selection episodes of MDEP-Randomized-v0 every 2e5 steps.
# One trial takes about 40 minutes on one core (docs/agents.md); run it on a cluster:
#   python -m agents.sweep --config configs/sweeps/ppo_seeds.yaml --address auto --out /shared/sweeps/ppo_seeds
name: ppo_seeds
train_config: ../ppo/default.yaml
param_space:
  seed: {grid_search: [0, 1, 2, 3, 4]}
  learning_rate: {grid_search: [1.0e-4, 3.0e-4]}
cpus_per_trial: 1
evaluation:
  episodes: 20
  seed_offset: 1000
  every: 200000
metric: delta_v_mean
mode: max
