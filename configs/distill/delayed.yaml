# A student distilled from the MPC on MDEP-Delayed-v0 by DAgger (agents.distill; docs/benchmark.md,
# "Distilled students"). The env section is what LearnedPolicy loads: the policy architecture of
# configs/ppo/delayed.yaml on 10 stacked observations (the last 10 decisions, 50 s: longer than the
# round trip, 18-50 s), zero-padded before the first. Training launches use seeds 100-999 only.
# Teacher: the tuned MPC with its set point lowered to 0.93 and its cut-off margin raised to 4 % over
# the Doppler threshold (chosen on selection seeds 1000-1099, docs/benchmark.md).
#   for s in 0 1 2 3 4; do python -m agents.distill --config configs/distill/delayed.yaml --seed $s \
#       --out runs/student_of_mpc_delayed_s$s; done
MDEP-Delayed-v0:
  n_envs: 1
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-3.0)"
  env_wrapper:
    - gymnasium.wrappers.FrameStackObservation:
        stack_size: 10
        padding_type: zero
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
