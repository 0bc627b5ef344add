# PPO on MDEP-Delayed-v0's raw action space (power, cut-off, focus as the env defines them): no heuristic
# inside. Training-only reward term: agents.controllers.learned.SafetyMarginReward (-20 x the excess of the
# step's peak over 0.98 T_limit). Headline rows of docs/benchmark.md; 5 training seeds (0-4):
#   for s in 0 1 2 3 4; do nice -n 10 python -m agents.train --config configs/ppo/delayed.yaml --seed $s \
#       --out runs/ppo_delayed_s$s --max-minutes 13 --no-progress; done
# The budget (13 min per seed on 2 shared cores) was set by the session's deadline, not by convergence.
MDEP-Delayed-v0:
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 256            # x 8 envs = 2048 steps per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.995)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
  env_wrapper:
    - agents.controllers.learned.SafetyMarginReward:
        penalty: 20.0
        margin: 0.98
# settings of agents.train (rl-zoo3 ignores this key); frequencies in env steps
agents:
  seed: 0
  vec_env: dummy
  eval_env: MDEP-Delayed-v0
  eval_freq: 40000
  n_eval_episodes: 5
  checkpoint_freq: 100000
