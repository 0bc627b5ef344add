# A tiny RecurrentPPO run for the tests (a few hundred steps, short launches: t_F = 50 s, 10 steps), on
# the raw action space without frame stacking (the LSTM carries the history) and the training reward of
# configs/recurrent_ppo/delayed.yaml.
MDEP-v0:
  n_envs: 2
  n_timesteps: 256
  policy: 'MlpLstmPolicy'
  n_steps: 32
  batch_size: 32
  n_epochs: 1
  gamma: 0.99
  learning_rate: lin_3e-4
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.99)"
  policy_kwargs: "dict(net_arch=dict(pi=[16], vf=[16]), lstm_hidden_size=8, n_lstm_layers=1, activation_fn=nn.Tanh)"
  env_kwargs: "dict(overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0)"
  env_wrapper:
    - agents.wrappers.SafetyMarginReward:
        penalty: 20.0
        margin: 0.98
        forfeit: true
        violation_penalty: 0.5
agents:
  seed: 0
  eval_freq: 128
  n_eval_episodes: 2
  checkpoint_freq: 128
