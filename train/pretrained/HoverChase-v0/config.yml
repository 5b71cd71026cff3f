algo: ppo
env: uav_chase_env/HoverChase-v0
env_kwargs:
  reward_weights:
    fov_cost: 1.0
seed: 0
n_envs: 64
n_timesteps: 1500000
timesteps_done: 1249920
wall_seconds: 117.1
interrupted: false
resumes: 0
normalize: true
eval_episodes: 40
eval_freq: 250000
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
  gamma: 0.98
  learning_rate: lin_1e-4
  max_grad_norm: 0.5
  n_envs: 64
  n_epochs: 10
  n_steps: 128
  n_timesteps: 1500000
  normalize:
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -2.0
    net_arch:
    - 64
    - 64
history:
- block: 0
  training_seeds:
  - 0
  - 63
  started: '2026-12-16T04:34:40'
versions:
  python: 3.11.7
  uav_chase_env: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
init_from: train/pretrained/HoverChase-v0
selected_at_timesteps: 1249920
selected_mean_reward: 369.7185974121094
command:
- 'python -m train.train --init-from train/pretrained/HoverChase-v0 --timesteps 1500000
  --out runs/hover_ft1 --eval-freq 250000 --eval-episodes 40 --threads 1 --no-progress-bar
  --verbose 0 --params learning_rate=lin_1e-4 ''env_mix=[{}, {delay: 1.0}, {pos_noise_var:
  20, vel_noise_var: 20}, {dropout_prob: 0.1, dropout_burst_mean: 0.5}, {fov_gated:
  true}, {delay: 1.0, pos_noise_var: 20, vel_noise_var: 20, dropout_prob: 0.1, dropout_burst_mean:
  0.5, fov_gated: true}, {lost_time: .inf}, {scenario: stop_and_go}]'''
export_command: python -m train.export runs/hover_ft1 train/pretrained/HoverChase-v0
  --best
source_run: runs/hover_ft1
wall_seconds_total_run: 132.9
timesteps_total_run: 1507328
