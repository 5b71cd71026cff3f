"""The pursuit-evasion game as a PettingZoo ``ParallelEnv`` (one game of a :class:`GameBatch`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core.sim import Model, check_action
from uav_chase_env.games.batch import (
    MAX_CHASERS,
    GameBatch,
    check_count,
    check_game_config,
    check_prey_action,
)

#: The prey's dynamics: ``"road"`` (on the road grid, ``core.prey.road_prey_cols``) or
#: ``"free"`` (a planar double integrator in the map).
PREY_DYNAMICS = ("road", "free")


def game_config(airframe: str, prey_dynamics: str, fields: dict[str, Any]) -> ChaseConfig:
    """The chase configuration of a game: ``fields`` (``ChaseConfig`` fields) with the prey as
    an agent (scenario ``"controlled"``).

    Raises:
        ValueError: unknown ``prey_dynamics``, a ``scenario`` or ``prey_trajectory`` field (the
            game fixes the prey), ``scenario_options`` that is not a mapping, a camera the game
            cannot run (:func:`~uav_chase_env.games.batch.check_game_config`: the gimbal), or an
            invalid field.
    """
    if prey_dynamics not in PREY_DYNAMICS:
        raise ValueError(f"invalid prey_dynamics={prey_dynamics!r}: must be one of {PREY_DYNAMICS}")
    for name in ("scenario", "prey_trajectory"):
        if name in fields:
            raise ValueError(f"invalid {name}=...: the game's prey is an agent (its scenario is "
                             "'controlled'); set its limits with scenario_options")
    options = fields.pop("scenario_options", None)
    if options is not None and not isinstance(options, Mapping):
        raise ValueError(f"invalid scenario_options={options!r}: must be a mapping of option names to values")
    options = dict(options or {})
    if "road" in options:
        raise ValueError("invalid scenario_options['road']: set by prey_dynamics")
    options["road"] = prey_dynamics == "road"
    cfg = ChaseConfig.from_kwargs(airframe=airframe, scenario="controlled", scenario_options=options,
                                  **fields)
    check_game_config(cfg)
    return cfg


#: Relative widening of the speed caps and the chasers' reach in :func:`state_bounds`: a speed
#: cap applied by scaling (``v * cap / |v|``) may land one rounding step above the cap.
_STATE_MARGIN = 1e-6


def state_bounds(model: Model, num_chasers: int) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` float64 bounds every :meth:`PursuitEvasionParallelEnv.state` lies in.

    The prey stays in its map (``|x|, |y| <= bound``, its speed at most ``v_max``). A chaser
    starts within ``init_offset`` of the prey's start (the origin) and moves per step at most
    ``dt`` times its airspeed (at most ``speed_max``) plus the wind (per axis at most
    ``wind_speed + sqrt(6) gust_std``: ``core.sim._draw_wind``'s mean plus three sinusoids of
    amplitude ``sqrt(2/3) gust_std``), for at most the horizon's ``K`` steps; its altitude stays in
    ``[alt_min, alt_max]``, its horizontal velocity within ``speed_max`` (the wind drifts its
    position, not its velocity) and its vertical speed within ``climb_rate_max``.
    """
    p, cfg = model.params, model.cfg
    m = 1.0 + _STATE_MARGIN
    wind = cfg.wind_speed + np.sqrt(6.0) * cfg.gust_std
    reach = (p.init_offset + model.K * p.dt * (p.v_max + wind)) * m
    prey_hi = [p.pc_bound, p.pc_bound, p.pc_v_max * m, p.pc_v_max * m]
    chaser_lo = [-reach, -reach, p.z_lo, -p.v_max * m, -p.v_max * m, -p.climb_max]
    chaser_hi = [reach, reach, p.z_hi, p.v_max * m, p.v_max * m, p.climb_max]
    low = np.array([-b for b in prey_hi] + chaser_lo * num_chasers, dtype=np.float64)
    high = np.array(prey_hi + chaser_hi * num_chasers, dtype=np.float64)
    return low, high


class PursuitEvasionParallelEnv(ParallelEnv):
    """k UAV chasers against one ground prey, all acting at once (see ``docs/game.md``).

    Agents ``"chaser_0" ... "chaser_{k-1}"`` and ``"prey_0"``. A chaser acts, observes and is
    rewarded as in the single env (``UAVChaseEnv``), its observation followed by its teammates'
    relative positions and velocities; the prey's action ``Box(-1, 1, (2,))`` is its planar
    acceleration scaled by ``accel_max`` (``"free"``) or ``(throttle, turn at the next
    intersection: left / straight / right by thirds)`` (``"road"``), its observation
    ``uav_chase_env.games.prey_view``, its reward ``-1`` per step in view of any chaser. Every
    agent's episode ends together: terminated when no chaser has seen the prey for
    ``lost_time`` (the prey wins), truncated at the horizon (``episode_seconds``) or after
    ``max_cycles`` steps, whichever comes first. :meth:`state` is the true state, in
    ``state_space`` (:func:`state_bounds`).

    Args:
        airframe: ``"hover"`` or ``"fixed_wing"``.
        prey_dynamics: ``"road"`` or ``"free"``.
        num_chasers: 1 <= k <= ``games.batch.MAX_CHASERS``.
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``: the chase renderer's view of
            ``chaser_0`` and the prey (its teammates are not drawn); needs the ``render`` extra.
        prey_sensing_delay: [s]; prey_sensing_noise_var: [m^2] (``games.prey_view``).
        max_cycles: ``None`` (the default: the horizon alone ends an episode) or an integer
            >= 1: the episode is also truncated after that many steps (PettingZoo's
            ``max_cycles``).
        **fields: ``ChaseConfig`` fields (``scenario_options`` sets the prey's ``accel_max``,
            ``v_max``, ``cruise_speed``, ``bound``, ``block``, ``v_turn``: ``core.prey``).

    Raises:
        ValueError: any invalid argument, naming it.
    """

    metadata = {"name": "pursuit_evasion_v0", "render_modes": ["human", "rgb_array"],
                "is_parallelizable": True, "render_fps": 10}

    def __init__(self, airframe: str = "hover", prey_dynamics: str = "free", num_chasers: int = 1,
                 render_mode: str | None = None, prey_sensing_delay: float = 0.5,
                 prey_sensing_noise_var: float = 5.0, max_cycles: int | None = None,
                 **fields: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"invalid render_mode={render_mode!r}: must be one of "
                             f"{self.metadata['render_modes']} or None")
        num_chasers = check_count("num_chasers", num_chasers, MAX_CHASERS)
        cfg = game_config(airframe, prey_dynamics, fields)
        self.config = cfg
        self.prey_dynamics = prey_dynamics
        self.render_mode = render_mode
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / cfg.dt)))
        self._renderer = None
        self.game = GameBatch(cfg, 1, num_chasers, prey_sensing_delay, prey_sensing_noise_var, max_cycles)
        self.max_cycles = self.game.max_cycles
        k = self.game.k
        self.chasers = [f"chaser_{j}" for j in range(k)]
        self.possible_agents = self.chasers + ["prey_0"]
        self.agents: list[str] = []
        g = self.game
        chaser_obs = spaces.Box(g.chaser_low, g.chaser_high, dtype=np.float32)
        prey_obs = spaces.Box(g.prey_view.low.astype(np.float32), g.prey_view.high.astype(np.float32),
                              dtype=np.float32)
        # One space object per agent (PettingZoo asks for the same object on every call).
        self._obs_spaces = {a: chaser_obs if a != "prey_0" else prey_obs for a in self.possible_agents}
        self._act_spaces = {a: spaces.Box(-1.0, 1.0, (3,) if a != "prey_0" else (2,), dtype=np.float32)
                            for a in self.possible_agents}
        for j, a in enumerate(self.chasers):  # distinct spaces: seeding one does not seed another
            if j:
                self._obs_spaces[a] = spaces.Box(g.chaser_low, g.chaser_high, dtype=np.float32)
        # An attribute (PettingZoo's convention): parallel_to_aec copies it to the AEC env.
        self.state_space = spaces.Box(*state_bounds(g.model, k), dtype=np.float64)

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[self._known(agent)]

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_spaces[self._known(agent)]

    def _known(self, agent: str) -> str:
        if agent not in self._obs_spaces:
            raise ValueError(f"unknown agent {agent!r}; agents are {self.possible_agents}")
        return agent

    # ------------------------------------------------------------------ API
    def reset(self, seed: int | None = None, options: dict | None = None):
        # The game has no reset options; a dict is accepted and ignored (PettingZoo's API test
        # passes one), anything else is a caller's bug.
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"invalid options={options!r}: must be a dict or None")
        self.game.reset(np.zeros(1, dtype=np.int64), seed)
        self.agents = list(self.possible_agents)
        if self._renderer is not None:
            self._renderer.reset()
        if self.render_mode == "human":
            self.render()
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("the episode is over (or never started): call reset() before step()")
        ca, pa = self._check(actions)
        g = self.game
        rew, prey_rew, term, trunc = g.step(ca, pa)
        rewards = {a: float(rew[0, j]) for j, a in enumerate(self.chasers)}
        rewards["prey_0"] = float(prey_rew[0])
        done_t, done_tr = bool(term[0]), bool(trunc[0])
        terminations = dict.fromkeys(self.agents, done_t)
        truncations = dict.fromkeys(self.agents, done_tr)
        obs, infos = self._observations(), self._infos()
        if done_t or done_tr:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def render(self):
        """The current step as the chase renderer draws it (chaser 0 and the prey)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if not self.game.last_info:
            raise gym.error.ResetNeeded("call reset() before render()")
        if self._renderer is None:
            from uav_chase_env.rendering import ChaseRenderer

            self._renderer = ChaseRenderer(self.config, self.render_mode)
        info = self.game.chaser_info(0, 0)
        frame = {key: info[key] for key in ("chaser_pos", "chaser_vel", "prey_pos", "fov_radius", "in_fov",
                                            "waypoint")}
        frame["t"] = info["time"]
        frame["step"] = int(self.game.state.t[0])
        return self._renderer.render(frame)

    def _check(self, actions: Any) -> tuple[np.ndarray, np.ndarray]:
        """The validated, clipped actions as ``(k, 3)`` and ``(1, 2)`` arrays."""
        if not isinstance(actions, dict):
            raise ValueError(f"invalid actions: must be a dict of agent name to action, got "
                             f"{type(actions).__name__}")
        missing = [a for a in self.agents if a not in actions]
        unknown = sorted(map(str, set(actions) - set(self.agents)))
        if missing or unknown:
            raise ValueError(f"invalid actions: missing {missing}, unknown {unknown}; expected one "
                             f"action for each of {self.agents}")
        rows = [self.check_agent_action(a, actions[a])[0] for a in self.chasers]
        return np.stack(rows), self.check_agent_action("prey_0", actions["prey_0"])

    def check_agent_action(self, agent: str, action: Any) -> np.ndarray:
        """One agent's action validated and clipped: ``(1, 3)`` for a chaser, ``(1, 2)`` for the
        prey (what :meth:`step` checks for each agent; the AEC form checks it at that agent's
        turn, before storing it).

        Raises:
            ValueError: a wrong shape, NaN / inf or a non-numeric dtype, naming the agent.
        """
        try:
            if agent == "prey_0":
                return check_prey_action(action, 1, False)
            return check_action(action, 1, False)
        except ValueError as e:
            raise ValueError(f"invalid action for {agent!r}: {e}") from None

    def _observations(self) -> dict[str, np.ndarray]:
        co = self.game.chaser_obs()[0]
        obs = {a: co[j] for j, a in enumerate(self.chasers)}
        obs["prey_0"] = self.game.prey_obs()[0]
        return obs

    def _infos(self) -> dict[str, dict]:
        g = self.game
        infos = {a: g.chaser_info(0, j) for j, a in enumerate(self.chasers)}
        prey = g.prey_state()[0]
        infos["prey_0"] = {"in_view": bool(g.in_view[0]), "prey_pos": prey[:2], "prey_vel": prey[2:]}
        return infos

    def state(self) -> np.ndarray:
        """The true state, float64 in ``state_space``: the prey's ``(x, y, vx, vy)`` [m, m/s],
        then each chaser's position ``(x, y, z)`` and velocity ``(vx, vy, vz)``."""
        return np.concatenate([self.game.prey_state()[0], self.game.chaser_states()[0].reshape(-1)])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
