# A student distilled from a privileged exact-model MPC (agents.controllers.mpc.BlindSafeExactMPC: its model
# is the episode itself; until the ground has seen the lit sail it plans for the hottest sail of the draw,
# A = 1e-5, as no ground controller can tell them apart then) on MDEP-Identify-v0 by DAgger ("learning by cheating": only the teacher is
# privileged, at training time; the student sees the observation alone). agents.distill; docs/benchmark.md,
# "Distilled students". Network and input as configs/distill/delayed.yaml (10 stacked observations,
# zero-padded). Teacher set point 0.9, cut-off margin 4 %, 5 DAgger iterations (at 0.93 and 4 iterations a
# first student overheated 34 of the 100 selection launches, late in the launch). Training launches use
# seeds 100-999 only. 3 training seeds (time):
#   for s in 0 1 2; do python -m agents.distill --config configs/distill/identify.yaml --seed $s \
#       --out runs/student_of_blind_safe_exact_mpc_identify_s$s; done
MDEP-Identify-v0:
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
  teacher: blind_safe_exact_mpc
  teacher_kwargs: {target: 0.9, margin: 1.04}
  iterations: 5
  episodes_per_iteration: 24
  beta_decay: 0.5
  episode_seeds: [100, 999]
  epochs: 40
  batch_size: 256
  learning_rate: 0.001
