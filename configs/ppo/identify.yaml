# PPO on MDEP-Identify-v0's raw action space (power, cut-off, focus as the env defines them): no heuristic
# inside. Training-only reward (agents.wrappers.SafetyMarginReward): -20 x the excess of the
# step's true peak over 0.98 T_limit, and the first step past T_limit ends the episode and takes back
# everything it earned plus 0.5 (an overheated launch scores 0 in the benchmark). Headline rows of
# docs/benchmark.md. Initial action std e^-2 (0.14): at e^-1 (0.37) the first 281k steps of a trial run
# (exploratory, not reported) settled on a near-dark policy (evaluation return 0.06), the exploration
# noise alone overheating the sail.
# 5 training seeds (0-4), 250k steps each:
#   for s in 0 1 2 3 4; do nice -n 5 python -m agents.train --config configs/ppo/identify.yaml --seed $s \
#       --out runs/ppo_identify_s$s --no-progress; done
MDEP-Identify-v0:
  n_envs: 8
  n_timesteps: !!float 2.5e5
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-2.0)"
  env_wrapper:
    - agents.wrappers.SafetyMarginReward:
        penalty: 20.0
        margin: 0.98
        forfeit: true
        violation_penalty: 0.5
agents:
  seed: 0
  vec_env: batched
  eval_env: MDEP-Identify-v0
  eval_freq: 40000
  n_eval_episodes: 5
  checkpoint_freq: 100000
