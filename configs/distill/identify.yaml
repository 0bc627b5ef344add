# A student distilled from a privileged exact-model MPC (agents.controllers.mpc.BlindSafeExactMPC: its model
# is the episode itself; until the ground has seen the lit sail it plans for the hottest sail of the draw,
# A = 1e-5, as no ground controller can tell them apart then) on MDEP-Identify-v0 by DAgger ("learning by
# cheating": only the teacher is privileged, at training time; the student sees the observation alone).
# agents.distill; docs/benchmark.md, "Distilled students". Network as configs/distill/delayed.yaml; input the
# last 16 observations (80 s, zero-padded): late in the launch the round trip reaches ~60 s, longer than the
# 10 frames (50 s) of the first students, whose violations came late. Cut-off margin 4 %, 6 DAgger
# iterations of 24 launches, and an asymmetric squared error on the power (over_weight 3: the 1/4
# expectile), because a student with 16 frames and a plain squared error still overheated 15 of the 100
# selection launches, most right after the first telemetry.
# Teacher set point 0.93 (was 0.87). On selection seeds 1000-1099 the 0.87 students (3 training seeds)
# tied the predictive thermostat (safe Delta v/c 0.0386 against 0.0381, 2/300 violations), and the 0.87
# teacher was no better than its students (0.033-0.040 on its first 24 training launches). At 0.93 the
# teacher gets 0.0415 on the same 24 launches of training seed 0 (0.87: 0.0331), and the students
# (seeds 0, 1, 2) 0.0453, 0.0465, 0.0458 with 10, 5, 5 violations: +20 % [+15 %, +26 %] paired over
# the thermostat (0.0381, 14/100). over_weight 5 at 0.93 (training seed 0) overheated 33/100 (0.0372).
# Training launches use seeds 100-999 only.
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
  teacher_kwargs: {target: 0.93, margin: 1.04}
  iterations: 6
  episodes_per_iteration: 24
  beta_decay: 0.5
  episode_seeds: [100, 999]
  epochs: 40
  batch_size: 256
  learning_rate: 0.001
  over_weight: 3.0
