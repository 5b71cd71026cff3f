"""What the prey agent perceives: its own state and the chasers as it saw them a while ago.

The prey's sensing mirrors the chaser's (eq. (8)): it sees each chaser's position and
velocity ``prey_sensing_delay`` seconds late (rounded to whole steps, as ``delay`` is), with
independent Gaussian noise of variance ``prey_sensing_noise_var`` [m^2] on each coordinate of
the position (the velocity is delayed, not noisy). Before the episode's first step the chasers
are seen where they start. The noise is a counter-based draw (``core.rng``) of the game's
episode key and the step, so a seeded game replays exactly.

Observation of game ``g`` (float32, clipped to finite bounds):

| index | meaning | unit |
|---|---|---|
| 0-1 | the prey's own position (x, y) | m |
| 2-3 | the prey's own velocity (vx, vy) | m/s |
| 4+6j .. 6+6j | chaser j's perceived position minus the prey's (dx, dy, and altitude z) | m |
| 7+6j .. 9+6j | chaser j's perceived velocity (vx, vy, vz) | m/s |
| 4+6k | road only: distance to the next intersection ahead | m |
"""

from __future__ import annotations

import math

import numpy as np

from uav_chase_env.config import EPISODE_STEPS_CAP, ChaseConfig
from uav_chase_env.core import params, rng
from uav_chase_env.core.ops import NUMPY
from uav_chase_env.core.prey import road_frame_cols
from uav_chase_env.core.sensing import normal_cols

#: Entries of the prey's own state and of each chaser in its observation.
OWN, PER_CHASER = 4, 6

#: Salts of the two uniform streams of the Box-Muller noise.
_SALTS = np.array([rng.stream_salt(rng.Stream.PREY_SENSE), rng.stream_salt(rng.Stream.PREY_SENSE_B)])


def check_sensing(delay: float, noise_var: float, dt: float) -> tuple[float, float]:
    """Validated ``(prey_sensing_delay, prey_sensing_noise_var)`` as floats (``dt``: the step [s]).

    Raises:
        ValueError: either is not a finite number >= 0, or the delay is more than
            ``EPISODE_STEPS_CAP`` steps (the cap of the chase's ``delay``: the view keeps a ring
            of that many steps), naming it.
    """
    out = []
    for name, value in (("prey_sensing_delay", delay), ("prey_sensing_noise_var", noise_var)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not math.isfinite(value) or value < 0:
            raise ValueError(f"invalid {name}={value!r}: must be a finite number >= 0")
        out.append(float(value))
    steps = out[0] / dt
    if steps > EPISODE_STEPS_CAP + 0.5:
        raise ValueError(f"invalid prey_sensing_delay={delay!r}: prey_sensing_delay / dt = {steps:.4g} "
                         f"steps; at most {EPISODE_STEPS_CAP}")
    return out[0], out[1]


class PreyView:
    """The prey's delayed, noisy view of the chasers for G games of k chasers."""

    def __init__(self, cfg: ChaseConfig, num_games: int, num_chasers: int, delay: float,
                 noise_var: float) -> None:
        delay, noise_var = check_sensing(delay, noise_var, cfg.dt)
        self.G, self.k = num_games, num_chasers
        self.n = int(round(delay / cfg.dt))  # [steps]
        self.std = math.sqrt(noise_var)  # [m]
        self.p = params.from_config(cfg)
        self.road = self.p.pc_road
        self.dim = OWN + PER_CHASER * num_chasers + int(self.road)
        pb, vb = cfg.obs_pos_bound, cfg.obs_vel_bound
        # The prey's own position lives inside the map (core.prey), the rest as the chaser's.
        bound = float(cfg.scenario_options.get("bound", pb))
        per_chaser = [pb, pb, pb, vb, vb, vb] * num_chasers
        road = [self.p.pc_block] if self.road else []
        self.high = np.array([bound, bound, vb, vb] + per_chaser + road, dtype=np.float64)
        self.low = -self.high
        if self.road:
            self.low[-1] = 0.0
        self.ring = np.zeros((num_games, self.n + 1, num_chasers, 6))  # slot s % (n + 1) = step s
        self.step_index = np.zeros(num_games, dtype=np.int64)
        self._keys = np.zeros(num_games, dtype=np.uint64)  # per game: the seeding's base key
        self._ep_keys = np.zeros(num_games, dtype=np.uint64)  # ... and the episode's key
        self.noise = np.zeros((num_games, num_chasers, 3))  # this step's draws [unit variance]

    def seed(self, keys: np.ndarray) -> None:
        """The games' sensing base keys (one ``uint64`` per game)."""
        self._keys = np.asarray(keys, dtype=np.uint64).copy()

    def reset(self, games: np.ndarray, episodes: np.ndarray, chasers: np.ndarray) -> None:
        """New episodes of ``games``; ``chasers`` ``(G, k, 6)`` are the chasers' true states."""
        self._ep_keys[games] = rng.episode_keys(self._keys[games], episodes)
        self.ring[games] = chasers[games, None]
        self.step_index[games] = 0
        self.noise[games] = self._draw(games)

    def push(self, chasers: np.ndarray) -> None:
        """Record the chasers' true states ``(G, k, 6)`` after a step of every game."""
        self.step_index += 1
        self.ring[np.arange(self.G), self.step_index % (self.n + 1)] = chasers
        # Drawn here, not in observe: an observation is a function of the state.
        self.noise = self._draw(np.arange(self.G))

    def _draw(self, games: np.ndarray) -> np.ndarray:
        """Standard normals ``(len(games), k, 3)`` of the games' current step (Box-Muller)."""
        m = 3 * self.k
        idx = self.step_index[games][:, None] * m + np.arange(m)
        u = rng.uniform_at(self._ep_keys[games][None, :, None], _SALTS[:, None, None], idx[None])
        z = normal_cols(NUMPY, u[0], u[1])
        return z.reshape(-1, self.k, 3)

    def observe(self, prey: np.ndarray) -> np.ndarray:
        """``(G, dim)`` float32 observations given the prey's true ``(G, 4)`` state."""
        seen = self.ring[np.arange(self.G), np.maximum(self.step_index - self.n, 0) % (self.n + 1)].copy()
        seen[..., :3] += self.std * self.noise
        seen[..., :2] -= prey[:, None, :2]
        cols = [prey, seen.reshape(self.G, -1)]
        if self.road:
            _, _, s, node = road_frame_cols(NUMPY, self.p, prey[:, 0], prey[:, 1], prey[:, 2], prey[:, 3])
            cols.append((node - s)[:, None])
        out = np.concatenate(cols, -1)
        return np.clip(out, self.low, self.high).astype(np.float32)
