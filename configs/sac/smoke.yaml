# A tiny SAC run for the tests (a few hundred steps, short launches: t_F = 50 s, 10 steps), on the raw
# action space with a 3-frame stack and the training reward of configs/sac/delayed.yaml.
MDEP-v0:
  n_envs: 2
  n_timesteps: 300
  policy: 'MlpPolicy'
  buffer_size: 1000
  learning_starts: 64
  batch_size: 32
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.99
  ent_coef: 'auto'
  learning_rate: !!float 3e-4
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.99)"
  policy_kwargs: "dict(net_arch=dict(pi=[16, 16], qf=[16, 16]), activation_fn=nn.ReLU)"
  env_kwargs: "dict(overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0)"
  env_wrapper:
    - agents.wrappers.SafetyMarginReward:
        penalty: 20.0
        margin: 0.98
        forfeit: true
        violation_penalty: 0.5
    - gymnasium.wrappers.FrameStackObservation:
        stack_size: 3
        padding_type: zero
agents:
  seed: 0
  eval_freq: 100
  n_eval_episodes: 2
  checkpoint_freq: 100
