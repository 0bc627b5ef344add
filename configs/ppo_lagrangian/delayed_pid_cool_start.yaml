# The round-4 choice of docs/learning.md (issue 23): PPO-Lagrangian from scratch (no teacher, no shield) on the
# delay-aware input, with the PID multiplier of configs/ppo_lagrangian/delayed_pid.yaml and three changes the screen
# on selection launches 1000-1049 chose:
# * a cool start: the action head's bias starts the policy at power 0.15 (SB3 starts it at 0, power 0.5, which
#   overheats 50-70 % of the training launches; PPO then moves the mean only ~std x sqrt(2 KL) an update, and
#   within 300k steps it had not come down);
# * exploration on the power only (log-std -3: 0.025 in power fraction), none to speak of on the cut-off and focus;
# * 1024 steps an update (16 envs x 64) instead of 4096: four times as many updates for the same steps.
# And the PID on the relative excess (J_C - d) / (J_C + d) in [-1, 1] (pid_relative): on the absolute excess the
# integral winds up ~50 x faster than it unwinds (the cost is >= 0 with a budget of 1, the excess runs to ~50); an
# integral gain of 0.002 left the multiplier at 0.6 with the episode cost at 0, one of 0.01 took the integral to 4.6
# in 81 updates and the multiplier to its cap of 5 (it falls by at most 0.01 an update).
#   python -m agents.train --config configs/ppo_lagrangian/delayed_pid_cool_start.yaml --seed 0 \
#       --out runs/lag_pid_cool_s0 --n-timesteps 600000 --progress lines --verbose 0
MDEP-Delayed-v0:
  n_envs: 16
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_steps: 64             # x 16 envs = 1024 steps per update (every 0.64 launches: PPO moves the mean ~std x sqrt(2 KL) an update)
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
  failure_cost: 100.0     # the step that destroys the sail (> 1500 K, the env ends the launch)
  lagrangian_init: 0.0
  lagrangian_max: 5.0     # both advantages are standardised: at 5 the cost outweighs the reward 5:1
  pid_kp: 1.0             # per unit of relative excess: lambda 0.9 at 20 x the budget, -1 (clipped at 0) at no cost
  pid_ki: 0.05            # the integral: +-0.05 an update at most (100 updates from 0 to the cap and back)
  pid_kd: 0.02            # on a rising episode cost only (absolute)
  pid_relative: true
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.995)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  action_log_std_init: [-3.0, -5.0, -5.0]   # power std 0.05 (0.025 in power fraction); the cut-off and focus barely explore
  action_mean_init: [-0.7, 0.0, 0.0]        # first launches at power 0.15 (half power overheats most launches), cut-off 0.65, focus 1
  env_wrapper:
    - agents.wrappers.DelayAwareObservation:
        n_commands: 18
agents:
  algo: ppo_lagrangian
  seed: 0
  vec_env: auto
  eval_env: MDEP-Delayed-v0
  eval_freq: 50000
  n_eval_episodes: 5
  checkpoint_freq: 100000
