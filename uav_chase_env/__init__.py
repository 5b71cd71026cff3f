"""uav_chase_env: UAV tracking of a ground vehicle under delayed, noisy sensing.

Importing the package registers (idempotently) the Gymnasium ids

* ``uav_chase_env/HoverChase-v0``: hover-capable rotary-wing chaser, eq. (2) of Ariyur &
  Fregene (ACC 2008);
* ``uav_chase_env/FixedWingChase-v0``: fixed-wing chaser with a minimum airspeed (a loitering
  coordinated-turn autopilot).

A process that never imports the package (a spawned worker, Ray) can name an env as
``"uav_chase_env:uav_chase_env/HoverChase-v0"``: Gymnasium imports the module before the id.
"""

from __future__ import annotations

import gymnasium as gym

from uav_chase_env.config import ChaseConfig, ConfigError
from uav_chase_env.envs import UAVChaseEnv, UAVChaseVectorEnv

__all__ = ["ChaseConfig", "ConfigError", "UAVChaseEnv", "UAVChaseVectorEnv", "ENV_IDS", "register_envs"]
__version__ = "0.1.0"

#: Steps in the paper's 40 s chase at the default dt = 0.1 s.
MAX_EPISODE_STEPS = 400

ENV_IDS = {
    "uav_chase_env/HoverChase-v0": "hover",
    "uav_chase_env/FixedWingChase-v0": "fixed_wing",
}


def register_envs() -> None:
    """Register both ids with Gymnasium; safe to call repeatedly."""
    for env_id, airframe in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="uav_chase_env.envs.chase_env:UAVChaseEnv",
            vector_entry_point="uav_chase_env.envs.vector_env:UAVChaseVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"airframe": airframe},
        )


register_envs()
