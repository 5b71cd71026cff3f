algo: ppo
env: uav_chase_env/FixedWingChase-v0
env_kwargs: {}
seed: 0
n_envs: 64
n_timesteps: 3000000
timesteps_done: 999936
wall_seconds: 300.8
interrupted: false
resumes: 0
normalize: true
eval_episodes: 40
eval_freq: 500000
checkpoint_freq: 250000
eval_seeds:
- 10000
- 10039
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
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.0003
  max_grad_norm: 0.5
  n_envs: 64
  n_epochs: 10
  n_steps: 128
  n_timesteps: 3000000
  normalize: dict(norm_obs=True, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -1.0
    net_arch:
    - 64
    - 64
  residual:
    base: standoff
    scale: 0.15
history:
- block: 0
  training_seeds:
  - 0
  - 63
  started: '2026-12-16T04:11:52'
versions:
  python: 3.11.7
  uav_chase_env: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
selected_at_timesteps: 999936
selected_mean_reward: 40.947052001953125
command:
- 'python -m train.train --algo ppo --env FixedWingChase-v0 --timesteps 3000000 --n-envs
  64 --out runs/fw_res2 --eval-freq 500000 --eval-episodes 40 --threads 1 --no-progress-bar
  --verbose 0 --params ''residual={base: standoff, scale: 0.15}'' ''policy_kwargs={net_arch:
  [64, 64], activation_fn: tanh, log_std_init: -1.0}'' ''env_mix=[{}, {delay: 1.0},
  {pos_noise_var: 20, vel_noise_var: 20}, {dropout_prob: 0.1, dropout_burst_mean:
  0.5}, {fov_gated: true}, {delay: 1.0, pos_noise_var: 20, vel_noise_var: 20, dropout_prob:
  0.1, dropout_burst_mean: 0.5, fov_gated: true}, {lost_time: .inf}, {scenario: stop_and_go}]'''
export_command: python -m train.export runs/fw_res2 train/pretrained/FixedWingChase-v0-residual-standoff
  --best
source_run: runs/fw_res2
wall_seconds_total_run: 674.6
timesteps_total_run: 3006464
