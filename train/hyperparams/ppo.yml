# PPO hyperparameters per env, in rl-baselines3-zoo's format: this file loads unchanged in
# `python -m rl_zoo3.train --algo ppo --conf-file train/hyperparams/ppo.yml` and in train.train
# (docs/training.md, docs/interop.md). CLI --timesteps / --n-envs / --params override.
# These are the recipes of the shipped agents in train/pretrained/ (docs/training.md), which in
# addition passed --params 'env_mix=[{}, {delay: 1.0}, {pos_noise_var: 20, vel_noise_var: 20},
# {dropout_prob: 0.1, dropout_burst_mean: 0.5}, {fov_gated: true}]' (the sub-envs split over the
# five settings of the results tables; it needs n_envs >= 5, so it is not a default here; a file
# would put it in a top-level `extensions:` section, which the zoo does not read). The observation
# already carries the delayed measurement history, so an MLP can learn the predictor; the native
# batched env makes many sub-envs cheap.
uav_chase_env/HoverChase-v0:
  n_envs: 64
  n_timesteps: 6000000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  # Small initial action noise (std 0.135 of the 50 m offset range): precise tracking is the task.
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)"

uav_chase_env/FixedWingChase-v0:
  n_envs: 64
  n_timesteps: 4000000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  # Loitering pays off over longer horizons than hovering: gamma 0.99.
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)"
