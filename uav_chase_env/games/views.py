"""Single-agent views of the game: one side learns, the other is a fixed policy.

:class:`SideVectorEnv` is a Gymnasium ``VectorEnv`` over a :class:`GameBatch` of G games:
the chaser side has ``G k`` sub-envs (sub-env ``g k + j`` is chaser ``j`` of game ``g``: one
policy drives every chaser, parameter sharing), the prey side ``G``. The fixed side acts from
its own observations through :class:`~uav_chase_env.games.policies.BatchPolicy`. Autoreset is
``SAME_STEP``: a game that ended is reset within the step; the returned observation is the new
episode's, the last one is in ``infos["final_obs"]`` (mask ``infos["_final_obs"]``). Games
``g`` are seeded ``seed + g`` like the vector env's sub-envs. :class:`SideEnv` is the
``gym.Env`` of one game (one chaser for the chaser side).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from uav_chase_env.envs.arguments import check_seed
from uav_chase_env.games.batch import GameBatch
from uav_chase_env.games.parallel import game_config
from uav_chase_env.games.policies import BatchPolicy

SIDES = ("chaser", "prey")


def _policies(side: str, other: Any, k: int) -> list[BatchPolicy]:
    """The fixed side's policies: one for the prey, one per chaser for the chasers."""
    if side == "chaser":
        return [BatchPolicy(other)]
    others = list(other) if isinstance(other, (list, tuple)) else [other]
    if len(others) != k:
        raise ValueError(f"invalid chaser_policies: {len(others)} given for num_chasers={k} (one per "
                         "chaser: a controller keeps per-chaser state)")
    return [BatchPolicy(p) for p in others]


class SideVectorEnv(gym.vector.VectorEnv):
    """One side of ``num_games`` games as a Gymnasium vector env (see the module).

    Args:
        side: ``"chaser"`` (learns; ``other`` is the prey's policy) or ``"prey"`` (learns;
            ``other`` is a list of the chasers' policies, one per chaser).
        other: the fixed side (``games.policies``).
        num_games: G >= 1.
        airframe, prey_dynamics, num_chasers, prey_sensing_delay, prey_sensing_noise_var,
            max_cycles, **fields: as for ``pursuit_evasion_v0.parallel_env``.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, side: str, other: Any, num_games: int = 1, airframe: str = "hover",
                 prey_dynamics: str = "free", num_chasers: int = 1, prey_sensing_delay: float = 0.5,
                 prey_sensing_noise_var: float = 5.0, max_cycles: int | None = None,
                 **fields: Any) -> None:
        if side not in SIDES:
            raise ValueError(f"invalid side={side!r}: must be one of {SIDES}")
        cfg = game_config(airframe, prey_dynamics, fields)
        self.config = cfg
        self.side = side
        self.batch = b = GameBatch(cfg, num_games, num_chasers, prey_sensing_delay, prey_sensing_noise_var,
                                   max_cycles)
        self.others = _policies(side, other, b.k)
        if side == "chaser":
            self.num_envs = b.G * b.k
            self.single_observation_space = spaces.Box(b.chaser_low, b.chaser_high, dtype=np.float32)
            self.single_action_space = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        else:
            self.num_envs = b.G
            self.single_observation_space = spaces.Box(b.prey_view.low.astype(np.float32),
                                                       b.prey_view.high.astype(np.float32), dtype=np.float32)
            self.single_action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._start = np.ones(b.G, dtype=bool)  # games whose next fixed-side action starts an episode
        self._ready = False
        self.autoreset = True  # SideEnv turns it off (a gym.Env ends, the caller resets)

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        """Reset every game: game ``g`` seeded ``seed + g``, or ``seed[g]`` (one per game)."""
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"invalid options={options!r}: must be a dict or None")
        self.batch.reset(np.arange(self.batch.G), seed)
        self._start[:] = True
        self._ready = True
        return self._obs(), {"in_view": self.batch.in_view.copy()}

    def step(self, actions: Any):
        if not self._ready:
            raise RuntimeError("call reset() before step()")
        b = self.batch
        # The learner's actions first: the fixed side's policies may keep state (a controller's
        # estimator), so they act only once the step is known to go ahead.
        if self.side == "chaser":
            ca = b.check_chaser_actions(actions)
            pa = b.check_prey_actions(self.others[0].act(b, b.prey_obs(), self._start))
        else:
            pa = b.check_prey_actions(actions)
            co = b.chaser_obs()
            ca = np.stack([pol.act(b, co[:, j], self._start) for j, pol in enumerate(self.others)], 1)
            ca = b.check_chaser_actions(ca.reshape(-1, 3))
        self._start[:] = False
        rew, prey_rew, term, trunc = b.step(ca, pa)
        in_view = b.in_view.copy()
        done = term | trunc
        infos: dict[str, Any] = {"in_view": in_view}
        if done.any() and not self.autoreset:
            self._ready = False
        elif done.any():
            final = self._obs()
            games = np.flatnonzero(done)
            b.reset(games)
            self._start[games] = True
            mask = self._per_env(done)
            infos["final_obs"] = np.where(mask[:, None], final, 0.0).astype(np.float32)
            infos["_final_obs"] = mask
        reward = rew.reshape(-1) if self.side == "chaser" else prey_rew
        return (self._obs(), reward.astype(np.float64), self._per_env(term), self._per_env(trunc), infos)

    def _per_env(self, flags: np.ndarray) -> np.ndarray:
        """Game flags ``(G,)`` per sub-env of this side."""
        return np.repeat(flags, self.batch.k) if self.side == "chaser" else flags.copy()

    def _obs(self) -> np.ndarray:
        b = self.batch
        return b.chaser_obs().reshape(self.num_envs, -1) if self.side == "chaser" else b.prey_obs()


class SideEnv(gym.Env):
    """One game's side as a ``gym.Env`` (a :class:`SideVectorEnv` of one game; the chaser side
    needs ``num_chasers=1``)."""

    metadata = {"render_modes": []}

    def __init__(self, side: str, other: Any, **kwargs: Any) -> None:
        if side == "chaser" and kwargs.get("num_chasers", 1) != 1:
            raise ValueError("invalid num_chasers: the chaser-side gym.Env drives one chaser; for "
                             "several use the vector form (num_games=...), one sub-env per chaser")
        self.venv = SideVectorEnv(side, other, num_games=1, **kwargs)
        self.venv.autoreset = False
        self.config = self.venv.config
        self.observation_space = self.venv.single_observation_space
        self.action_space = self.venv.single_action_space

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        seed = check_seed(seed)  # gym.Env takes no NumPy integer, the game does
        obs, infos = self.venv.reset(seed=seed, options=options)  # checks all before any change
        super().reset(seed=seed)
        return obs[0], {"in_view": bool(infos["in_view"][0])}

    def step(self, action: Any):
        a = np.asarray(action)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action has shape {a.shape}, expected {self.action_space.shape}")
        obs, rew, term, trunc, infos = self.venv.step(a[None])
        info = {"in_view": bool(infos["in_view"][0])}
        return obs[0], float(rew[0]), bool(term[0]), bool(trunc[0]), info
