# Warm-started PPO-Lagrangian on MDEP-Delayed-v0 (agents.warm_start): the policy starts as the DAgger student
# of the MPC on the same delay-aware input and network (configs/distill/delayed_delay_aware.yaml), its action
# std set to e^-2, VecNormalize's observation statistics from the student's, the value function pretrained on
# the student's DAgger rollouts (Monte-Carlo returns of the env reward, gamma 0.995), and after each PPO
# update an imitation pass coef(t) |mu(s) - mu_student(s)|^2 on the rollout's states, coef decaying linearly
# from 1 to 0 over the first 150k env steps. The reward is the env's, unnormalised (norm_reward False: the
# value targets of the pretraining are in its units). Cost and budget as
# configs/ppo_lagrangian/delayed_delay_aware.yaml. Pilot of docs/learning.md (issue 23):
#   python -m agents.distill --config configs/distill/delayed_delay_aware.yaml --seed 0 \
#       --out runs/student_of_mpc_delayed_da_s0
#   python -m agents.train --config configs/ppo_lagrangian/delayed_warm_start.yaml --seed 0 \
#       --out runs/lag_warm_s0 --n-timesteps 300000 --no-progress --tensorboard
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
  log_std: -2.0
  value_epochs: 20
  imitation_coef: 1.0
  imitation_decay_steps: 150000
  imitation_epochs: 1
