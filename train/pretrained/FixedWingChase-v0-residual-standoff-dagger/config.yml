algo: ppo
env: uav_chase_env/FixedWingChase-v0
env_kwargs: {}
seed: 0
n_envs: 64
n_timesteps: 6000000
timesteps_done: 4999680
wall_seconds: 665.9
interrupted: false
resumes: 0
normalize: true
eval_episodes: 160
eval_freq: 500000
checkpoint_freq: 250000
eval_seeds:
- 10000
- 10159
hyperparams:
  batch_size: 1024
  clip_range: 0.2
  critic_warmup: 250000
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
  - delay: 1.0
  - dropout_burst_mean: 0.5
    dropout_prob: 0.1
  - dropout_burst_mean: 0.5
    dropout_prob: 0.1
  - lost_time: .inf
  - lost_time: .inf
  - lost_time: .inf
  - lost_time: .inf
  - lost_time: .inf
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
    log_std_init: -2.3
    net_arch:
    - 64
    - 64
  residual:
    base: standoff
    observe_base: true
    scale: 0.6
history:
- block: 0
  training_seeds:
  - 0
  - 63
  started: '2026-12-16T18:31:25'
versions:
  python: 3.11.7
  uav_chase_env: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
init_from: runs/fw_imit_sw1_ft/best
selected_at_timesteps: 4999680
selected_mean_reward: 37.65205001831055
command:
- 'python -m train.train --init-from runs/fw_imit_sw1_ft/best --timesteps 6000000
  --out runs/fw_imit_sw1_L --eval-freq 500000 --eval-episodes 160 --threads 1 --no-progress-bar
  --verbose 0 --params critic_warmup=250000 learning_rate=5.0e-5 ''env_mix=[{}, {delay:
  1.0}, {pos_noise_var: 20, vel_noise_var: 20}, {dropout_prob: 0.1, dropout_burst_mean:
  0.5}, {fov_gated: true}, {delay: 1.0, dropout_prob: 0.1, dropout_burst_mean: 0.5,
  fov_gated: true, pos_noise_var: 20, vel_noise_var: 20}, {lost_time: .inf}, {scenario:
  stop_and_go}, {delay: 1.0}, {dropout_prob: 0.1, dropout_burst_mean: 0.5}, {dropout_prob:
  0.1, dropout_burst_mean: 0.5}, {lost_time: .inf}, {lost_time: .inf}, {lost_time:
  .inf}, {lost_time: .inf}, {lost_time: .inf}]'''
export_command: python -m train.export runs/fw_imit_sw1_L train/pretrained/FixedWingChase-v0-residual-standoff-dagger
  --best
source_run: runs/fw_imit_sw1_L
wall_seconds_total_run: 796.5
timesteps_total_run: 6012928
