# Round-4 screen variant s_pid of docs/learning.md (MDEP-Delayed-v0, seed 0, selection launches 1000-1049); a variant of
# configs/ppo_lagrangian/delayed_pid.yaml (its comments below).
# PPO-Lagrangian on MDEP-Delayed-v0 with the delay-aware input and a PID Lagrange multiplier (issue 23, round 4 of
# docs/learning.md). Against configs/ppo_lagrangian/delayed_delay_aware_lambda5.yaml: the multiplier is a PID
# controller on the episode cost (Stooke, Achiam & Abbeel 2020; agents.ppo_lagrangian.update_pid_multiplier)
# instead of gradient ascent, which in rounds 1-3 reached its cap within ~50k steps and stayed there long after
# the policy was within budget; 16 envs x 256 steps = 4096 steps an update (~40 launches: a less noisy episode
# cost); the batched env (agents.vec_env: auto).
#   python -m agents.train --config configs/ppo_lagrangian/delayed_pid.yaml --seed 0 --out runs/lag_pid_s0 \
#       --n-timesteps 200000 --progress lines --verbose 0
MDEP-Delayed-v0:
  n_envs: 16
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_steps: 256            # x 16 envs = 4096 steps per update (~40 launches)
  batch_size: 512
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
  pid_kp: 0.05            # per unit of excess mean episode cost: an excess of 20 alone gives lambda 1
  pid_ki: 0.002           # the integral: 0.002 an update per unit of excess
  pid_kd: 0.02            # on a rising episode cost only
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.995)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-2.0)"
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
