# A2C hyperparameters per env (rl-baselines3-zoo's format; docs/interop.md). Defaults that train,
# not a tuned recipe: PPO's network and normalisation with A2C's short synchronous rollouts.
uav_chase_env/HoverChase-v0: &a2c
  n_envs: 16
  n_timesteps: 2000000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 16
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_7.0e-4
  ent_coef: 0.0
  max_grad_norm: 0.5
  use_rms_prop: false
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)"

uav_chase_env/FixedWingChase-v0: *a2c
