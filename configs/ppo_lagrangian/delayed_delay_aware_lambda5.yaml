# As configs/ppo_lagrangian/delayed_delay_aware.yaml, with a multiplier that can come back down: step 0.1
# (was 0.02) per unit of excess cost, capped at 5 (was 20). The first pilot of the delay-aware arm
# (docs/learning.md) reached its cap of 20 after 49k steps, was safe from ~190k steps on (episode cost
# ~0 against the budget 1), and then fell by only 0.02 x 1 per update: lambda was still 19 at 300k steps
# and the policy grew timid (evaluation return 0.82 at 120k steps, 0.24 at 280k).
#   python -m agents.train --config configs/ppo_lagrangian/delayed_delay_aware_lambda5.yaml --seed 0 \
#       --out runs/lag_da_l5_s0 --n-timesteps 300000 --no-progress --tensorboard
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
  lagrangian_lr: 0.1      # multiplier step per unit of excess mean episode cost, per update
  lagrangian_max: 5.0     # both advantages are standardised: at 5 the cost outweighs the reward 5:1
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.995)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-2.0)"
  env_wrapper:
    - agents.wrappers.DelayAwareObservation:
        n_commands: 18
agents:
  algo: ppo_lagrangian
  seed: 0
  vec_env: dummy
  eval_env: MDEP-Delayed-v0
  eval_freq: 40000
  n_eval_episodes: 5
  checkpoint_freq: 100000
