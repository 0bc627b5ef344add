# A student distilled from the robust MPC (agents.controllers.robust_mpc, issue 22) on MDEP-Identify-v0 by
# DAgger: a ground-view teacher (no privilege at any time), which identifies the sail from telemetry with
# its own grid of simulators and plans on the plausible set. Network, input (16 frames) and fit as
# configs/distill/identify.yaml; the teacher's settings are its tuned ones (agents/tuning_cache/MDEP-Identify-v0.json,
# "robust_mpc"). Training seed 0 (2026-12-22, 258 s wall, teacher 104 CPU-s): the student overheats 91 of
# the 100 selection launches (docs/benchmark.md): these settings do not give a safe student of this teacher.
# Training launches use seeds 100-999 only.
#   for s in 0 1 2; do python -m agents.distill --config configs/distill/identify_robust.yaml --seed $s \
#       --out runs/student_of_robust_mpc_identify_s$s; done
MDEP-Identify-v0:
  n_envs: 1
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-3.0)"
  env_wrapper:
    - gymnasium.wrappers.FrameStackObservation:
        stack_size: 16
        padding_type: zero
agents:
  seed: 0
distill:
  teacher: robust_mpc
  teacher_kwargs: {}
  iterations: 6
  episodes_per_iteration: 24
  beta_decay: 0.5
  episode_seeds: [100, 999]
  epochs: 40
  batch_size: 256
  learning_rate: 0.001
  over_weight: 3.0
