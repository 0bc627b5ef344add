# SAC (Stable-Baselines3) on MDEP-Delayed-v0's raw action space (power, cut-off, focus as the env defines
# them): no heuristic inside. The training reward of configs/ppo/delayed.yaml
# (agents.wrappers.SafetyMarginReward): -20 x the excess of the step's true peak over 0.98
# T_limit, and the first step past T_limit ends the episode and takes back everything it earned plus 0.5.
# Input: the last 10 observations (gymnasium.wrappers.FrameStackObservation, zero-padded; 50 s, longer than
# the 18-50 s round trip), as configs/distill uses: SAC's networks see no history otherwise.
# Replay buffer as large as the run (nothing is forgotten). 4 envs, 2 gradient steps per vector step (one
# per 2 env steps): an SB3 SAC gradient step costs 15-30 ms of CPU here at 64-128 units (43-53 ms at
# 256), 10-20 times an env step (1.3-1.4 ms; benchmarks/bench_sac_update.py), so the updates set the pace.
# 3 training seeds (0-2), 150k steps each: 2,203-3,624 s wall per seed on 2026-12-18 (the loaded machine,
# before the env speed-up); benchmarks/bench_algorithms.py now gives 128 steps per CPU-second, 19 CPU-min
# per seed (docs/training.md). Results: docs/benchmark.md.
#   for s in 0 1 2; do nice -n 5 python -m agents.train --config configs/sac/delayed.yaml --seed $s \
#       --out runs/sac_delayed_s$s --no-progress; done
MDEP-Delayed-v0:
  n_envs: 4
  n_timesteps: !!float 1.5e5
  policy: 'MlpPolicy'
  buffer_size: 150000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 2
  tau: 0.005
  gamma: 0.995
  learning_rate: !!float 3e-4
  ent_coef: 'auto'
  target_entropy: 'auto'
  normalize: "dict(norm_obs=True, norm_reward=True, gamma=0.995)"
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], qf=[128, 128]))"
  env_wrapper:
    - agents.wrappers.SafetyMarginReward:
        penalty: 20.0
        margin: 0.98
        forfeit: true
        violation_penalty: 0.5
    - gymnasium.wrappers.FrameStackObservation:
        stack_size: 10
        padding_type: zero
agents:
  algo: sac
  seed: 0
  vec_env: batched
  eval_env: MDEP-Delayed-v0
  eval_freq: 20000
  n_eval_episodes: 5
  checkpoint_freq: 50000
