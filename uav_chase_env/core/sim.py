"""The chase's state and its NumPy driver: ``reset`` a subset of sub-envs, ``step`` all.

The model is not here: the step, the start state and the measurement delivery are the column
functions of ``core.step``, the observation those of ``core.observation``, the prey routes
``core.scenarios`` and the sensing rows ``core.sensing``. This module holds the state arrays
and runs those functions over them: the vector env (:func:`step`) over ``(N,)`` arrays, the
single env (:func:`step_single`) over Python floats, which spares it NumPy's per-call overhead
(both bit-identical). With ``backend="numba"`` (what ``"auto"`` resolves to where Numba
imports) each entry point hands over to the compiled driver, ``core.numba_kernels.sim``, which
runs the same functions compiled. The timeline of a step is in ``core.step``.

Memory. Per sub-env the state holds a ring of ``W`` prey samples (position and velocity) and
their FOV flags, the route's parameters, the last ``H`` delivered measurements (a ring), one
block of pre-drawn sensing rows, the camera's boresight and the gimbal's angles
(``core.camera``), the episode's building heights (``core.buildings``) and, with wind, the
episode's wind. Sensing rows
(``sensing.draw_rows``) and exogenous prey samples (``scenarios.route_block``) are evaluated in
blocks as the episode reaches them, not all at reset; the evasive prey keeps its whole track.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import buildings, observation, params, reward, rng, scenarios, sensing
from uav_chase_env.core import step as model_step
from uav_chase_env.core.camera import ACTION_SIZES, NADIR, sight_cols
from uav_chase_env.core.observation import N_INFO_BOOL, N_INFO_FLOAT, B, F
from uav_chase_env.core.ops import NUMPY, SCALAR
from uav_chase_env.core.rng import Stream

_NEVER = -(10**9)

#: The compiled backend's per-sub-env scalars and short vectors, packed: the float ones in the
#: columns of one ``(N, N_FSTATE)`` array ``ChaseState.fstate``, the integer ones in
#: ``ChaseState.istate``, ``(name, width)`` with width 0 for a scalar. The attributes of these
#: names are then views of the packed columns: a kernel call takes two arrays, not nineteen
#: (Numba unboxes each array argument at every call), and one sub-env's state is a few
#: contiguous cache lines. The NumPy driver keeps one array per name (it rebinds them, and
#: works along contiguous columns).
PACKED_FLOAT = (("chaser_pos", 3), ("chaser_vel", 3), ("last_action", 3), ("waypoint", 3), ("fw_speed", 0),
                ("fw_heading", 0), ("fw_trig", 2), ("weave", 2), ("prey_action", 2), ("camera_dir", 3),
                ("gimbal", 4))
PACKED_INT = (("t", 0), ("ep_len", 0), ("prey_end", 0), ("replay_id", 0), ("sense_start", 0), ("drop_run", 0),
              ("last_valid_c", 0), ("oov", 0))


#: First column of each packed name in ``fstate`` / ``istate``, and the length of their rows.
FSTATE, N_FSTATE = observation.column_layout(PACKED_FLOAT)
ISTATE, N_ISTATE = observation.column_layout(PACKED_INT)
_PACKED = tuple((name, w, "fstate", FSTATE[name]) for name, w in PACKED_FLOAT) + tuple(
    (name, w, "istate", ISTATE[name]) for name, w in PACKED_INT)
_PACKED_NAMES = {name for name, *_ in _PACKED}


#: Sensing rows drawn per refill: amortises the refill's NumPy calls over this many steps (the
#: single env's hot path), while an episode that ends early wastes fewer than this many rows.
SENSING_BLOCK_ROWS = 32

#: Prey-track samples evaluated per refill (exogenous scenarios), for the same reasons.
PREY_BLOCK = 32

#: The compiled backend has no call overhead to amortise: short blocks waste fewer draws at
#: the end of an episode (the values do not depend on the block size).
COMPILED_BLOCK = 8


class Model:
    """Everything derived from a config once: sizes, constants, observation bounds."""

    def __init__(self, cfg: ChaseConfig) -> None:
        self.cfg = cfg
        self.params = params.from_config(cfg)  # what the model functions read
        self.dt = cfg.dt
        self.H = cfg.history_len
        self.K = cfg.n_steps
        self.n = cfg.n_delay
        self.P = cfg.n_preroll
        # One spare sample/row beyond the horizon: a vector env steps a finished sub-env once
        # (its result is discarded) before resetting it, which keeps the hot path mask-free.
        self.L = cfg.n_samples  # prey samples per episode
        self.R = self.K + self.H + 1  # delivery rows per episode
        self.fixed_wing = cfg.airframe == "fixed_wing"
        self.evasive = cfg.scenario == "evasive"
        # Integrated step by step (the evasive prey, the game's controlled prey): whole track kept.
        self.integrated = self.evasive or cfg.scenario == "controlled"
        self.gated = cfg.fov_gated
        self.tan = cfg.tan_half_fov
        self.n_lost = cfg.n_lost
        self.obs_low, self.obs_high = observation.obs_bounds(cfg)
        self.obs_dim = self.obs_low.shape[0]
        self.obs_low64 = self.obs_low.astype(np.float64)  # the bounds `observe` clips to
        self.obs_high64 = self.obs_high.astype(np.float64)
        self.obs_lo_list = self.obs_low64.tolist()  # ... as Python floats (N = 1)
        self.obs_hi_list = self.obs_high64.tolist()
        self.slot_index = np.arange(self.H)[:, None]  # slot i of the (H, N) observation columns
        self.wind_on = cfg.wind_speed > 0 or cfg.gust_std > 0
        self.plan = sensing.SensingPlan(cfg)
        # Exogenous prey tracks are evaluated lazily (see ChaseState.W); the evasive prey is
        # integrated step by step and keeps its whole track.
        self.lazy = not self.integrated
        self.backend = cfg.resolved_backend  # "numba" or "numpy"
        self.numba = self.backend == "numba"
        if self.numba:  # a gap of the compiled driver is an error at construction, not later
            _compiled().check_supported(cfg)
        # The camera: action entries (3, or 5 with the gimbal's set point) and observation
        # entries of its state (core.observation.CAMERA_NAMES).
        self.gimbal = cfg.camera == "gimbal"
        self.act_dim = ACTION_SIZES[cfg.camera]
        self.n_cam = len(observation.camera_names(cfg.camera))
        # Buildings: footprints fixed by the config, heights drawn per episode.
        self.footprints = buildings.footprints(buildings.grid_of(cfg))
        self.n_boxes = self.footprints.shape[0]


class ChaseState:
    """Arrays of N sub-envs (leading axis), as plain attributes. With the compiled backend the
    names of ``PACKED_FLOAT`` / ``PACKED_INT`` are views of the columns of ``fstate`` /
    ``istate``: write into them (``state.t[i] = 0``), never rebind them; pickling and copying
    keep the views bound to their arrays."""

    def __init__(self, model: Model, n: int) -> None:
        m = model
        self.n = n
        self.t = np.zeros(n, dtype=np.int64)
        self.ep_len = np.full(n, m.K, dtype=np.int64)
        self.key = np.zeros(n, dtype=np.uint64)
        self.chaser_pos = np.zeros((n, 3))
        self.chaser_vel = np.zeros((n, 3))
        self.fw_speed = np.zeros(n)
        self.fw_heading = np.zeros(n)
        self.fw_trig = np.zeros((n, 2))  # cos, sin of fw_heading (computed once per step)
        # Prey position (x, y) and velocity (vx, vy) of sample i at prey[:, i % W]; samples
        # below prey_end are evaluated. Exogenous tracks are evaluated PREY_BLOCK samples at a
        # time into a ring of W samples: the newest block and the samples measurements still
        # read (captures up to n + n_jitter samples back; at reset the P pre-roll samples).
        # With one sub-env the cost of a block is NumPy call overhead, not samples, so the
        # whole track is evaluated at reset (W = L), as it is for the evasive prey.
        ring = m.lazy and (n > 1 or m.numba)  # compiled code has no call overhead to spare
        self.prey_block = COMPILED_BLOCK if m.numba else PREY_BLOCK
        self.W = m.P + self.prey_block + 1 if ring else m.L
        if ring and m.numba:  # a power of two: compiled code wraps indices with a mask
            self.W = 1 << (self.W - 1).bit_length()
            # ... and the block takes all the room the rounding left: a refill costs a fixed
            # few hundred ns (piece search, cache misses) plus ~20 ns a sample, so longer
            # blocks are cheaper per sample at no cost in memory.
            self.prey_block = self.W - m.P - 1
        self.first_fill = m.P + self.prey_block if ring else m.L
        self.prey = np.zeros((n, self.W, 4))
        self.prey_end = np.zeros(n, dtype=np.int64)
        self.in_fov_hist = np.ones((n, self.W), dtype=bool)  # same ring
        # Lazily evaluated tracks: per-episode route parameters ({name: (N, ...)}, allocated
        # at the first reset), or, for sub-envs replaying a recorded track (replay_id >= 0),
        # that track's whole (L, 4) table, shared by every sub-env replaying it.
        self.route: dict[str, np.ndarray] | None = None
        self.replay_id = np.full(n, -1, dtype=np.int64)
        self.replay_tracks: list[np.ndarray] = []
        self.replay_tables: list[np.ndarray] = []
        # The last H delivered measurements, column-major (slot, column, sub-env) so NumPy
        # works along long rows; each written twice (at q and q + H) so that the newest-first
        # history is always the contiguous window ring[head : head + H].
        self.ring = np.zeros((2 * m.H, 6, n))
        self.head = 0
        self.block = COMPILED_BLOCK if m.numba else SENSING_BLOCK_ROWS
        self.sense = np.zeros((sensing.BLOCK_COLS, n, self.block))  # column-major block
        self.sense_start = np.zeros(n, dtype=np.int64)  # row of sense[:, 0]
        self.drop_run = np.full(n, -1, dtype=np.int64)  # running end of dropout bursts
        self.last_valid_c = np.full(n, _NEVER, dtype=np.int64)
        self.last_action = np.zeros((n, 3))
        self.waypoint = np.zeros((n, 3))
        self.oov = np.zeros(n, dtype=np.int64)
        self.weave = np.zeros((n, 2))
        # The controlled prey's action (ux, uy) for the next step, set by uav_chase_env.games.
        self.prey_action = np.zeros((n, 2))
        # The camera's world-frame unit boresight after the last step, the gimbal's state
        # (pan, tilt [rad], their rates [rad/s]) and the episode's building heights [m].
        self.camera_dir = np.tile(NADIR, (n, 1))
        self.gimbal = np.zeros((n, 4))
        self.heights = np.zeros((n, m.n_boxes))
        self.wind = np.zeros((n, m.K + 1, 2)) if m.wind_on else None
        self.ar = np.arange(n)
        # The compiled backend writes observations as it steps (core.numba_kernels.sim).
        self.obs_buf = np.zeros((n, m.obs_dim), dtype=np.float32) if m.numba else None
        self.obs_given = False  # whether obs_buf was handed to a caller (never written again)
        if m.numba:  # ... and sub-env by sub-env, so one sub-env's ring and block are contiguous
            self.ring = np.zeros((n, m.H, 6))  # a plain ring: slot (head + i) % H is i steps old
            self.sense = np.zeros((n, self.block, sensing.BLOCK_COLS))
            self.fstate = np.zeros((n, N_FSTATE))
            self.istate = np.zeros((n, N_ISTATE), dtype=np.int64)
            for name, width, packed, col in _PACKED:  # the initial values, into the columns
                getattr(self, packed)[:, col:col + max(width, 1)] = getattr(self, name).reshape(n, -1)
            self._bind_packed()

    def _bind_packed(self) -> None:
        """Make the packed names views of their columns (``PACKED_FLOAT`` / ``PACKED_INT``)."""
        for name, width, packed, col in _PACKED:
            a = getattr(self, packed)
            setattr(self, name, a[:, col] if width == 0 else a[:, col:col + width])

    def __getstate__(self) -> dict[str, Any]:
        # Compiled-call caches are rebuilt on demand (a Numba typed dict cannot be pickled),
        # and views of the packed columns are bound again after unpickling.
        skip = {"_compiled", "_tables_cache"} | (_PACKED_NAMES if "fstate" in vars(self) else set())
        return {k: v for k, v in vars(self).items() if k not in skip}

    def __setstate__(self, d: dict[str, Any]) -> None:
        self.__dict__.update(d)
        if "fstate" in d:
            self._bind_packed()

    @property
    def prey_pos(self) -> np.ndarray:
        """``(N, W, 2)`` view: the prey's planar position, sample ``i`` at ``i % W``."""
        return self.prey[..., :2]

    @property
    def prey_vel(self) -> np.ndarray:
        """``(N, W, 2)`` view: the prey's planar velocity, sample ``i`` at ``i % W``."""
        return self.prey[..., 2:]

    def nbytes(self) -> int:
        """Bytes held by the state arrays (route parameters and replay tables included)."""
        arrays = [v for v in self.__getstate__().values() if isinstance(v, np.ndarray)]
        arrays += list((self.route or {}).values()) + [t for t in self.replay_tables if t is not None]
        return sum(v.nbytes for v in arrays)


def step_autoreset(state: ChaseState, model: Model, action: np.ndarray, pending: np.ndarray,
                   base_keys: np.ndarray, episode: np.ndarray):
    """The compiled backend's step with the next-step autoreset of the sub-envs ``pending``
    marks (see ``numba_kernels.sim.step_autoreset``)."""
    if not model.numba:
        raise ValueError("step_autoreset needs backend='numba'")
    return _compiled().step_autoreset(state, model, action, pending, base_keys, episode)


def step_same_step(state: ChaseState, model: Model, action: np.ndarray, base_keys: np.ndarray,
                   episode: np.ndarray):
    """The compiled backend's step with the same-step autoreset of the sub-envs whose episode
    ends (see ``numba_kernels.sim.step_same_step``)."""
    if not model.numba:
        raise ValueError("step_same_step needs backend='numba'")
    return _compiled().step_same_step(state, model, action, base_keys, episode)


_COMPILED_SIM = None


def _compiled():
    """The compiled backend's module (imports Numba on first use; then a global lookup, as the
    single env's step calls this every step)."""
    global _COMPILED_SIM
    if _COMPILED_SIM is None:
        from uav_chase_env.core.numba_kernels import sim as compiled_sim

        _COMPILED_SIM = compiled_sim
    return _COMPILED_SIM


# --------------------------------------------------------------------------- reset
def reset(
    state: ChaseState, model: Model, idx: np.ndarray, keys: np.ndarray, track: np.ndarray | None
) -> None:
    """Start new episodes for sub-envs ``idx`` with episode keys ``keys`` (both ``(M,)``).

    ``track`` is a validated replay track (same for all of them) or ``None`` for the scenario.
    """
    if model.numba:
        return _compiled().reset(state, model, idx, keys, track)
    cfg, m = model.cfg, model
    k = keys.shape[0]
    state.key[idx] = keys
    state.t[idx] = 0

    # Prey.
    if track is None and cfg.scenario == "replay":
        raise ValueError(
            "scenario 'replay' needs a prey_trajectory: pass prey_trajectory=... to the env or "
            "reset(options={'prey_trajectory': ...})"
        )
    state.ep_len[idx] = m.K if track is None else min(m.K, track.shape[0] - 1)
    if m.lazy:
        _start_tracks(state, m, idx, keys, track)
        p0 = state.prey[idx, m.P % state.W, :2]  # W > P: the pre-roll is never wrapped
        v_p = state.prey[idx, m.P % state.W, 2:]
    else:
        if track is not None:
            pos = np.broadcast_to(scenarios.replay_positions(track, m.P, m.L, m.dt), (k, m.L, 2))
        else:
            v0, weave = scenarios.evasive_init(keys, cfg.scenario_options)
            state.weave[idx] = weave
            steps = np.arange(m.L) - m.P
            pos = v0[:, None, :] * (np.minimum(steps, 0) * m.dt)[None, :, None]
        prey = np.empty((k, m.L, 4))
        prey[..., :2] = pos
        if track is None:
            prey[..., 2:] = v0[:, None, :]
        else:
            prey[..., 2:] = scenarios.velocities_from_positions(np.ascontiguousarray(pos), m.dt)
        state.prey[idx] = prey
        state.prey_end[idx] = m.L
        p0 = prey[:, m.P, :2]
        v_p = prey[:, m.P, 2:]

    # The episode's buildings, then the chaser above the prey at alt_start, matching its velocity
    # (optionally perturbed), the camera at rest and what it sees (core.step.start_state).
    p = m.params
    if m.n_boxes:
        state.heights[idx] = buildings.height_cols(p, rng.uniform(keys, Stream.BUILDINGS, (m.n_boxes,)))
    u = rng.uniform(keys, Stream.INIT, (4,))
    st0 = model_step.start_state(NUMPY, p, u[:, 0], u[:, 1], u[:, 2], u[:, 3], p0[:, 0], p0[:, 1],
                                 v_p[:, 0], v_p[:, 1], state.heights[idx].T)
    state.chaser_pos[idx] = np.stack(st0.pos, -1)
    state.chaser_vel[idx] = np.stack(st0.vel, -1)
    state.fw_speed[idx], state.fw_heading[idx] = st0.fw[0], st0.fw[1]
    state.fw_trig[idx] = np.stack(st0.fw[2:], -1)
    state.camera_dir[idx] = st0.bore
    state.gimbal[idx] = st0.gim
    # FOV history: the pre-roll counts as in view, then t = 0's own flag.
    state.in_fov_hist[idx] = True
    state.in_fov_hist[idx, m.P % state.W] = st0.visible
    state.oov[idx] = st0.oov
    state.waypoint[idx] = np.stack(st0.wp, -1)
    state.last_action[idx] = np.stack(st0.last_action, -1)

    # Sensing: draw and deliver the H pre-roll rows; the next row starts a fresh block.
    pre, carry = sensing.draw_rows(m.plan, keys, np.zeros(k, dtype=np.int64), m.H,
                                   np.full(k, -1, dtype=np.int64))
    state.drop_run[idx] = carry
    state.sense_start[idx] = m.H - state.block
    rows = np.arange(m.H)
    jit = pre[sensing.JIT].astype(np.int64)  # (k, H)
    c = model_step.capture_index(p, model_step.delivery_step(p, rows), jit)
    sub = idx[:, None]
    prey_c = np.moveaxis(state.prey[sub, c % state.W], -1, 0)
    slot, valid = model_step.measurement(NUMPY, p, pre[sensing.NOISE], pre[sensing.DROP], jit, prey_c,
                                         state.in_fov_hist[sub, c % state.W])
    slots = np.stack(slot, -1)  # (k, H, 6)
    ring_pos = (state.head + (m.H - 1 - rows)) % m.H  # row H-1 is the newest slot
    for pos in (ring_pos, ring_pos + m.H):  # the two copies
        state.ring[pos[:, None], :, idx[None, :]] = slots.transpose(1, 0, 2)
    state.last_valid_c[idx] = np.maximum(_NEVER, np.where(valid, c, _NEVER).max(axis=1))

    if m.wind_on:
        state.wind[idx] = _draw_wind(keys, model)


def _start_tracks(state: ChaseState, m: Model, idx: np.ndarray, keys: np.ndarray,
                  track: np.ndarray | None) -> None:
    """Fix the new episodes' tracks (route parameters or replay table) and evaluate the first
    ``first_fill`` samples (the pre-roll, t = 0 and the first block, or the whole track)."""
    if state.first_fill == m.L:  # the whole track now: the whole-track functions, fewer calls
        if track is None:
            pos = scenarios.exogenous_tracks(m.cfg.scenario, keys, m.L, m.dt, m.cfg.scenario_options)
        else:
            pos = np.broadcast_to(scenarios.replay_positions(track, m.P, m.L, m.dt), (keys.shape[0], m.L, 2))
        prey = np.empty((keys.shape[0], m.L, 4))
        prey[..., :2] = pos
        prey[..., 2:] = scenarios.velocities_from_positions(np.ascontiguousarray(pos), m.dt)
        state.prey[idx] = prey
        state.prey_end[idx] = m.L
        return
    if track is None:
        params = scenarios.route_start(m.cfg.scenario, keys, m.L, m.dt, m.cfg.scenario_options)
        if state.route is None:
            state.route = {name: np.zeros((state.n,) + v.shape[1:], v.dtype) for name, v in params.items()}
        for name, v in params.items():
            state.route[name][idx] = v
        state.replay_id[idx] = -1
    else:
        state.replay_id[idx] = _replay_table(state, m, track)
    _fill_prey(state, m, idx, np.zeros(idx.shape[0], dtype=np.int64), state.first_fill)


def _replay_table(state: ChaseState, m: Model, track: np.ndarray) -> int:
    """Index of ``track``'s ``(L, 4)`` table (positions and velocities), built once per track."""
    for i, known in enumerate(state.replay_tracks):
        if known is track:
            return i
    in_use = set(np.unique(state.replay_id).tolist())
    for i in range(len(state.replay_tracks)):  # forget tables no sub-env replays any more
        if i not in in_use:
            state.replay_tracks[i] = state.replay_tables[i] = None
    pos = scenarios.replay_positions(track, m.P, m.L, m.dt)
    table = np.empty((m.L, 4))
    table[:, :2] = pos
    table[:, 2:] = scenarios.velocities_from_positions(pos[None], m.dt)[0]
    free = [i for i, known in enumerate(state.replay_tracks) if known is None]
    i = free[0] if free else len(state.replay_tracks)
    if not free:
        state.replay_tracks.append(None)
        state.replay_tables.append(None)
    state.replay_tracks[i], state.replay_tables[i] = track, table
    return i


def _fill_prey(state: ChaseState, m: Model, idx: np.ndarray, first: np.ndarray, count: int) -> None:
    """Evaluate prey samples ``first .. first + count - 1`` of sub-envs ``idx`` into the ring.

    Velocities are forward differences, so positions are evaluated one sample further (the
    next block starts there: the random scenario's running sum continues from it). The last
    track sample ``L - 1`` repeats the velocity before it, as ``velocities_from_positions``.
    """
    k = first[:, None] + np.arange(count)
    rows = np.empty((idx.shape[0], count, 4))
    rep = state.replay_id[idx]
    on_route = rep < 0
    every = bool(on_route.all())
    if not every:
        r = np.flatnonzero(~on_route)
        kk = np.minimum(k[r], m.L - 1)
        for tid in np.unique(rep[r]).tolist():  # one gather per distinct replayed track
            sel = rep[r] == tid
            rows[r[sel]] = state.replay_tables[tid][kk[sel]]
    if every or on_route.any():
        sel = slice(None) if every else on_route
        pos = scenarios.route_block(m.cfg.scenario, state.route, idx[sel], first[sel], count + 1,
                                    m.L, m.dt, m.cfg.scenario_options, state.key[idx[sel]])
        out = rows[sel] if not every else rows
        out[..., :2] = pos[:, :-1]
        np.subtract(pos[:, 1:], pos[:, :-1], out=out[..., 2:])
        out[..., 2:] /= m.dt
        if (first[sel] + count > m.L - 1).any():  # the last sample repeats the velocity before
            last = k[sel][:, 1:] == m.L - 1
            out[:, 1:, 2:][last] = out[:, :-1, 2:][last]
        if not every:
            rows[sel] = out
    state.prey[idx[:, None], k % state.W] = rows
    state.prey_end[idx] = first + count


def full_track(state: ChaseState, m: Model, i: int) -> np.ndarray:
    """Planar positions ``(L, 2)`` of sub-env ``i``'s whole track (sample ``P + t`` at step t).

    Lazily evaluated tracks are evaluated in full here (the values the episode sees); the
    evasive prey's samples beyond the current step are not known yet (zeros).
    """
    if state.W == m.L:  # the whole track is stored (one sub-env, or the evasive prey)
        return state.prey[i, :, :2].copy()
    if state.replay_id[i] >= 0:
        return state.replay_tables[state.replay_id[i]][:, :2].copy()
    return scenarios.exogenous_tracks(m.cfg.scenario, state.key[i : i + 1], m.L, m.dt,
                                      m.cfg.scenario_options)[0]


def _draw_wind(keys: np.ndarray, model: Model) -> np.ndarray:
    """Mean wind of random direction plus band-limited gusts, ``(M, K+1, 2)`` [m/s]."""
    cfg = model.cfg
    u = rng.uniform(keys, Stream.WIND, (1 + 3 * 2 * 2,))
    ang = 2 * math.pi * u[:, 0]
    mean = cfg.wind_speed * np.stack([np.cos(ang), np.sin(ang)], -1)
    f = (0.02 + 0.28 * u[:, 1:7]).reshape(-1, 2, 3)  # Hz
    ph = 2 * math.pi * u[:, 7:13].reshape(-1, 2, 3)
    t = np.arange(model.K + 1) * model.dt
    # Three unit-variance sinusoids (amplitude sqrt(2/3) each) per axis.
    g = np.sqrt(2.0 / 3.0) * np.cos(2 * math.pi * f[:, None] * t[None, :, None, None] + ph[:, None]).sum(-1)
    return mean[:, None, :] + cfg.gust_std * g


def _refill(state: ChaseState, model: Model, idx: np.ndarray, first_row: np.ndarray) -> None:
    """Draw the next block of sensing rows, starting at ``first_row``, for sub-envs ``idx``."""
    block, carry = sensing.draw_rows(model.plan, state.key[idx], first_row, state.block, state.drop_run[idx])
    state.sense[:, idx] = block
    state.sense_start[idx] = first_row
    state.drop_run[idx] = carry


# --------------------------------------------------------------------------- observation
def observe(state: ChaseState, model: Model, out: np.ndarray | None = None) -> np.ndarray:
    """Observations ``(N, D)`` float32 of the current state (``observation.own_cols`` and
    ``observation.slot_cols``, computed in float64, clipped, then rounded once)."""
    if model.numba:
        return _compiled().observe(state, model, out)
    m, p = model, model.params
    n = state.n
    if n == 1 and out is None:
        return _observe_one(state, m)
    if out is None:
        out = np.empty((n, m.obs_dim), dtype=np.float32)
    win = state.ring[state.head : state.head + m.H]  # (H, 6, N) newest first, a view
    lo, hi = m.obs_low64, m.obs_high64
    vel, pos, last = state.chaser_vel.T, state.chaser_pos.T, state.last_action.T
    own = observation.own_cols(NUMPY, p, vel[0], vel[1], vel[2], pos[2], last[0], last[1], last[2],
                               state.t, state.last_valid_c, lo, hi)
    for e, col in enumerate(own):
        out[:, e] = col
    slots = observation.slot_cols(NUMPY, p, win[:, 0], win[:, 1], win[:, 2], win[:, 3], win[:, 4],
                                  win[:, 5], pos[0], pos[1], m.slot_index, lo, hi)  # each (H, N)
    view = observation.slot_view(out, m.H)  # (N, H, 6)
    for q, col in enumerate(slots):
        view[..., q] = col.T
    if m.n_cam:
        cam = observation.camera_cols(NUMPY, p, state.camera_dir.T, state.gimbal.T, lo, hi)
        for q in range(m.n_cam):
            out[:, p.cam_obs + q] = cam[q]
    return out


def _observe_one(state: ChaseState, m: Model) -> np.ndarray:
    """:func:`observe` for N = 1 on Python floats (the same functions, fewer NumPy calls)."""
    p, lo, hi = m.params, m.obs_lo_list, m.obs_hi_list
    vx, vy, vz = state.chaser_vel[0].tolist()
    cx, cy, cz = state.chaser_pos[0].tolist()
    a0, a1, a2 = state.last_action[0].tolist()
    vals = list(observation.own_cols(SCALAR, p, vx, vy, vz, cz, a0, a1, a2, int(state.t[0]),
                                     int(state.last_valid_c[0]), lo, hi))
    window = state.ring[state.head : state.head + m.H, :, 0].tolist()  # newest first
    for i, (mx, my, mvx, mvy, valid, age) in enumerate(window):
        vals += observation.slot_cols(SCALAR, p, mx, my, mvx, mvy, valid, age, cx, cy, i, lo, hi)
    if m.n_cam:
        vals += observation.camera_cols(SCALAR, p, state.camera_dir[0].tolist(), state.gimbal[0].tolist(),
                                        lo, hi)[:m.n_cam]
    return np.array(vals, dtype=np.float32)[None]


# --------------------------------------------------------------------------- step
def check_action(action: Any, n: int, batched: bool, compiled: bool = False, dim: int = 3) -> np.ndarray:
    """Validate an action (``(dim,)`` or ``(N, dim)``) before any state changes; clip to [-1, 1].

    ``compiled``: check and clip a float batch in one compiled pass (the numba backend).
    ``dim``: entries per action (``Model.act_dim``: 3, or 5 with the gimbal camera)."""
    if compiled and batched and isinstance(action, np.ndarray) and action.shape == (n, dim) \
            and action.dtype in (np.float32, np.float64):
        return _compiled().clip_actions(action)
    a = _real_array(action).astype(np.float64, copy=False)
    want = (n, dim) if batched else (dim,)
    if a.shape != want:
        raise ValueError(f"action has shape {a.shape}, expected {want}")
    # A few entries: Python's isfinite on a list beats two NumPy calls.
    finite = all(map(math.isfinite, a.ravel().tolist())) if a.size <= 12 else np.isfinite(a).all()
    if not finite:
        raise ValueError("action contains NaN or inf")
    a = np.minimum(np.maximum(a, -1.0), 1.0)
    return a.reshape(n, dim)


def _real_array(action: Any) -> np.ndarray:
    """``action`` as an array of real numbers: its own float dtype (up to float64), or float64.

    ``np.asarray(x, dtype=float64)`` alone would turn booleans into 0/1, drop the imaginary part
    of complex numbers and parse numeric strings: each a caller's bug, refused here instead.
    Float arrays are not converted (the single env reads them with ``tolist``, exactly).
    """
    try:
        a = np.asarray(action)
    except (TypeError, ValueError):
        raise ValueError(f"action must be numeric, got {type(action).__name__}") from None
    kind = a.dtype.kind
    if kind != "f" or a.itemsize > 8:
        if kind not in "fiu":
            raise ValueError(f"action must be numeric (real numbers: a float or int array), got dtype "
                             f"{a.dtype} ({type(action).__name__})")
        a = a.astype(np.float64)
    return a


def check_action_single(action: Any, dim: int = 3) -> list[float]:
    """:func:`check_action` for a single ``(dim,)`` action, returned as ``dim`` Python floats."""
    a = _real_array(action)
    if a.shape != (dim,):
        raise ValueError(f"action has shape {a.shape}, expected ({dim},)")
    vals = a.tolist()
    if not all(map(math.isfinite, vals)):
        raise ValueError("action contains NaN or inf")
    return [-1.0 if v < -1.0 else (1.0 if v > 1.0 else v) for v in vals]


def step(
    state: ChaseState, model: Model, action: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """Advance all N sub-envs by one step with a validated, clipped ``(N, act_dim)`` action.

    Returns:
        reward ``(N,)``, terminated ``(N,)``, truncated ``(N,)`` and the info arrays.
    """
    if model.numba:
        return _compiled().step(state, model, action)
    m, p = model, model.params
    ar, t = state.ar, state.t
    i_now = m.P + t
    if m.integrated:  # the whole track is stored
        prey_now = prey_next = state.prey[ar, i_now].T
    else:
        need = i_now + 1 >= state.prey_end
        if need.any():
            idx = np.flatnonzero(need)
            _fill_prey(state, m, idx, state.prey_end[idx], state.prey_block)
        prey_now = prey_next = state.prey[ar, (i_now + 1) % state.W].T
    fw = (state.fw_speed, state.fw_heading, state.fw_trig[:, 0], state.fw_trig[:, 1])
    wind = state.wind[ar, t].T if m.wind_on else None
    cols = action.T
    aim = cols[3:5] if m.gimbal else (0.0, 0.0)
    o = model_step.advance(NUMPY, p, t, state.ep_len, cols[:3], state.last_action.T, state.chaser_pos.T,
                           state.chaser_vel.T, fw, prey_now, prey_next, state.weave.T, wind, state.oov,
                           state.prey_action.T, state.gimbal.T, aim, state.heights.T)
    state.waypoint = np.stack(o.wp, -1)
    state.chaser_pos = np.stack(o.pos, -1)
    state.chaser_vel = np.stack(o.vel, -1)
    if m.fixed_wing:
        state.fw_speed, state.fw_heading = o.fw[0], o.fw[1]
        state.fw_trig = np.stack(o.fw[2:], -1)
    i_new = i_now + 1
    if m.integrated:
        state.prey[ar, i_new] = np.stack(o.prey, -1)
    t += 1
    state.in_fov_hist[ar, i_new % state.W] = o.visible
    state.last_action = action[:, :3]
    state.oov = o.oov
    _store_camera(state, m, o.bore, o.gim)
    valid = _deliver(state, m, t)
    fout = np.empty((state.n, N_INFO_FLOAT))
    bout = np.empty((state.n, N_INFO_BOOL), dtype=bool)
    _info_columns(fout, bout, o.pos, o.vel, o.prey, o.wp, o.r, o.d, t * m.dt, o.terms, o.reward, o.inside,
                  valid, o.terminated, o.truncated, state.camera_dir.T, o.clear, o.visible)
    return (fout[:, F["reward"]], bout[:, B["terminated"]], bout[:, B["truncated"]],
            observation.info_dict(fout, bout, reward.TERMS))


def _store_camera(state: ChaseState, m: Model, bore: tuple, gim: tuple) -> None:
    """Keep a step's boresight and gimbal state (the nadir boresight never moves)."""
    if m.cfg.camera != "nadir":
        for q in range(3):
            state.camera_dir[:, q] = bore[q]
    if m.gimbal:
        for q in range(4):
            state.gimbal[:, q] = gim[q]


def _info_columns(fout, bout, pos, vel, prey, wp, r, d, time, terms, rew, inside, valid, term, trunc, bore,
                  clear, visible) -> None:
    """Write a step's (or reset's) columns into the info blocks (``observation.INFO_FLOAT``)."""
    for name, cols in (("chaser_pos", pos), ("chaser_vel", vel), ("prey_pos", prey[:2]),
                       ("prey_vel", prey[2:]), ("waypoint", wp), ("reward_terms", terms),
                       ("camera_dir", bore)):
        for q, col in enumerate(cols):
            fout[:, F[name] + q] = col
    for name, col in (("fov_radius", r), ("distance", d), ("time", time), ("reward", rew)):
        fout[:, F[name]] = col
    for name, col in (("in_fov", inside), ("measurement_valid", valid), ("line_of_sight_clear", clear),
                      ("visible", visible), ("terminated", term), ("truncated", trunc)):
        bout[:, B[name]] = col


def _deliver(state: ChaseState, m: Model, t: np.ndarray) -> np.ndarray:
    """Deliver the measurement of step ``t`` (row ``t + H - 1``) for all sub-envs; its validity."""
    ar = state.ar
    j = model_step.sensing_row(m.params, t) - state.sense_start
    need = j >= state.block
    if need.any():
        idx = np.flatnonzero(need)
        _refill(state, m, idx, state.sense_start[idx] + j[idx])
        j[idx] = 0
    row = state.sense[:, ar, j]  # (6, N)
    jit = row[sensing.JIT].astype(np.int64)
    c = model_step.capture_index(m.params, t, jit)
    cs = c % state.W
    slot, valid = model_step.measurement(NUMPY, m.params, row[sensing.NOISE], row[sensing.DROP], jit,
                                         state.prey[ar, cs].T, state.in_fov_hist[ar, cs])
    state.head = h = (state.head - 1) % m.H
    for q, col in enumerate(slot):
        state.ring[h, q] = col
    state.ring[h + m.H] = state.ring[h]
    np.maximum(state.last_valid_c, np.where(valid, c, _NEVER), out=state.last_valid_c)
    return valid


def step_single(state: ChaseState, model: Model, action: list[float]) -> tuple[float, bool, bool, dict]:
    """:func:`step` for one sub-env (N = 1) on Python floats: the same ``core.step`` functions.

    ``action`` is the output of :func:`check_action_single`.

    Returns:
        reward, terminated, truncated (Python scalars) and the single env's info dict.
    """
    if model.numba:
        return _compiled().step_single(state, model, action)
    m, p = model, model.params
    t = int(state.t[0])
    i_now = m.P + t
    if m.integrated:
        prey_now = prey_next = state.prey[0, i_now].tolist()
    else:
        if i_now + 1 >= state.prey_end[0]:
            _fill_prey(state, m, state.ar, state.prey_end.copy(), state.prey_block)
        prey_now = prey_next = state.prey[0, (i_now + 1) % state.W].tolist()
    fw = (float(state.fw_speed[0]), float(state.fw_heading[0]), *state.fw_trig[0].tolist())
    wind = state.wind[0, t].tolist() if m.wind_on else None
    aim = action[3:5] if m.gimbal else (0.0, 0.0)
    heights = state.heights[0].tolist() if m.n_boxes else ()
    o = model_step.advance(SCALAR, p, t, int(state.ep_len[0]), action[:3], state.last_action[0].tolist(),
                           state.chaser_pos[0].tolist(), state.chaser_vel[0].tolist(), fw, prey_now,
                           prey_next, state.weave[0].tolist(), wind, int(state.oov[0]),
                           state.prey_action[0].tolist(),
                           state.gimbal[0].tolist() if m.gimbal else (0.0, 0.0, 0.0, 0.0), aim, heights)
    state.waypoint[0] = o.wp
    state.chaser_pos[0] = o.pos
    state.chaser_vel[0] = o.vel
    if m.fixed_wing:
        state.fw_speed[0], state.fw_heading[0], state.fw_trig[0, 0], state.fw_trig[0, 1] = o.fw
    t += 1
    i_new = i_now + 1
    if m.integrated:
        state.prey[0, i_new] = o.prey
    state.t[0] = t
    state.in_fov_hist[0, i_new % state.W] = o.visible
    state.last_action[0] = action[:3]
    state.oov[0] = o.oov
    if m.cfg.camera != "nadir":
        state.camera_dir[0] = o.bore
    if m.gimbal:
        state.gimbal[0] = o.gim
    valid = _deliver_single(state, m, t)
    f = [0.0] * N_INFO_FLOAT
    for name, cols in (("chaser_pos", o.pos), ("chaser_vel", o.vel), ("prey_pos", o.prey),
                       ("waypoint", o.wp), ("reward_terms", o.terms), ("camera_dir", o.bore)):
        f[F[name] : F[name] + len(cols)] = cols  # prey_pos and prey_vel are adjacent
    f[F["fov_radius"]], f[F["distance"]], f[F["time"]] = o.r, o.d, t * m.dt
    b = [o.inside, valid, bool(o.clear), o.visible]
    return o.reward, o.terminated, o.truncated, observation.info_single(f, b, reward.TERMS)


def _deliver_single(state: ChaseState, m: Model, t: int) -> bool:
    """:func:`_deliver` for N = 1 with Python scalars (the same functions)."""
    j = model_step.sensing_row(m.params, t) - int(state.sense_start[0])
    if j >= state.block:
        _refill(state, m, state.ar, state.sense_start + j)
        j = 0
    nx, ny, nvx, nvy, drop, jit = state.sense[:, 0, j].tolist()
    jit = int(jit)
    c = model_step.capture_index(m.params, t, jit)
    cs = c % state.W
    slot, valid = model_step.measurement(SCALAR, m.params, (nx, ny, nvx, nvy), drop, jit,
                                         state.prey[0, cs].tolist(), bool(state.in_fov_hist[0, cs]))
    state.head = h = (state.head - 1) % m.H
    state.ring[h, :, 0] = state.ring[h + m.H, :, 0] = slot
    if valid and c > state.last_valid_c[0]:
        state.last_valid_c[0] = c
    return valid


def reset_info(state: ChaseState, model: Model, idx: np.ndarray | None = None) -> dict:
    """Info arrays right after reset (same keys as ``step``; reward terms are zero)."""
    if model.numba:
        return _compiled().reset_info(state, model, idx)
    m = model
    ar = state.ar if idx is None else idx
    prey = state.prey[ar, (m.P + state.t[ar]) % state.W].T
    cpos = state.chaser_pos[ar].T
    bore = state.camera_dir[ar].T
    d, r, inside, clear, visible = sight_cols(NUMPY, m.params, bore, cpos[0], cpos[1], cpos[2], prey[0],
                                              prey[1], state.heights[ar].T)
    fout = np.empty((len(ar), N_INFO_FLOAT))
    bout = np.empty((len(ar), N_INFO_BOOL), dtype=bool)
    zeros = (0.0,) * len(reward.TERMS)
    valid = state.ring[state.head, observation.MEAS_VALID, ar] > 0
    _info_columns(fout, bout, cpos, state.chaser_vel[ar].T, prey, state.waypoint[ar].T, r, d,
                  state.t[ar] * m.dt, zeros, 0.0, inside, valid, False, False, bore, clear, visible)
    return observation.info_dict(fout, bout, reward.TERMS)
