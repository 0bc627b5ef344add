# PPO alone in the structured action space (agents.wrappers.StructuredActionWrapper: power fraction, and the
# cut-off as a margin 1.01-1.06 over 0.5/sqrt(D(beta)); focus optimal): no heuristic inside. rl-zoo3 format.
# Shipped as agents/policies/structured (`python -m agents.evaluate --policies ppo_structured`).
# Trained on the randomised scenario (absorptance x U(0.5, 1.5), payload ratio U(0, 1), q0 +-10 %,
# reflectances +-5 %); evaluated on MDEP-v0 and MDEP-Randomized-v0. Measured: docs/agents.md.
#   python -m agents.train --config configs/ppo/structured.yaml --out runs/structured --max-minutes 48 --ship agents/policies/structured
MDEP-Randomized-v0:
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_steps: 512            # x 8 envs = 4096 steps per update
  batch_size: 512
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
  # (power fraction, cut-off margin over 0.5/sqrt(D(beta))), focus optimal; shaping keeps T_peak < 0.985 T_limit
  env_wrapper:
    - agents.wrappers.StructuredActionWrapper:
        shaping_penalty: 20.0
        shaping_margin: 0.985
# settings of agents.train (rl-zoo3 ignores this key); frequencies in env steps
agents:
  seed: 1
  vec_env: dummy          # one process: on 2 shared cores SubprocVecEnv is not faster (docs/env.md)
  eval_env: MDEP-Randomized-v0
  eval_freq: 40000
  n_eval_episodes: 10
  checkpoint_freq: 200000
