# TD3 hyperparameters per env (rl-baselines3-zoo style). CLI --timesteps / --n-envs override.
HoverChase-v0:
  n_envs: 4
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 1.0e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.98
  tau: 0.005
  train_freq: 4
  gradient_steps: 2
  action_noise: normal_0.1
  policy_kwargs: {net_arch: [128, 128]}

FixedWingChase-v0:
  n_envs: 4
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 1.0e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.98
  tau: 0.005
  train_freq: 4
  gradient_steps: 2
  action_noise: normal_0.1
  policy_kwargs: {net_arch: [128, 128]}
