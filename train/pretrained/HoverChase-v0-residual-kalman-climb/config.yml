algo: ppo
env: uav_chase_env/HoverChase-v0
env_kwargs: {}
seed: 0
n_envs: 64
n_timesteps: 5000000
timesteps_done: 2999808
wall_seconds: 350.9
interrupted: false
resumes: 0
normalize: true
eval_episodes: 112
eval_freq: 250000
checkpoint_freq: 250000
eval_seeds:
- 10000
- 10111
hyperparams:
  batch_size: 1024
  clip_range: 0.2
  ent_coef: 0.0
  env_mix:
  - {}
  - delay: 1.0
  - pos_noise_var: 20
    vel_noise_var: 20
  - dropout_burst_mean: 0.5
    dropout_prob: 0.1
  - fov_gated: true
  - delay: 1.0
    dropout_burst_mean: 0.5
    dropout_prob: 0.1
    fov_gated: true
    pos_noise_var: 20
    vel_noise_var: 20
  - lost_time: .inf
  - scenario: stop_and_go
  - scenario: stop_and_go
  - scenario: stop_and_go
  - scenario: stop_and_go
  - delay: 1.0
  - delay: 1.0
  - delay: 1.0
    dropout_burst_mean: 0.5
    dropout_prob: 0.1
    fov_gated: true
    pos_noise_var: 20
    vel_noise_var: 20
  gae_lambda: 0.95
  gamma: 0.98
  learning_rate: 0.0003
  max_grad_norm: 0.5
  n_envs: 64
  n_epochs: 10
  n_steps: 128
  n_timesteps: 5000000
  normalize: dict(norm_obs=True, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)
  residual:
    base: kalman_climb
    scale:
    - 0.4
    - 0.4
    - 0.0
history:
- block: 0
  training_seeds:
  - 0
  - 63
  started: '2026-12-17T03:28:50'
versions:
  python: 3.11.7
  uav_chase_env: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
selected_at_timesteps: 2999808
selected_mean_reward: 383.2087707519531
command:
- 'python -m train.train --algo ppo --env HoverChase-v0 --timesteps 5000000 --n-envs
  64 --out runs/hover_kc1 --eval-freq 250000 --eval-episodes 112 --threads 1 --no-progress-bar
  --verbose 0 --seed 0 --params ''residual={base: kalman_climb, scale: [0.4, 0.4,
  0.0]}'' ''env_mix=[{}, {delay: 1.0}, {pos_noise_var: 20, vel_noise_var: 20}, {dropout_burst_mean:
  0.5, dropout_prob: 0.1}, {fov_gated: true}, {delay: 1.0, dropout_burst_mean: 0.5,
  dropout_prob: 0.1, fov_gated: true, pos_noise_var: 20, vel_noise_var: 20}, {lost_time:
  .inf}, {scenario: stop_and_go}, {scenario: stop_and_go}, {scenario: stop_and_go},
  {scenario: stop_and_go}, {delay: 1.0}, {delay: 1.0}, {delay: 1.0, dropout_burst_mean:
  0.5, dropout_prob: 0.1, fov_gated: true, pos_noise_var: 20, vel_noise_var: 20}]'''
export_command: python -m train.export runs/hover_kc1 train/pretrained/HoverChase-v0-residual-kalman-climb
  --best
source_run: runs/hover_kc1
wall_seconds_total_run: 572.5
timesteps_total_run: 5005312
