"""``pursuit_evasion_v0``: UAV chasers against a ground prey that learns to escape.

PettingZoo's factories: ``parallel_env(...)`` is the ``ParallelEnv``
(:class:`~uav_chase_env.games.parallel.PursuitEvasionParallelEnv`), ``raw_env(...)`` its
unwrapped AEC form (PettingZoo's ``parallel_to_aec_wrapper``) and ``env(...)`` that AEC env
wrapped (``OrderEnforcingWrapper``, as ``parallel_to_aec`` does); see ``docs/game.md``.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from uav_chase_env.games.batch import GameBatch
from uav_chase_env.games.parallel import PREY_DYNAMICS, PursuitEvasionParallelEnv, game_config
from uav_chase_env.games.views import SideEnv, SideVectorEnv

__all__ = ["PREY_DYNAMICS", "as_chaser_env", "as_prey_env", "batch", "env", "game_config", "parallel_env",
           "raw_env"]


def parallel_env(airframe: str = "hover", prey_dynamics: str = "free", num_chasers: int = 1,
                 render_mode: str | None = None, *, max_cycles: int | None = None,
                 **kwargs: Any) -> PursuitEvasionParallelEnv:
    """The game as a PettingZoo ``ParallelEnv`` (arguments: ``PursuitEvasionParallelEnv``).

    ``max_cycles``: ``None`` (the default: an episode ends at the horizon ``episode_seconds``
    or when the prey escapes) or an integer >= 1: every agent is also truncated after that many
    steps (PettingZoo's convention). Anything else raises ``ValueError`` naming it.
    """
    return PursuitEvasionParallelEnv(airframe=airframe, prey_dynamics=prey_dynamics,
                                     num_chasers=num_chasers, render_mode=render_mode,
                                     max_cycles=max_cycles, **kwargs)


class _TurnCheckedAEC(parallel_to_aec_wrapper):
    """PettingZoo's ``parallel_to_aec_wrapper`` that checks each agent's action at its own turn.

    The wrapper stores the actions until the last agent acts: an invalid one would otherwise
    raise only then, naming another agent's turn, and stay stored, so that every later step of
    that turn raised again until a reset.
    """

    def step(self, action):
        agent = self.agent_selection
        if not (self.terminations.get(agent) or self.truncations.get(agent)):
            self.env.check_agent_action(agent, action)  # before anything is stored
        super().step(action)


def raw_env(*, max_cycles: int | None = None, **kwargs: Any) -> parallel_to_aec_wrapper:
    """The game as an unwrapped PettingZoo ``AECEnv``: :func:`parallel_env` through PettingZoo's
    ``parallel_to_aec_wrapper`` (agents act in turn: the chasers, then the prey; the step
    happens when the last one has acted; an invalid action raises ``ValueError`` at its own
    turn and changes nothing). Arguments (``max_cycles`` too) as for :func:`parallel_env`."""
    return _TurnCheckedAEC(parallel_env(max_cycles=max_cycles, **kwargs))


def env(*, max_cycles: int | None = None, **kwargs: Any) -> OrderEnforcingWrapper:
    """The game as a PettingZoo ``AECEnv``: :func:`raw_env` in PettingZoo's
    ``OrderEnforcingWrapper`` (what ``parallel_to_aec`` returns). Arguments (``max_cycles``
    too) as for :func:`parallel_env`."""
    return OrderEnforcingWrapper(raw_env(max_cycles=max_cycles, **kwargs))


def batch(num_games: int, airframe: str = "hover", prey_dynamics: str = "free", num_chasers: int = 1,
          prey_sensing_delay: float = 0.5, prey_sensing_noise_var: float = 5.0, max_cycles: int | None = None,
          **fields: Any) -> GameBatch:
    """The vector form of the game: ``num_games`` games stepped together as arrays
    (:class:`~uav_chase_env.games.batch.GameBatch`; compiled where Numba imports, as the chase
    is: ``backend=`` chooses). Arguments (``max_cycles`` too) as for :func:`parallel_env`."""
    cfg = game_config(airframe, prey_dynamics, fields)
    return GameBatch(cfg, num_games, num_chasers, prey_sensing_delay, prey_sensing_noise_var, max_cycles)


def as_chaser_env(prey_policy: Any, num_games: int | None = None, **kwargs: Any):
    """The chasers' side with the prey fixed to ``prey_policy`` (``games.policies``): a
    ``gym.Env`` of one chaser, or with ``num_games`` a ``VectorEnv`` of ``num_games * num_chasers``
    sub-envs (every chaser driven by the learner). ``kwargs`` as for :func:`parallel_env`."""
    if num_games is None:
        return SideEnv("chaser", prey_policy, **kwargs)
    return SideVectorEnv("chaser", prey_policy, num_games, **kwargs)


def as_prey_env(chaser_policies: Any, num_games: int | None = None, **kwargs: Any):
    """The prey's side with the chasers fixed to ``chaser_policies`` (one per chaser; a single
    policy for one chaser): a ``gym.Env``, or with ``num_games`` a ``VectorEnv`` of
    ``num_games`` sub-envs. ``kwargs`` as for :func:`parallel_env`."""
    if num_games is None:
        return SideEnv("prey", chaser_policies, **kwargs)
    return SideVectorEnv("prey", chaser_policies, num_games, **kwargs)
