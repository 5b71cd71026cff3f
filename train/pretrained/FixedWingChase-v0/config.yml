algo: ppo
env: uav_chase_env/FixedWingChase-v0
env_kwargs: {}
seed: 0
n_envs: 64
n_timesteps: 4000000
timesteps_done: 3499776
wall_seconds: 379.0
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
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.0003
  max_grad_norm: 0.5
  n_envs: 64
  n_epochs: 10
  n_steps: 128
  n_timesteps: 4000000
  normalize:
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -1.0
    net_arch:
    - 64
    - 64
history:
- block: 0
  training_seeds:
  - 0
  - 63
  started: '2026-12-14T17:53:02'
versions:
  python: 3.11.7
  uav_chase_env: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
selected_at_timesteps: 3499776
selected_mean_reward: 36.45257568359375
command:
- 'python -m train.train --algo ppo --env FixedWingChase-v0 --timesteps 4000000 --n-envs
  64 --out runs/fw_mix1 --eval-freq 250000 --eval-episodes 40 --no-progress-bar --verbose
  1 --params n_steps=128 gamma=0.99 ''policy_kwargs={net_arch: [64, 64], activation_fn:
  tanh, log_std_init: -1.0}'' ''env_mix=[{}, {delay: 1.0}, {pos_noise_var: 20, vel_noise_var:
  20}, {dropout_prob: 0.1, dropout_burst_mean: 0.5}, {fov_gated: true}]'''
export_command: python -m train.export runs/fw_mix1 train/pretrained/FixedWingChase-v0
  --best
source_run: runs/fw_mix1
wall_seconds_total_run: 426.0
timesteps_total_run: 4005888
