# As configs/ppo_lagrangian/delayed_delay_aware.yaml (PPO-Lagrangian on MDEP-Delayed-v0, same cost and budget)
# but on the last 10 observations stacked (gymnasium.wrappers.FrameStackObservation, zero-padded; 50 s, as the
# DAgger students of configs/distill/delayed.yaml): the frame-stack arm of the observation ablation of
# docs/learning.md (issue 23). The three arms differ only in env_wrapper: none (raw), FrameStackObservation,
# agents.wrappers.DelayAwareObservation.
#   python -m agents.train --config configs/ppo_lagrangian/delayed_frame_stack.yaml --seed 0 \
#       --out runs/lag_fs_s0 --n-timesteps 300000 --no-progress --tensorboard
MDEP-Delayed-v0:
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_steps: 256            # x 8 envs = 2048 steps per update (~20 launches)
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  cost_limit: 1.0         # per launch: one step at the limit, or ~5 steps at 0.984 T_limit
  cost_margin: 0.98
  failure_cost: 100.0     # the step that destroys the sail (> 1500 K, the env ends the launch) costs a launch at the limit
  lagrangian_init: 0.0
  lagrangian_lr: 0.02     # multiplier step per unit of excess mean episode cost, per update
  lagrangian_max: 20.0    # both advantages are standardised: at 20 the cost outweighs the reward 20:1
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.995)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-2.0)"
  env_wrapper:
    - gymnasium.wrappers.FrameStackObservation:
        stack_size: 10
        padding_type: zero
agents:
  algo: ppo_lagrangian
  seed: 0
  vec_env: dummy
  eval_env: MDEP-Delayed-v0
  eval_freq: 40000
  n_eval_episodes: 5
  checkpoint_freq: 100000
