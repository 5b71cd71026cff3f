"""Gymnasium environments: the single env and the native batched vector env."""

from uav_chase_env.envs.chase_env import UAVChaseEnv
from uav_chase_env.envs.vector_env import UAVChaseVectorEnv

__all__ = ["UAVChaseEnv", "UAVChaseVectorEnv"]
