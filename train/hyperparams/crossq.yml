# CrossQ (sb3-contrib) hyperparameters per env (rl-baselines3-zoo's format; docs/interop.md).
# Defaults that train: CrossQ needs no target networks, so one gradient step per env step.
uav_chase_env/HoverChase-v0: &crossq
  n_envs: 4
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: 1.0e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], qf=[512, 512]))"

uav_chase_env/FixedWingChase-v0: *crossq
