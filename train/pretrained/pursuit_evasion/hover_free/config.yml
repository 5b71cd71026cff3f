airframe: hover
prey_dynamics: free
timesteps_per_round: 3000000
seed: 0
n_envs: 64
eval_episodes: 100
env_kwargs: {}
chaser_init: train/pretrained/HoverChase-v0
rounds: 3
round: 3
num_chasers: 1
training:
  round_01/chaser:
    timesteps: 3006464
    wall_seconds: 266.5
  round_01/prey:
    timesteps: 3006464
    wall_seconds: 261.0
  round_02/chaser:
    timesteps: 3006464
    wall_seconds: 227.0
  round_02/prey:
    timesteps: 3006464
    wall_seconds: 237.1
  round_03/chaser:
    timesteps: 3006464
    wall_seconds: 270.3
  round_03/prey:
    timesteps: 3006464
    wall_seconds: 258.0
total_timesteps: 18038784
total_training_seconds: 1519.9
