"""The chase as batch-first state and functions: ``reset`` a subset of sub-envs, ``step`` all.

Both :class:`uav_chase_env.envs.UAVChaseEnv` (N = 1) and
:class:`uav_chase_env.envs.UAVChaseVectorEnv` (any N) call exactly these functions, so the
physics, sensing, reward and termination are written once.

Timeline of one sub-env. ``t`` counts steps since reset. The prey track is stored from
``n_preroll`` samples before t = 0 (index ``P + t`` is time t), so the first observation already
holds H delayed measurements. The measurement delivered at step ``s`` was captured at step
``s - n - jitter``. Within ``step``: the action becomes a waypoint, the prey moves (the evasive
prey reacts to the chaser's current position), the chaser moves, ``t`` advances, the FOV is
evaluated on the new true state, the measurement of step ``t`` is delivered, and the reward and
episode end are computed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import chaser, observation, reward, rng, scenarios, sensing
from uav_chase_env.core.rng import Stream

_NEVER = -(10**9)


class Model:
    """Everything derived from a config once: sizes, constants, observation bounds."""

    def __init__(self, cfg: ChaseConfig) -> None:
        self.cfg = cfg
        self.cp = chaser.ChaserParams(cfg)
        self.dt = cfg.dt
        self.H = cfg.history_len
        self.K = cfg.n_steps
        self.n = cfg.n_delay
        self.P = cfg.n_preroll
        # One spare sample/row beyond the horizon: a vector env steps a finished sub-env once
        # (its result is discarded) before resetting it, which keeps the hot path mask-free.
        self.L = self.P + self.K + 3  # prey samples per episode
        self.R = self.K + self.H + 1  # delivery rows per episode
        self.fixed_wing = cfg.airframe == "fixed_wing"
        self.evasive = cfg.scenario == "evasive"
        self.tan = cfg.tan_half_fov
        self.alt_band = cfg.alt_max - cfg.alt_min
        self.weights = dict(cfg.reward_weights)
        self.obs_low, self.obs_high = observation.obs_bounds(cfg)
        self.obs_dim = self.obs_low.shape[0]
        self.slot_age_step = (np.arange(self.H) * cfg.dt)[None, :]  # ages grow by dt per slot
        self.hist_order = np.arange(self.H - 1, -1, -1)  # newest first
        self.wind_on = cfg.wind_speed > 0 or cfg.gust_std > 0


class ChaseState:
    """Arrays of N sub-envs (leading axis). Plain attributes so copy/pickle are trivial."""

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
        self.prey_pos = np.zeros((n, m.L, 2))
        self.prey_vel = np.zeros((n, m.L, 2))
        self.in_fov_hist = np.ones((n, m.L), dtype=bool)
        self.meas = np.zeros((n, m.R, 4))
        self.meas_valid = np.zeros((n, m.R), dtype=bool)
        self.drop = np.zeros((n, m.R), dtype=bool)
        self.jit = np.zeros((n, m.R), dtype=np.int64)
        self.base_age = np.zeros((n, m.R))
        self.last_valid_c = np.full(n, _NEVER, dtype=np.int64)
        self.last_action = np.zeros((n, 3))
        self.waypoint = np.zeros((n, 3))
        self.oov = np.zeros(n, dtype=np.int64)
        self.weave = np.zeros((n, 2))
        self.wind = np.zeros((n, m.K + 1, 2)) if m.wind_on else None
        self.ar = np.arange(n)

    def nbytes(self) -> int:
        """Bytes held by the state arrays."""
        return sum(v.nbytes for v in vars(self).values() if isinstance(v, np.ndarray))


# --------------------------------------------------------------------------- reset
def reset(
    state: ChaseState, model: Model, idx: np.ndarray, keys: np.ndarray, track: np.ndarray | None
) -> None:
    """Start new episodes for sub-envs ``idx`` with episode keys ``keys`` (both ``(M,)``).

    ``track`` is a validated replay track (same for all of them) or ``None`` for the scenario.
    """
    cfg, m = model.cfg, model
    k = keys.shape[0]
    state.key[idx] = keys
    state.t[idx] = 0

    # Prey.
    if track is not None:
        pos = np.broadcast_to(scenarios.replay_positions(track, m.P, m.L, m.dt), (k, m.L, 2))
        state.ep_len[idx] = min(m.K, track.shape[0] - 1)
    elif cfg.scenario == "replay":
        raise ValueError(
            "scenario 'replay' needs a prey_trajectory: pass prey_trajectory=... to the env or "
            "reset(options={'prey_trajectory': ...})"
        )
    elif m.evasive:
        v0, weave = scenarios.evasive_init(keys, cfg.scenario_options)
        state.weave[idx] = weave
        steps = np.arange(m.L) - m.P
        pos = v0[:, None, :] * (np.minimum(steps, 0) * m.dt)[None, :, None]
        state.ep_len[idx] = m.K
    else:
        pos = scenarios.exogenous_tracks(cfg.scenario, keys, m.L, m.dt, cfg.scenario_options)
        state.ep_len[idx] = m.K
    state.prey_pos[idx] = pos
    if m.evasive and track is None:
        state.prey_vel[idx] = v0[:, None, :]
    else:
        state.prey_vel[idx] = scenarios.velocities_from_positions(state.prey_pos[idx], m.dt)

    # Chaser: above the prey at alt_start, matching its velocity, optionally perturbed.
    p0 = state.prey_pos[idx, m.P]
    v_p = state.prey_vel[idx, m.P]
    u = rng.uniform(keys, Stream.INIT, (4,))
    rad = cfg.init_offset * np.sqrt(u[:, 0])
    ang = 2 * math.pi * u[:, 1]
    cpos = np.empty((k, 3))
    cpos[:, 0] = p0[:, 0] + rad * np.cos(ang)
    cpos[:, 1] = p0[:, 1] + rad * np.sin(ang)
    cpos[:, 2] = cfg.alt_start
    sp = np.hypot(v_p[:, 0], v_p[:, 1])
    head = np.arctan2(v_p[:, 1], v_p[:, 0]) + math.radians(cfg.init_heading_range) * (2 * u[:, 2] - 1)
    speed = sp + cfg.init_speed_range * (2 * u[:, 3] - 1)
    speed = np.clip(speed, cfg.speed_min, cfg.speed_max)
    state.chaser_pos[idx] = cpos
    state.fw_speed[idx] = speed
    state.fw_heading[idx] = head
    state.chaser_vel[idx] = chaser.fixed_wing_velocity(speed, head, np.zeros(k))

    # FOV history: the pre-roll counts as in view (the track is handed over established).
    state.in_fov_hist[idx] = True
    d, r, inside = reward.fov_geometry(cpos, p0, m.tan)
    state.in_fov_hist[idx, m.P] = inside
    state.oov[idx] = np.where(inside, 0, 1)

    # Sensing plan, then deliver the H pre-roll measurements.
    draws = sensing.draw_sensing(keys, m.R, cfg)
    state.meas[idx] = draws["noise"]
    state.drop[idx] = draws["drop"]
    state.jit[idx] = draws["jit"]
    state.base_age[idx] = (m.n + draws["jit"]) * m.dt
    state.last_valid_c[idx] = _NEVER
    rows = np.broadcast_to(np.arange(m.H), (k, m.H))
    _deliver(state, model, idx[:, None], rows)

    # Hold-position action as the "previous" action (smoothness term at the first step).
    hold = np.concatenate([cpos[:, :2], np.full((k, 1), cfg.alt_start)], 1)
    state.waypoint[idx] = hold
    state.last_action[idx] = chaser.waypoint_to_action(hold, cpos[:, :2], m.cp)

    if m.wind_on:
        state.wind[idx] = _draw_wind(keys, model)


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


def _deliver(state: ChaseState, model: Model, idx: np.ndarray, rows: np.ndarray) -> None:
    """Deliver measurement rows ``rows`` for sub-envs ``idx`` (broadcastable index arrays).

    Adds the true delayed prey state to the pre-drawn noise, sets validity and advances the
    newest-valid capture index.
    """
    m = model
    c = m.P + rows - (m.H - 1) - m.n - state.jit[idx, rows]  # capture index into the track
    state.meas[idx, rows, :2] += state.prey_pos[idx, c]
    state.meas[idx, rows, 2:] += state.prey_vel[idx, c]
    valid = ~state.drop[idx, rows]
    if m.cfg.fov_gated:
        valid &= state.in_fov_hist[idx, c]
    state.meas_valid[idx, rows] = valid
    newest = np.where(valid, c, _NEVER).max(axis=-1) if c.ndim > 1 else np.where(valid, c, _NEVER)
    flat_idx = idx[:, 0] if idx.ndim > 1 else idx
    state.last_valid_c[flat_idx] = np.maximum(state.last_valid_c[flat_idx], newest)


# --------------------------------------------------------------------------- observation
def observe(state: ChaseState, model: Model, out: np.ndarray | None = None) -> np.ndarray:
    """Observations ``(N, D)`` float32 of the current state (see ``observation``)."""
    m = model
    n = state.n
    if out is None:
        out = np.empty((n, m.obs_dim), dtype=np.float32)
    rows = state.t[:, None] + m.hist_order[None, :]  # (N, H) newest first
    ar = state.ar[:, None]
    meas = state.meas[ar, rows]  # (N, H, 4)
    valid = state.meas_valid[ar, rows]
    slots = out[:, observation.N_OWN:].reshape(n, m.H, observation.SLOT)
    vf = valid.astype(np.float64)
    slots[..., 0] = (meas[..., 0] - state.chaser_pos[:, None, 0]) * vf
    slots[..., 1] = (meas[..., 1] - state.chaser_pos[:, None, 1]) * vf
    slots[..., 2] = meas[..., 2] * vf
    slots[..., 3] = meas[..., 3] * vf
    slots[..., 4] = vf
    slots[..., 5] = state.base_age[ar, rows] + m.slot_age_step
    out[:, 0:3] = state.chaser_vel
    out[:, 3] = state.chaser_pos[:, 2]
    out[:, 4:7] = state.last_action
    out[:, 7] = (m.P + state.t - state.last_valid_c) * m.dt
    np.minimum(out, m.obs_high, out=out)
    np.maximum(out, m.obs_low, out=out)
    return out


# --------------------------------------------------------------------------- step
def check_action(action: Any, n: int, batched: bool) -> np.ndarray:
    """Validate an action (``(3,)`` or ``(N, 3)``) before any state changes; clip to [-1, 1]."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action must be numeric, got {type(action).__name__}") from None
    want = (n, 3) if batched else (3,)
    if a.shape != want:
        raise ValueError(f"action has shape {a.shape}, expected {want}")
    if not np.isfinite(a).all():
        raise ValueError("action contains NaN or inf")
    a = np.minimum(np.maximum(a, -1.0), 1.0)
    return a.reshape(n, 3)


def step(state: ChaseState, model: Model, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """Advance all N sub-envs by one step with a validated, clipped ``(N, 3)`` action.

    Returns:
        reward ``(N,)``, terminated ``(N,)``, truncated ``(N,)`` and the info arrays.
    """
    m, cfg = model, model.cfg
    ar, t = state.ar, state.t
    wp = chaser.action_to_waypoint(action, state.chaser_pos[:, :2], m.cp)
    state.waypoint = wp

    i_now = m.P + t
    if m.evasive:
        ppos = state.prey_pos[ar, i_now]
        pvel = state.prey_vel[ar, i_now]
        acc = scenarios.evasive_accel(
            ppos, pvel, state.chaser_pos[:, :2], t * m.dt, state.weave, cfg.scenario_options
        )
        nvel = pvel + m.dt * acc
        sp = np.hypot(nvel[:, 0], nvel[:, 1])
        vmax = cfg.scenario_options["v_max"]
        nvel *= np.where(sp > vmax, vmax / np.maximum(sp, 1e-12), 1.0)[:, None]
        state.prey_pos[ar, i_now + 1] = ppos + m.dt * pvel
        state.prey_vel[ar, i_now + 1] = nvel

    wind = state.wind[ar, t] if m.wind_on else None
    if m.fixed_wing:
        pos, spd, head, vz = chaser.fixed_wing_step(
            state.chaser_pos, state.fw_speed, state.fw_heading, state.chaser_vel[:, 2], wp, wind, m.cp
        )
        state.fw_speed, state.fw_heading = spd, head
        state.chaser_vel = chaser.fixed_wing_velocity(spd, head, vz)
        state.chaser_pos = pos
    else:
        state.chaser_pos, state.chaser_vel = chaser.hover_step(
            state.chaser_pos, state.chaser_vel, wp, wind, m.cp
        )

    t += 1
    i_now = i_now + 1
    prey_pos = state.prey_pos[ar, i_now]
    d, r, inside = reward.fov_geometry(state.chaser_pos, prey_pos, m.tan)
    state.in_fov_hist[ar, i_now] = inside
    _deliver(state, model, ar, t + (m.H - 1))

    terms = reward.reward_terms(
        d, r, inside, state.chaser_pos[:, 2], action, state.last_action, cfg.alt_min, m.alt_band
    )
    rew = reward.combine(terms, m.weights)
    state.last_action = action
    state.oov = np.where(inside, 0, state.oov + 1)
    terminated = state.oov >= cfg.n_lost
    truncated = t >= state.ep_len
    info = {
        "chaser_pos": state.chaser_pos,
        "chaser_vel": state.chaser_vel,
        "prey_pos": prey_pos,
        "prey_vel": state.prey_vel[ar, i_now],
        "in_fov": inside,
        "fov_radius": r,
        "distance": d,
        "measurement_valid": state.meas_valid[ar, t + (m.H - 1)],
        "waypoint": wp,
        "time": t * m.dt,
        "reward_terms": terms,
    }
    return rew, terminated, truncated, info


def reset_info(state: ChaseState, model: Model, idx: np.ndarray | None = None) -> dict:
    """Info arrays right after reset (same keys as ``step``; reward terms are zero)."""
    m = model
    ar = state.ar if idx is None else idx
    i_now = m.P + state.t[ar]
    prey_pos = state.prey_pos[ar, i_now]
    cpos = state.chaser_pos[ar]
    d, r, inside = reward.fov_geometry(cpos, prey_pos, m.tan)
    zeros = np.zeros(len(ar))
    return {
        "chaser_pos": cpos,
        "chaser_vel": state.chaser_vel[ar],
        "prey_pos": prey_pos,
        "prey_vel": state.prey_vel[ar, i_now],
        "in_fov": inside,
        "fov_radius": r,
        "distance": d,
        "measurement_valid": state.meas_valid[ar, state.t[ar] + (m.H - 1)],
        "waypoint": state.waypoint[ar],
        "time": state.t[ar] * m.dt,
        "reward_terms": {name: zeros.copy() for name in reward.TERMS},
    }
