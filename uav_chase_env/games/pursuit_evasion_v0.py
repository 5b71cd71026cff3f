"""``pursuit_evasion_v0``: UAV chasers against a ground prey that learns to escape.

``parallel_env(...)`` is the PettingZoo ``ParallelEnv``
(:class:`~uav_chase_env.games.parallel.PursuitEvasionParallelEnv`), ``env(...)`` its AEC form
through PettingZoo's converter; see ``docs/game.md``.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from uav_chase_env.games.parallel import PREY_DYNAMICS, PursuitEvasionParallelEnv

__all__ = ["PREY_DYNAMICS", "env", "parallel_env", "raw_env"]


def parallel_env(airframe: str = "hover", prey_dynamics: str = "free", num_chasers: int = 1,
                 render_mode: str | None = None, **kwargs: Any) -> PursuitEvasionParallelEnv:
    """The game as a PettingZoo ``ParallelEnv`` (arguments: ``PursuitEvasionParallelEnv``)."""
    return PursuitEvasionParallelEnv(airframe=airframe, prey_dynamics=prey_dynamics,
                                     num_chasers=num_chasers, render_mode=render_mode, **kwargs)


raw_env = parallel_env


def env(**kwargs: Any):
    """The game as a PettingZoo ``AECEnv`` (agents act in turn: the chasers, then the prey;
    the step happens when the last one has acted)."""
    return parallel_to_aec(parallel_env(**kwargs))
