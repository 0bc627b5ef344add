# Two PPO trials (training seeds 0 and 1) of 1,024 steps on short launches, evaluated on two
# selection episodes every 512 steps: the tests' sweep.
#   python -m agents.sweep --config configs/sweeps/tiny.yaml --out runs/sweeps/tiny
name: tiny
train_config: tiny_ppo.yaml
param_space:
  seed: {grid_search: [0, 1]}
cpus_per_trial: 1
evaluation:
  episodes: 2
  seed_offset: 1000
  every: 512
metric: delta_v_mean
mode: max
