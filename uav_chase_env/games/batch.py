"""The pursuit-evasion game in batch form: G games of k chasers on one batched model state.

A game is ``k`` sub-envs of one ``core.sim.ChaseState`` (sub-env ``g k + j`` is chaser ``j`` of
game ``g``) whose scenario is ``controlled`` (``core.prey``): every sub-env of a game
integrates the prey itself, from the same start (the origin, heading +x: the scenario's start
does not depend on the episode key) and the same action, so the k copies of the prey stay
bit-identical (one source of arithmetic, the same inputs; ``tests/test_game.py`` checks it)
and no driver needs to know about games. Each chaser keeps its own episode key, hence its own
start offset, sensing noise and dropouts. Both drivers (NumPy and compiled) run it: the model
reads the prey's action from ``ChaseState.prey_action``.

Game rules on top of the chase: the prey is in view when any chaser sees it; the game is
terminated when no chaser has seen it for ``lost_time`` (the smallest of the chasers'
out-of-view counters reaches ``n_lost``), truncated at the horizon. The chasers' rewards are
the chase's; the prey's is ``-1`` per step in view, else 0.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import rng, sim
from uav_chase_env.core.camera import ACTION_SIZES
from uav_chase_env.core.sim import check_action
from uav_chase_env.envs.arguments import seed_list
from uav_chase_env.games.prey_view import PreyView, check_sensing

#: Most chasers one game may have. The cost of a game grows faster than its chaser count (each
#: chaser observes all its teammates, the prey all the chasers), and a typo such as
#: ``num_chasers=10**9`` would otherwise ask for gigabytes before anything is checked.
MAX_CHASERS = 32


def check_prey_action(action: Any, n: int, batched: bool) -> np.ndarray:
    """A prey action (``(2,)``, or ``(n, 2)`` if ``batched``) validated and clipped to [-1, 1],
    as ``(n, 2)`` float64 (``core.sim.check_action`` with two entries).

    Raises:
        ValueError: a wrong shape, NaN / inf or a non-numeric dtype.
    """
    return check_action(action, n, batched, dim=2)


def check_count(name: str, value: Any, cap: int | None = None) -> int:
    """``value`` as an ``int`` after checking it is an integer in ``[1, cap]``.

    Raises:
        ValueError: a bool, a non-integer, or a value out of range, naming ``name``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"invalid {name}={value!r}: must be an integer >= 1")
    if cap is not None and value > cap:
        raise ValueError(f"invalid {name}={value!r}: at most {cap}")
    return int(value)


def check_game_config(cfg: ChaseConfig) -> None:
    """Refuse a chase configuration a game cannot run.

    Raises:
        ValueError: a scenario other than ``"controlled"`` (the prey is an agent), or a camera
            whose action is not the game's 3 entries (the gimbal's 5 would be read past the
            end of the chasers' actions).
    """
    if cfg.scenario != "controlled":
        raise ValueError(f"invalid scenario={cfg.scenario!r}: a game's prey is an agent "
                         "(scenario 'controlled')")
    if ACTION_SIZES[cfg.camera] != 3:
        raise ValueError(f"invalid camera={cfg.camera!r}: a game's chasers act with 3 entries; "
                         "use camera 'nadir' or 'body'")


_TERM = "reward_terms/"  # prefix of the reward terms in the kept info


class GameBatch:
    """``num_games`` games of ``num_chasers`` chasers and one controlled prey each.

    Args:
        cfg: the chase configuration; its scenario must be ``"controlled"``.
        num_games: games stepped together (G >= 1).
        num_chasers: chasers per game (1 <= k <= :data:`MAX_CHASERS`).
        prey_sensing_delay: how old the prey's view of the chasers is [s] (rounded to steps; at
            most ``EPISODE_STEPS_CAP`` steps, as ``delay``).
        prey_sensing_noise_var: variance of the noise on each coordinate of that view [m^2].
        max_cycles: ``None`` (the horizon alone ends an episode) or a step count that truncates
            every game after that many steps (PettingZoo's ``max_cycles``; past the horizon it
            changes nothing).

    Raises:
        ValueError: a bad count, a config a game cannot run (:func:`check_game_config`) or a
            bad sensing value, before anything is allocated.
    """

    def __init__(self, cfg: ChaseConfig, num_games: int, num_chasers: int,
                 prey_sensing_delay: float = 0.5, prey_sensing_noise_var: float = 5.0,
                 max_cycles: int | None = None) -> None:
        self.G = check_count("num_games", num_games)
        self.k = check_count("num_chasers", num_chasers, MAX_CHASERS)
        self.max_cycles = None if max_cycles is None else check_count("max_cycles", max_cycles)
        check_game_config(cfg)
        check_sensing(prey_sensing_delay, prey_sensing_noise_var, cfg.dt)
        self.cfg = cfg
        self.model = sim.Model(cfg)
        self.state = sim.ChaseState(self.model, self.G * self.k)
        self.prey_view = PreyView(cfg, self.G, self.k, prey_sensing_delay, prey_sensing_noise_var)
        self.chaser_dim = self.model.obs_dim + 6 * (self.k - 1)  # + teammates (x, y, z, vx, vy, vz)
        lo, hi = self.model.obs_low, self.model.obs_high
        pb, vb = cfg.obs_pos_bound, cfg.obs_vel_bound
        mate_hi = np.tile(np.array([pb, pb, pb, vb, vb, vb], dtype=np.float32), self.k - 1)
        self.chaser_low = np.concatenate([lo, -mate_hi]).astype(np.float32)
        self.chaser_high = np.concatenate([hi, mate_hi]).astype(np.float32)
        self._base_keys: np.ndarray | None = None  # (G k,) chasers' seedings
        self._episode = np.zeros(self.G, dtype=np.uint64)
        self.in_view = np.zeros(self.G, dtype=bool)
        self.ended = np.ones(self.G, dtype=bool)  # games to reset before the next step
        self.last_info: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ seeding and reset
    def seed(self, seeds: list[int | None]) -> None:
        """Re-seed the games: game ``g`` from ``seeds[g]``. Its chaser 0 draws the base key the
        single env seeded alike draws (the same chase), the other chasers and the prey's
        sensing draw the next keys of the same generator."""
        gens = [seeding.np_random(s)[0] for s in seeds]
        keys = [[rng.base_key_from_generator(g) for _ in range(self.k + 1)] for g in gens]
        self._base_keys = np.array([row[: self.k] for row in keys], dtype=np.uint64).reshape(-1)
        self.prey_view.seed(np.array([row[self.k] for row in keys], dtype=np.uint64))
        self._episode[:] = 0

    def reset(self, games: Any, seed: int | list[int | None] | np.ndarray | None = None) -> None:
        """Start new episodes of ``games`` (indices); ``seed`` re-seeds every game first
        (game ``g`` from ``seed + g``, the vector env's convention, or from ``seed[g]``: a list,
        tuple or 1-D array of one seed per game).

        Raises:
            ValueError: ``games`` is not a 1-D array of distinct game indices, or a bad seed
                (``envs.arguments.seed_list``): both before any state changes.
        """
        games = self._check_games(games)
        seeds = seed_list(seed, self.G, "game")
        if seeds is not None or self._base_keys is None:
            self.seed(seeds if seeds is not None else [None] * self.G)
        else:
            self._episode[games] += np.uint64(1)
        sub = (games[:, None] * self.k + np.arange(self.k)).reshape(-1)
        keys = rng.episode_keys(self._base_keys[sub], np.repeat(self._episode[games], self.k))
        sim.reset(self.state, self.model, sub, keys, None)
        self.state.prey_action[sub] = 0.0
        self._update(sim.reset_info(self.state, self.model, sub), sub)
        self.prey_view.reset(games, self._episode[games], self.chaser_states())
        self.ended[games] = False

    def _check_games(self, games: Any) -> np.ndarray:
        """``games`` as an ``int64`` array after checking it holds distinct indices in [0, G)
        (a negative index would wrap to another game, a float be truncated to one)."""
        a = np.asarray(games)
        if a.size == 0:
            return np.zeros(0, dtype=np.int64)
        if a.ndim != 1 or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"invalid games={games!r}: must be a 1-D array of integer game indices")
        if a.min() < 0 or a.max() >= self.G or np.unique(a).size != a.size:
            raise ValueError(f"invalid games={games!r}: must be distinct game indices in [0, {self.G})")
        return a.astype(np.int64)

    # ------------------------------------------------------------------ step
    def check_chaser_actions(self, actions: Any) -> np.ndarray:
        """Validated, clipped ``(G k, 3)`` chaser actions.

        Raises:
            ValueError: a wrong shape, NaN / inf or a non-numeric dtype, naming the side.
        """
        try:
            return check_action(actions, self.G * self.k, True)
        except ValueError as e:
            raise ValueError(f"invalid chaser action: {e}") from None

    def check_prey_actions(self, actions: Any) -> np.ndarray:
        """Validated, clipped ``(G, 2)`` prey actions.

        Raises:
            ValueError: a wrong shape, NaN / inf or a non-numeric dtype, naming the side.
        """
        try:
            return check_prey_action(actions, self.G, True)
        except ValueError as e:
            raise ValueError(f"invalid prey action: {e}") from None

    def check_actions(self, chaser_actions: Any, prey_actions: Any) -> tuple[np.ndarray, np.ndarray]:
        """Validated, clipped ``(G k, 3)`` chaser and ``(G, 2)`` prey actions (before any state
        changes; :meth:`check_chaser_actions`, :meth:`check_prey_actions`)."""
        return self.check_chaser_actions(chaser_actions), self.check_prey_actions(prey_actions)

    def step(self, chaser_actions: np.ndarray, prey_actions: np.ndarray):
        """Step every game with validated actions (:meth:`check_actions`).

        Returns:
            chaser rewards ``(G, k)``, prey rewards ``(G,)``, terminated ``(G,)``, truncated
            ``(G,)`` (game flags: every agent of a game ends together).

        Raises:
            RuntimeError: a game ended (or never started) and was not reset: its state has no
                room for another step.
        """
        if self.ended.any():
            raise RuntimeError(f"games {np.flatnonzero(self.ended).tolist()} are over (or never started): "
                               "reset them first")
        st, k = self.state, self.k
        st.prey_action[:] = np.repeat(prey_actions, k, axis=0)
        rew, _, _, info = sim.step(st, self.model, np.ascontiguousarray(chaser_actions))
        self._update(info, slice(None))
        self.prey_view.push(self.chaser_states())
        oov = st.oov.reshape(self.G, k).min(axis=1)
        terminated = oov >= self.model.n_lost
        t = st.t.reshape(self.G, k)[:, 0]
        truncated = t >= st.ep_len.reshape(self.G, k)[:, 0]
        if self.max_cycles is not None:
            truncated |= t >= self.max_cycles
        prey_rew = -self.in_view.astype(np.float64)
        self.ended = terminated | truncated
        return np.asarray(rew, dtype=np.float64).reshape(self.G, k), prey_rew, terminated, truncated

    def _update(self, info: dict, sub: np.ndarray) -> None:
        """Keep the chase info of sub-envs ``sub`` and refresh the games' in-view flags."""
        flat = {key: np.asarray(v) for key, v in info.items() if not isinstance(v, dict)}
        flat.update({_TERM + t: np.asarray(v) for t, v in info["reward_terms"].items()})
        if not self.last_info:
            n = self.G * self.k
            self.last_info = {key: np.zeros((n,) + v.shape[1:], v.dtype) for key, v in flat.items()}
        for key, v in flat.items():
            self.last_info[key][sub] = v
        # Seen: in a chaser's view and line of sight (the loss rule counts the same flag).
        self.in_view = self.last_info["visible"].reshape(self.G, self.k).any(axis=1)

    # ------------------------------------------------------------------ observations
    def chaser_states(self) -> np.ndarray:
        """True chaser states ``(G, k, 6)``: position [m] and velocity [m/s]."""
        st = self.state
        return np.concatenate([st.chaser_pos, st.chaser_vel], -1).reshape(self.G, self.k, 6)

    def prey_state(self) -> np.ndarray:
        """The prey's true ``(x, y, vx, vy)`` per game ``(G, 4)`` (chaser 0's copy)."""
        st = self.state
        rows = np.arange(self.G) * self.k
        return st.prey[rows, (self.model.P + st.t[rows]) % st.W].copy()

    def chaser_obs(self) -> np.ndarray:
        """``(G, k, D_c)`` float32: each chaser's chase observation, then its teammates'
        positions relative to it and velocities (communicated: true and undelayed)."""
        base = np.array(sim.observe(self.state, self.model), dtype=np.float32).reshape(self.G, self.k, -1)
        if self.k == 1:
            return base
        ch = self.chaser_states()
        mates = []
        for j in range(self.k):
            others = [i for i in range(self.k) if i != j]
            rel = ch[:, others].copy()
            rel[..., :3] -= ch[:, j : j + 1, :3]
            mates.append(rel.reshape(self.G, -1))
        mates = np.clip(np.stack(mates, 1), self.chaser_low[self.model.obs_dim:],
                        self.chaser_high[self.model.obs_dim:])
        return np.concatenate([base, mates.astype(np.float32)], -1)

    def prey_obs(self) -> np.ndarray:
        """``(G, D_p)`` float32 (see :class:`~uav_chase_env.games.prey_view.PreyView`)."""
        return self.prey_view.observe(self.prey_state())

    def chaser_info(self, g: int, j: int) -> dict[str, Any]:
        """The chase info of chaser ``j`` of game ``g`` (the single env's keys)."""
        i = g * self.k + j
        out = {key: (v[i].copy() if v.ndim > 1 else v[i].item()) for key, v in self.last_info.items()
               if not key.startswith(_TERM)}
        out["reward_terms"] = {key[len(_TERM):]: v[i].item() for key, v in self.last_info.items()
                               if key.startswith(_TERM)}
        return out
