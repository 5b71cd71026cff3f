# TD3 hyperparameters per env (rl-baselines3-zoo's format; docs/interop.md). CLI --timesteps /
# --n-envs override.
uav_chase_env/HoverChase-v0: &td3
  n_envs: 4
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: 1.0e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.98
  tau: 0.005
  train_freq: 4
  gradient_steps: 2
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[128, 128])"

uav_chase_env/FixedWingChase-v0: *td3
