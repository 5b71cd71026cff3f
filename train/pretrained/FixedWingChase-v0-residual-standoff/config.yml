algo: ppo
env: uav_chase_env/FixedWingChase-v0
env_kwargs:
  reward_weights:
    fov_cost: 0.0
    altitude: 0.0
    smoothness: 0.0
seed: 0
n_envs: 64
n_timesteps: 6000000
timesteps_done: 6000000
wall_seconds: 1357.1
interrupted: false
resumes: 0
normalize: true
eval_episodes: 160
eval_freq: 1000000
checkpoint_freq: 250000
eval_seeds:
- 10000
- 10159
hyperparams:
  batch_size: 1024
  clip_range: 0.2
  critic_warmup: 1000000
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
  learning_rate: 5.0e-05
  max_grad_norm: 0.5
  n_envs: 64
  n_epochs: 10
  n_steps: 256
  n_timesteps: 6000000
  normalize: dict(norm_obs=True, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -1.5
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
  started: '2026-12-16T08:34:15'
versions:
  python: 3.11.7
  uav_chase_env: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
selected_at_timesteps: 6000000
selected_mean_reward: 115.3125
command:
- 'python -m train.train --algo ppo --env FixedWingChase-v0 --timesteps 6000000 --n-envs
  64 --out runs/fw_wu3 --eval-freq 1000000 --eval-episodes 160 --threads 1 --no-progress-bar
  --verbose 0 --env-kwargs ''reward_weights={fov_cost: 0.0, altitude: 0.0, smoothness:
  0.0}'' --params ''residual={base: standoff, scale: 0.15}'' critic_warmup=1000000
  learning_rate=5.0e-5 n_steps=256 ''policy_kwargs={net_arch: [64, 64], activation_fn:
  tanh, log_std_init: -1.5}'' ''env_mix=[{}, {delay: 1.0}, {pos_noise_var: 20, vel_noise_var:
  20}, {dropout_prob: 0.1, dropout_burst_mean: 0.5}, {fov_gated: true}, {delay: 1.0,
  pos_noise_var: 20, vel_noise_var: 20, dropout_prob: 0.1, dropout_burst_mean: 0.5,
  fov_gated: true}, {lost_time: .inf}, {scenario: stop_and_go}]'''
- python -m train.train --resume runs/fw_wu3 --timesteps 10000000 --threads 1 --no-progress-bar
  --verbose 0
export_command: python -m train.export runs/fw_wu3 train/pretrained/FixedWingChase-v0-residual-standoff
  --best
source_run: runs/fw_wu3
wall_seconds_total_run: 1797.3
timesteps_total_run: 10010624
