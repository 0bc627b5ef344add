# A student distilled from the MPC on MDEP-Delayed-v0 by DAgger (agents.distill), on the delay-aware input
# (agents.wrappers.DelayAwareObservation: the observation plus the commands still in flight and the ground
# clock) instead of 10 stacked frames: the start of a warm-started PPO of the same input and network
# (configs/ppo_lagrangian/delayed_warm_start.yaml, agents.warm_start; docs/learning.md). Teacher and DAgger
# schedule as configs/distill/delayed.yaml (the tuned MPC, set point 0.93, cut-off margin 4 %). Training
# launches use seeds 100-999 only.
#   python -m agents.distill --config configs/distill/delayed_delay_aware.yaml --seed 0 \
#       --out runs/student_of_mpc_delayed_da_s0
MDEP-Delayed-v0:
  n_envs: 1
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-3.0)"
  env_wrapper:
    - agents.wrappers.DelayAwareObservation:
        n_commands: 18
agents:
  seed: 0
distill:
  teacher: mpc
  teacher_kwargs: {target: 0.93, margin: 1.04}
  iterations: 4
  episodes_per_iteration: 24
  beta_decay: 0.5
  episode_seeds: [100, 999]
  epochs: 40
  batch_size: 256
  learning_rate: 0.001
