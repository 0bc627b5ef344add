# RecurrentPPO (sb3-contrib, an LSTM policy) on MDEP-Delayed-v0's raw action space (power, cut-off, focus
# as the env defines them): no heuristic inside, no frame stacking (the LSTM carries the history). The
# training reward and PPO settings of configs/ppo/delayed.yaml (agents.wrappers.SafetyMarginReward:
# -20 x the excess of the step's true peak over 0.98 T_limit; the first step past T_limit ends the episode
# and takes back everything it earned plus 0.5). One 64-unit LSTM for the actor and one for the critic
# (sb3-contrib's default enable_critic_lstm), then 64-unit heads.
# 3 training seeds (0-2), 250k steps each: 1,172-1,502 s wall per seed on 2026-12-22 next to another
# training (seed 0: 2,955 s, short of CPU for its first 35 min; benchmarks/bench_algorithms.py: 158 steps
# per CPU-second; docs/training.md). Results: docs/benchmark.md.
#   for s in 0 1 2; do nice -n 5 python -m agents.train --config configs/recurrent_ppo/delayed.yaml --seed $s \
#       --out runs/recurrent_ppo_delayed_s$s --no-progress; done
MDEP-Delayed-v0:
  n_envs: 8
  n_timesteps: !!float 2.5e5
  policy: 'MlpLstmPolicy'
  n_steps: 256            # x 8 envs = 2048 steps per update; sequences of whole 100-step launches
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
  policy_kwargs: "dict(net_arch=dict(pi=[64], vf=[64]), lstm_hidden_size=64, n_lstm_layers=1, log_std_init=-1.0)"
  env_wrapper:
    - agents.wrappers.SafetyMarginReward:
        penalty: 20.0
        margin: 0.98
        forfeit: true
        violation_penalty: 0.5
agents:
  algo: recurrent_ppo
  seed: 0
  vec_env: batched
  eval_env: MDEP-Delayed-v0
  eval_freq: 40000
  n_eval_episodes: 5
  checkpoint_freq: 100000
