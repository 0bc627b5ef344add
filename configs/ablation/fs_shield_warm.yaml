# Ablation cell fs_shield_warm (issue 23, docs/learning.md round 6): MDEP-Delayed-v0, the last 10 observations stacked (gymnasium.wrappers.FrameStackObservation, zero padding);
# safety: the ground-view shield (agents.wrappers.GroundShield, target 0.925 T_limit, optics pass; first, on the raw observation) with the forfeit reward; the multiplier held at 0;
# start: warm-started from the DAgger student of the robust MPC on the same input (schedule of configs/ppo_lagrangian/delayed_warm_start_quiet_cutoff.yaml; norm_reward false, which warm starts need).
# Everything else is configs/ppo_lagrangian/delayed_pid_overheat10.yaml (tests/agents/test_ablation_configs.py checks it).
#   python -m agents.train --config configs/ablation/fs_shield_warm.yaml --seed 0 \
#       --out /work/runs/ablate/runs/fs_shield_warm_s0 --n-timesteps 300000 --progress lines --verbose 0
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
  overheat_cost: 10.0     # a step past T_limit (a violation in the benchmark): 11 with the margin's 1
  lagrangian_init: 0.0
  lagrangian_max: 5.0     # both advantages are standardised: at 5 the cost outweighs the reward 5:1
  pid_kp: 0.0             # the multiplier held at 0: no constraint in this cell
  pid_ki: 0.0             # the multiplier held at 0: no constraint in this cell
  pid_kd: 0.0             # the multiplier held at 0: no constraint in this cell
  pid_relative: true
  normalize: "dict(norm_obs=True, norm_reward=False, gamma=0.995)"   # a warm start pretrains the value on the env's returns
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  action_log_std_init: [-3.0, -5.0, -5.0]   # power std 0.05 (0.025 in power fraction); the cut-off and focus barely explore
  action_mean_init: [-0.7, 0.0, 0.0]        # first launches at power 0.15 (half power overheats most launches), cut-off 0.65, focus 1
  env_wrapper:
    - agents.wrappers.GroundShield: {optics: pass}   # the shield the ablation ran behind (its default then)
    - agents.wrappers.SafetyMarginReward:
        penalty: 20.0
        margin: 0.98
        forfeit: true
        violation_penalty: 0.5
    - gymnasium.wrappers.FrameStackObservation:
        stack_size: 10
        padding_type: zero
agents:
  algo: ppo_lagrangian
  seed: 0
  vec_env: auto
  eval_env: MDEP-Delayed-v0
  eval_freq: 50000
  n_eval_episodes: 5
  checkpoint_freq: 100000
warm_start:
  student: /work/runs/shield/students/frame_stack_s0   # DAgger student of the robust MPC on this input (branch shield)
  log_std: [-2.5, -5.0, -5.0]   # power, cut-off, focus
  value_epochs: 20
  imitation_coef: 1.0
  imitation_decay_steps: 150000
  imitation_epochs: 1
