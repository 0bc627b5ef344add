MDEP-Delayed-v0:
  n_envs: 8
  n_timesteps: 400000
  policy: MlpPolicy
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  normalize: dict(norm_obs=True, norm_reward=True, gamma=0.995)
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)
  env_wrapper:
  - agents.controllers.learned.SafetyMarginReward:
      penalty: 20.0
      margin: 0.98
      forfeit: true
      violation_penalty: 0.5
agents:
  seed: 1
  vec_env: dummy
  eval_env: MDEP-Delayed-v0
  eval_freq: 40000
  n_eval_episodes: 5
  checkpoint_freq: 100000
  checkpoint_minutes: 10.0
  device: cpu
  resumed_from: null
