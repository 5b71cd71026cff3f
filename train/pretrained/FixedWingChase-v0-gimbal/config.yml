algo: ppo
env: uav_chase_env/FixedWingChase-v0
env_kwargs:
  camera: gimbal
seed: 0
n_envs: 64
n_timesteps: 3000000
timesteps_done: 2999808
wall_seconds: 209.0
interrupted: false
resumes: 0
normalize: true
eval_episodes: 20
eval_freq: 500000
checkpoint_freq: 250000
eval_seeds:
- 10000
- 10019
hyperparams:
  batch_size: 1024
  clip_range: 0.2
  ent_coef: 0.0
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
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)
history:
- block: 0
  training_seeds:
  - 0
  - 63
  started: '2026-12-16T05:08:01'
versions:
  python: 3.11.7
  uav_chase_env: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
selected_at_timesteps: 2999808
selected_mean_reward: 383.1226806640625
command:
- python -m train.train --algo ppo --env FixedWingChase-v0 --timesteps 3000000 --n-envs
  64 --out runs/fw_gimbal --env-kwargs camera=gimbal --eval-freq 500000 --eval-episodes
  20 --threads 1 --no-progress-bar
export_command: python -m train.export runs/fw_gimbal train/pretrained/FixedWingChase-v0-gimbal
  --best
source_run: runs/fw_gimbal
wall_seconds_total_run: 209.6
timesteps_total_run: 3006464
