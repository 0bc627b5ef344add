MDEP-Identify-v0:
  n_envs: 1
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False)
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-3.0)
  env_wrapper:
  - gymnasium.wrappers.FrameStackObservation:
      stack_size: 16
      padding_type: zero
  n_timesteps: 14336
agents:
  seed: 0
  vec_env: dummy
  eval_env: null
  eval_freq: 20000
  n_eval_episodes: 10
  checkpoint_freq: 100000
  checkpoint_minutes: 10.0
  device: cpu
distill:
  teacher: blind_safe_exact_mpc
  teacher_kwargs:
    target: 0.87
    margin: 1.04
  iterations: 6
  episodes_per_iteration: 24
  beta_decay: 0.5
  episode_seeds:
  - 100
  - 999
  epochs: 40
  batch_size: 256
  learning_rate: 0.001
  over_weight: 3.0
