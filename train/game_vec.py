"""SB3 ``VecEnv`` over one side of the batched game (``games.views.SideVectorEnv``).

The game's single-agent vector view already steps all its games as arrays with ``SAME_STEP``
autoreset, like the chase's native vector env, so the chase's adapter
(:class:`train.vec_adapter.ChaseVecEnv`) serves it unchanged: this subclass only builds it
around a given side instead of a registered env id. Training a side then costs one batched
game step per PPO step for all sub-envs, the fixed opponent acting on all games at once.
"""

from __future__ import annotations

from stable_baselines3.common.vec_env import VecEnv

from train.vec_adapter import ChaseVecEnv
from uav_chase_env.games.views import SideVectorEnv


class GameSideVecEnv(ChaseVecEnv):
    """SB3 ``VecEnv`` of a :class:`SideVectorEnv` (one sub-env per learner-driven agent).

    Args:
        venv: the side's vector env; its sub-env ``i`` is seeded ``seed + i`` at the next
            reset after ``seed(seed)`` (SB3's convention), game ``g`` of the chaser side with
            one chaser being sub-env ``g``.
    """

    def __init__(self, venv: SideVectorEnv) -> None:
        if venv.side == "chaser" and venv.batch.k != 1:
            # ChaseVecEnv.reset passes one seed per sub-env; the game takes one per game.
            raise ValueError(f"invalid num_chasers={venv.batch.k}: training the chaser side "
                             "needs one chaser per game")
        self.venvs = [venv]
        self.venv = venv
        self.slices = [slice(0, venv.num_envs)]
        self.groups = [{}]
        self.env_id = f"pursuit_evasion_v0/{venv.side}"
        self.render_mode = None
        self.info_keys = ()
        self.fixed_seeds = None
        self.step_seconds = 0.0
        self.step_calls = 0
        self._actions = None
        VecEnv.__init__(self, venv.num_envs, venv.single_observation_space, venv.single_action_space)
