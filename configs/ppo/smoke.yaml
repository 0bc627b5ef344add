# A tiny PPO run for the tests (a few thousand steps, short launches: t_F = 50 s, 10 steps).
MDEP-v0:
  n_envs: 2
  n_timesteps: 2000
  policy: 'MlpPolicy'
  n_steps: 64
  batch_size: 64
  n_epochs: 2
  learning_rate: !!float 3e-4
  normalize: true
  policy_kwargs: "dict(net_arch=[32, 32])"
  env_kwargs: "dict(overrides={'launch.t_final_s': 50.0})"
  env_wrapper:
    - agents.wrappers.StructuredActionWrapper:
        shaping_penalty: 20.0
        shaping_margin: 0.985
agents:
  seed: 0
  vec_env: dummy
  eval_freq: 1000
  n_eval_episodes: 2
  checkpoint_freq: 1000
