algo: ppo
env: uav_chase_env/FixedWingChase-v0
env_kwargs:
  camera: gimbal
  occlusion: true
seed: 0
n_envs: 64
n_timesteps: 6000000
timesteps_done: 3506432
wall_seconds: 404.5
interrupted: false
resumes: 1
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
  env_mix:
  - {}
  - lost_time: .inf
  gae_lambda: 0.95
  gamma: 0.995
  learning_rate: 0.0003
  max_grad_norm: 0.5
  n_envs: 64
  n_epochs: 10
  n_steps: 128
  n_timesteps: 3000000
  normalize: dict(norm_obs=True, norm_reward=True)
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)
  residual:
    base: standoff
    scale: 0.25
history:
- block: 0
  training_seeds:
  - 0
  - 63
  started: '2026-12-16T05:50:01'
- block: 1
  training_seeds:
  - 64
  - 127
  started: '2026-12-16T05:56:53'
versions:
  python: 3.11.7
  uav_chase_env: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
selected_at_timesteps: 3506432
selected_mean_reward: 133.26023864746094
command:
- 'python -m train.train --algo ppo --env FixedWingChase-v0 --timesteps 3000000 --n-envs
  64 --out runs/fw_gocc_res2 --env-kwargs camera=gimbal occlusion=true --eval-freq
  500000 --eval-episodes 20 --threads 1 --no-progress-bar --verbose 0 --params ''residual={base:
  standoff, scale: 0.25}'' gamma=0.995 ''env_mix=[{}, {lost_time: .inf}]'''
- python -m train.train --resume runs/fw_gocc_res2 --timesteps 6000000 --threads 1
  --no-progress-bar --verbose 0
export_command: python -m train.export runs/fw_gocc_res2 train/pretrained/FixedWingChase-v0-gimbal-occlusion-residual-standoff
  --best
source_run: runs/fw_gocc_res2
wall_seconds_total_run: 649.9
timesteps_total_run: 6004736
