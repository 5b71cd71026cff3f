airframe: fixed_wing
prey_dynamics: free
timesteps_per_round: 3000000
seed: 0
n_envs: 64
eval_episodes: 100
env_kwargs: {}
chaser_init: train/pretrained/FixedWingChase-v0
rounds: 3
round: 3
num_chasers: 1
training:
  round_01/chaser:
    timesteps: 3006464
    wall_seconds: 219.7
  round_01/prey:
    timesteps: 3006464
    wall_seconds: 257.4
  round_02/chaser:
    timesteps: 3006464
    wall_seconds: 206.8
  round_02/prey:
    timesteps: 3006464
    wall_seconds: 240.4
  round_03/chaser:
    timesteps: 3006464
    wall_seconds: 189.5
  round_03/prey:
    timesteps: 3006464
    wall_seconds: 168.2
total_timesteps: 18038784
total_training_seconds: 1282.0
