# RecurrentPPO (sb3-contrib; the zoo's `--algo ppo_lstm`) hyperparameters per env
# (rl-baselines3-zoo's format; docs/interop.md). Defaults that train: PPO's recipe with an LSTM
# in front of the actor; the measurement history is still in the observation.
uav_chase_env/HoverChase-v0: &recurrent_ppo
  n_envs: 32
  n_timesteps: 4000000
  policy: MlpLstmPolicy
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 128
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64], lstm_hidden_size=64, activation_fn=nn.Tanh, log_std_init=-2.0)"

uav_chase_env/FixedWingChase-v0: *recurrent_ppo
