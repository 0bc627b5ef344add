# A student distilled from a privileged exact-model MPC (agents.controllers.mpc.BlindSafeExactMPC: its model
# is the episode itself; until the ground has seen the lit sail it plans for the hottest sail of the draw,
# A = 1e-5, as no ground controller can tell them apart then) on MDEP-Identify-v0 by DAgger ("learning by
# cheating": only the teacher is privileged, at training time; the student sees the observation alone).
# agents.distill; docs/benchmark.md, "Distilled students". Network as configs/distill/delayed.yaml; input the
# last 16 observations (80 s, zero-padded): late in the launch the round trip reaches ~60 s, longer than the
# 10 frames (50 s) of the first students, whose violations came late. Teacher set point 0.87, cut-off margin
# 4 %, 6 DAgger iterations of 24 launches, and an asymmetric squared error on the power (over_weight 3: the
# 1/4 expectile), because a student with 16 frames and a plain squared error (training seed 0) still
# overheated 15 of the 100 selection launches, 13 of them at steps 11-15, where it must tell a hot sail
# from a cold one by its first telemetry. Training launches use seeds 100-999 only. Training seeds 0 and 1
# were run (seed 2 did not fit the session):
#   for s in 0 1 2; do python -m agents.distill --config configs/distill/identify.yaml --seed $s \
#       --out runs/student_of_blind_safe_exact_mpc_identify_s$s; done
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
  teacher: blind_safe_exact_mpc
  teacher_kwargs: {target: 0.87, margin: 1.04}
  iterations: 6
  episodes_per_iteration: 24
  beta_decay: 0.5
  episode_seeds: [100, 999]
  epochs: 40
  batch_size: 256
  learning_rate: 0.001
  over_weight: 3.0
