# As configs/ppo_lagrangian/delayed_warm_start.yaml (PPO-Lagrangian warm-started from the delay-aware DAgger
# student of the MPC), with exploration kept off the cut-off and a multiplier that can come back down.
# In the first warm-start pilot (docs/learning.md) the deterministic policy was good from the start
# (evaluation returns 0.6-2.2 at 40k steps) while the stochastic training launches were destroyed
# (mean return -112 in the first rollout, launches ending after ~63 of 100 steps): the student holds the
# cut-off 4 % above the Doppler threshold, and a std of e^-2 = 0.135 on the action (0.047 on the cut-off
# ratio) pushes it below, which sends the recycled light out of the sail's band. Here the action std is
# e^-2.5 on the power and e^-5 on the cut-off and the focus; the multiplier steps 0.1 per unit of
# excess cost, capped at 5 (configs/ppo_lagrangian/delayed_delay_aware_lambda5.yaml).
#   python -m agents.train --config configs/ppo_lagrangian/delayed_warm_start_quiet_cutoff.yaml --seed 0 \
#       --out runs/lag_warm_q_s0 --n-timesteps 300000 --no-progress --tensorboard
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
  normalize: "dict(norm_obs=True, norm_reward=False)"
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
warm_start:
  student: runs/student_of_mpc_delayed_da_s0   # relative to the working directory
  log_std: [-2.5, -5.0, -5.0]   # power, cut-off, focus
  value_epochs: 20
  imitation_coef: 1.0
  imitation_decay_steps: 150000
  imitation_epochs: 1
