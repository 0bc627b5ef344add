# A student distilled by DAgger (agents.distill) from the robust MPC (agents.controllers.robust_mpc, issue 22:
# the benchmark's model-based row on MDEP-Delayed-v0, ground view only, no privilege at any time) on
# the raw 20-entry observation (no input wrapper).
# One of three students that differ only in the input (raw / frame_stack / delay_aware), the warm starts
# of issue 23's ablation (observation x safety x start). Network, normalisation and fit as
# configs/distill/delayed_delay_aware.yaml. Teacher: the robust MPC's tuned settings
# (agents/tuning_cache/MDEP-Delayed-v0.json, "robust_mpc") with the set point lowered to 0.93 and the
# cut-off margin raised to 4 %, the safety margins the MPC students of Delayed use (docs/benchmark.md,
# "Distilled students": the tuned 0.5 % cut-off margin gave 23/100 cut-off failures). Training launches
# use seeds 100-999 only. Training seed 0 (2026-12-22, 201 s wall): on selection launches 1000-1019
# 4/20 overheated, safe Delta v/c 0.0821, deterministic return mean -7.57 (cut-off failures, peaks to 1.7e5 K)
# (python -m agents.selection --task MDEP-Delayed-v0 --runs <folder> --group raw --seeds 1000-1019).
#   python -m agents.distill --config configs/distill/delayed_robust_raw.yaml --seed 0 \
#       --out runs/student_of_robust_mpc_delayed_raw_s0
MDEP-Delayed-v0:
  n_envs: 1
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-3.0)"
agents:
  seed: 0
distill:
  teacher: robust_mpc
  teacher_kwargs: {target: 0.93, margin: 1.04}
  iterations: 4
  episodes_per_iteration: 24
  beta_decay: 0.5
  episode_seeds: [100, 999]
  epochs: 40
  batch_size: 256
  learning_rate: 0.001
