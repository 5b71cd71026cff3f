"""``core.sim``'s reset, step and observation as compiled loops over sub-envs.

The state is the same :class:`uav_chase_env.core.sim.ChaseState` (the same arrays; with this
backend the measurement ring and the sensing block are sub-env major, the ring is a plain ring
of H slots, the prey ring a power of two long and a prey block fills the rest of it, the paper
route's leg table is stored leg by leg (``routes.route_tuple``), and sensing blocks are
``sim.COMPILED_BLOCK`` rows), so pickling, copying, ``full_track`` and the renderer do not care
which backend stepped it. The kernels follow ``core.sim`` line by line (its docstring has the
timeline of a step); what each sub-env does is independent of the others, so a loop over
sub-envs computes exactly what NumPy's column arithmetic does, one sub-env at a time. The
chaser dynamics, FOV geometry, reward terms and evasive prey are the column functions of
``core.chaser``, ``core.reward`` and ``core.scenarios`` compiled with :mod:`.ops` as their
namespace: written once.

Beyond ``core.sim``, the step kernel also writes the observation of every sub-env (while its
data are in cache) into a new ``state.obs_buf``, and the reset kernel writes the reset
sub-envs' observations there. ``observe`` hands that buffer out once without a copy (a copy
afterwards); a reset after the hand-out first copies it, so an array given to the caller is
never written again. For the vector env's next-step autoreset the step kernel resets the
sub-envs whose episodes ended at the last step instead of stepping them
(:func:`step_autoreset`): one compiled call per step, with the resets spread over the threads
with the steps.
"""

from __future__ import annotations

import math
import types
import typing
from typing import NamedTuple

import numba
import numpy as np

from uav_chase_env.core import chaser, reward, scenarios
from uav_chase_env.core import sim as ref
from uav_chase_env.core.numba_kernels import PARALLEL_MIN_ENVS, ops, routes, simd, trig
from uav_chase_env.core.numba_kernels.rng import episode_key, stream_salt, uniform_at
from uav_chase_env.core.numba_kernels.sensing import draw_rows_one, plan_arrays
from uav_chase_env.core.rng import Stream


def _jit(func, **callees):
    """Compile a column function as it is written; the column functions it calls (``callees``,
    by their global names) are replaced by their compiled versions."""
    scope = dict(func.__globals__, **callees)
    clone = types.FunctionType(func.__code__, scope, func.__name__, func.__defaults__, func.__closure__)
    clone.__qualname__, clone.__module__ = func.__qualname__, func.__module__
    return numba.njit(cache=True)(clone)


_band = _jit(chaser._band)
_hover_cols = _jit(chaser.hover_cols, _band=_band)
_fixed_wing_cols = _jit(chaser.fixed_wing_cols, _band=_band)
_fw_velocity_cols = _jit(chaser.fixed_wing_velocity_cols)
_fov_cols = _jit(reward.fov_cols)
_term_values_cols = _jit(reward.term_values_cols)
_evasive_accel_cols = _jit(scenarios.evasive_accel_cols)
_evasive_prey_cols = _jit(scenarios.evasive_prey_cols, evasive_accel_cols=_evasive_accel_cols)

_NEVER = ref._NEVER
_SALT_INIT = stream_salt(Stream.INIT)
_SALT_ROUTE = stream_salt(Stream.ROUTE)
_TWO_PI = 2 * math.pi

#: Columns of the float info block written by the step kernel (one allocation per step).
F_POS, F_VEL, F_PREY, F_WP, F_R, F_D, F_TIME, F_TERMS, F_REW = 0, 3, 6, 10, 13, 14, 15, 16, 20
N_FLOAT = 21
#: Columns of the bool info block.
B_FOV, B_VALID, B_TERM, B_TRUNC = 0, 1, 2, 3
N_BOOL = 4

#: Sub-envs per iteration of the kernels' (threaded) outer loop: each chunk unpacks the
#: constants and allocates its scratch once. Small enough that PARALLEL_MIN_ENVS sub-envs and
#: PARALLEL_MIN_RESETS resets still make several chunks per thread.
STEP_CHUNK = 32
RESET_CHUNK = 4


class ChaserTuple(NamedTuple):
    """``core.chaser.ChaserParams`` as a NamedTuple, which Numba reads by attribute."""

    dt: float
    k_pos: float
    inv_tau_v: float
    inv_tau_x: float
    inv_tau_psi: float
    a_max: float
    v_min: float
    v_max: float
    climb_max: float
    z_lo: float
    z_hi: float
    max_offset: float
    half_band: float
    mid_band: float


class Consts(NamedTuple):
    """The model's scalars the kernels read (one immutable argument)."""

    dt: float
    H: int
    n: int
    P: int
    K: int
    L: int
    W: int
    block: int
    prey_block: int
    fixed_wing: bool
    evasive: bool
    gated: bool
    wind_on: bool
    tan: float
    alt_min: float
    alt_band: float
    alt_start: float
    n_lost: float
    w_in_view: float
    w_fov_cost: float
    w_altitude: float
    w_smoothness: float
    init_offset: float
    init_heading: float
    init_speed: float
    speed_min: float
    speed_max: float
    code: int
    n_route: int


#: Which fields of Consts are floats (the rest are integers or flags), in field order.
_FLOAT_FIELDS = tuple(f for f, t in typing.get_type_hints(Consts).items() if t is float)
_INT_FIELDS = tuple(f for f, t in typing.get_type_hints(Consts).items() if t is not float)


@numba.njit(cache=True)
def _unpack(cf, ci):
    """The chaser parameters, the model's constants and the evasive prey's parameters from the
    two constant arrays (arrays cross into compiled code far cheaper than NamedTuples)."""
    p = ChaserTuple(cf[0], cf[1], cf[2], cf[3], cf[4], cf[5], cf[6], cf[7], cf[8], cf[9], cf[10],
                    cf[11], cf[12], cf[13])
    c = Consts(cf[14], ci[0], ci[1], ci[2], ci[3], ci[4], ci[5], ci[6], ci[7], ci[8] != 0,
               ci[9] != 0, ci[10] != 0, ci[11] != 0, cf[15], cf[16], cf[17], cf[18], cf[19], cf[20],
               cf[21], cf[22], cf[23], cf[24], cf[25], cf[26], cf[27], cf[28], ci[12], ci[13])
    return p, c, (cf[29], cf[30], cf[31], cf[32], cf[33])


class Compiled:
    """Everything the kernels need from a model, built once per (model, state size)."""

    def __init__(self, model, state) -> None:
        cfg = model.cfg
        p = ChaserTuple(*(getattr(model.cp, s) for s in ChaserTuple._fields))
        w = model.weights
        self.c = c = Consts(
            dt=model.dt, H=model.H, n=model.n, P=model.P, K=model.K, L=model.L, W=state.W,
            block=state.block, prey_block=state.prey_block, fixed_wing=model.fixed_wing,
            evasive=model.evasive, gated=model.gated, wind_on=model.wind_on, tan=model.tan,
            alt_min=cfg.alt_min, alt_band=model.alt_band, alt_start=cfg.alt_start,
            n_lost=float(model.n_lost), w_in_view=w["in_view"], w_fov_cost=w["fov_cost"],
            w_altitude=w["altitude"], w_smoothness=w["smoothness"], init_offset=cfg.init_offset,
            init_heading=math.radians(cfg.init_heading_range), init_speed=cfg.init_speed_range,
            speed_min=cfg.speed_min, speed_max=cfg.speed_max,
            code=routes.scenario_code(cfg.scenario), n_route=model.L,
        )
        evasive = model.evasive_prm if model.evasive else (0.0,) * 5
        self.cf = np.array(list(p) + [getattr(c, f) for f in _FLOAT_FIELDS] + list(evasive), dtype=np.float64)
        self.ci = np.array([getattr(c, f) for f in _INT_FIELDS], dtype=np.int64)
        self.plan = plan_arrays(model.plan)
        opt = cfg.scenario_options
        if cfg.scenario in routes.SCENARIO_CODE:
            self.sopt = routes.pack_options(cfg.scenario, opt)
        elif model.evasive:  # what the reset kernel reads of the evasive prey's options
            self.sopt = np.array([float(opt["heading_random"]), opt["cruise_speed"]])
        else:
            self.sopt = np.zeros(1)
        self.no_wind = np.zeros((1, 1, 2))
        self.threads = cfg.threads
        self._route_key: object = ()
        self._route: tuple = ()

    def route(self, state) -> tuple:
        """``routes.route_tuple`` of the state's route arrays (rebuilt when they change)."""
        if self._route_key is not state.route:
            self._route_key = state.route
            self._route = routes.route_tuple({} if state.route is None else state.route)
        return self._route


def compiled(model, state) -> Compiled:
    """The state's :class:`Compiled`, built on first use (never pickled: see ``ChaseState``)."""
    c = getattr(state, "_compiled", None)
    if c is None:
        c = state._compiled = Compiled(model, state)
    return c


def _tables(state) -> np.ndarray:
    """The replay tables as one ``(T, L, 4)`` array (a dummy if none)."""
    tabs = [t for t in state.replay_tables if t is not None]
    if not tabs:
        return _NO_TABLES
    out = np.zeros((len(state.replay_tables),) + tabs[0].shape)
    for i, t in enumerate(state.replay_tables):
        if t is not None:
            out[i] = t
    return out


@numba.njit(inline="always", cache=True)
def _wrap(k, W):
    """``k % W`` for ``k >= 0``; a mask when W is a power of two (integer division is slow)."""
    return k & (W - 1) if (W & (W - 1)) == 0 else k % W


# --------------------------------------------------------------------------- prey samples
@numba.njit(cache=True)
def _fill_prey_one(i, k, first, count, prey, prey_end, replay_id, tables, R, sopt, c, scratch):
    """``sim._fill_prey`` for sub-env ``i`` (episode key ``k``): samples ``first .. first +
    count - 1`` (``scratch``: at least ``count + 1`` rows of 2)."""
    W, L, dt = c.W, c.L, c.dt
    rep = replay_id[i]
    if rep >= 0:
        tab = tables[rep]
        for j in range(count):
            k = first + j
            kk = min(k, L - 1)
            for q in range(4):
                prey[i, _wrap(k, W), q] = tab[kk, q]
    else:
        routes.positions_one(c.code, k, R, i, first, count + 1, sopt, c.n_route, dt, scratch)
        pvx = pvy = 0.0
        for j in range(count):
            k = first + j
            x0, y0 = scratch[j, 0], scratch[j, 1]
            vx = (scratch[j + 1, 0] - x0) / dt
            vy = (scratch[j + 1, 1] - y0) / dt
            if k == L - 1 and j > 0:  # the last sample repeats the velocity before it
                vx, vy = pvx, pvy
            s = _wrap(k, W)
            prey[i, s, 0] = x0
            prey[i, s, 1] = y0
            prey[i, s, 2] = vx
            prey[i, s, 3] = vy
            pvx, pvy = vx, vy
    prey_end[i] = first + count


# --------------------------------------------------------------------------- observation
@numba.njit(cache=True)
def _observe_one(i, out, ring, head, chaser_pos, chaser_vel, last_action, t, last_valid_c,
                 low, high, c):
    """``sim.observe`` for sub-env ``i`` into ``out[i]`` (float64 arithmetic, clipped, cast).

    ``ops.clip`` is the reference's ``maximum(minimum(x, high), low)`` for ``low <= high``,
    NaN included.
    """
    H, dt = c.H, c.dt
    cx, cy = chaser_pos[i, 0], chaser_pos[i, 1]
    o = out[i]
    o[0] = ops.clip(chaser_vel[i, 0], low[0], high[0])
    o[1] = ops.clip(chaser_vel[i, 1], low[1], high[1])
    o[2] = ops.clip(chaser_vel[i, 2], low[2], high[2])
    o[3] = ops.clip(chaser_pos[i, 2], low[3], high[3])
    o[4] = ops.clip(last_action[i, 0], low[4], high[4])
    o[5] = ops.clip(last_action[i, 1], low[5], high[5])
    o[6] = ops.clip(last_action[i, 2], low[6], high[6])
    o[7] = ops.clip((c.P + t[i] - last_valid_c[i]) * dt, low[7], high[7])
    # Every slot has the same bounds (observation.obs_bounds).
    p_lo, p_hi, v_lo, v_hi, a_lo, a_hi = low[8], high[8], low[10], high[10], low[13], high[13]
    D, slot_len = out.shape[1], ring.shape[2]
    for s in range(H):
        hs = head + s
        slot = hs - H if hs >= H else hs
        valid = ring[i, slot, 4]
        e = 8 + 6 * s
        # (measured - chaser) * valid for positions, (measured - 0) * valid for velocities,
        # clipped: o[e + q] = ops.clip((r[q] - (cx, cy, 0, 0)[q]) * valid, lo, hi), four lanes at
        # once. The flag is 0 or 1, inside its bounds.
        simd.clip_slot4(ring, (i * ring.shape[1] + slot) * slot_len, out, i * D + e, cx, cy, valid,
                        p_lo, p_hi, v_lo, v_hi)
        o[e + 4] = valid
        o[e + 5] = ops.clip(ring[i, slot, 5] + s * dt, a_lo, a_hi)


# --------------------------------------------------------------------------- reset
@numba.njit(cache=True)
def _reset_info_row(i, row, fout, bout, chaser_pos, chaser_vel, prey, t, ring, head, waypoint, c):
    """``sim.reset_info`` of sub-env ``i`` into row ``row`` of the info blocks: the state right
    after a reset, zero reward terms, reward and flags."""
    s = _wrap(c.P + t[i], c.W)
    cx, cy, cz = chaser_pos[i, 0], chaser_pos[i, 1], chaser_pos[i, 2]
    d, r, inside = _fov_cols(ops, cx, cy, cz, prey[i, s, 0], prey[i, s, 1], c.tan)
    for q in range(3):
        fout[row, F_POS + q] = chaser_pos[i, q]
        fout[row, F_VEL + q] = chaser_vel[i, q]
        fout[row, F_WP + q] = waypoint[i, q]
    for q in range(4):
        fout[row, F_PREY + q] = prey[i, s, q]
        fout[row, F_TERMS + q] = 0.0
    fout[row, F_R] = r
    fout[row, F_D] = d
    fout[row, F_TIME] = t[i] * c.dt
    fout[row, F_REW] = 0.0
    bout[row, B_FOV] = inside
    bout[row, B_VALID] = ring[i, head, 4] > 0
    bout[row, B_TERM] = False
    bout[row, B_TRUNC] = False


@numba.njit(cache=True)
def _reset_info_kernel(idx, fout, bout, chaser_pos, chaser_vel, prey, t, ring, head, waypoint, cf, ci):
    _, c, _ = _unpack(cf, ci)
    for j in range(idx.shape[0]):
        _reset_info_row(idx[j], j, fout, bout, chaser_pos, chaser_vel, prey, t, ring, head, waypoint, c)


def _info_dict(fout: np.ndarray, bout: np.ndarray) -> dict:
    """The info dict of step (or reset) blocks: views of their columns."""
    return {
        "chaser_pos": fout[:, F_POS:F_POS + 3],
        "chaser_vel": fout[:, F_VEL:F_VEL + 3],
        "prey_pos": fout[:, F_PREY:F_PREY + 2],
        "prey_vel": fout[:, F_PREY + 2:F_PREY + 4],
        "in_fov": bout[:, B_FOV],
        "fov_radius": fout[:, F_R],
        "distance": fout[:, F_D],
        "measurement_valid": bout[:, B_VALID],
        "waypoint": fout[:, F_WP:F_WP + 3],
        "time": fout[:, F_TIME],
        "reward_terms": {name: fout[:, F_TERMS + q] for q, name in enumerate(reward.TERMS)},
    }


def reset_info(state, model, idx: np.ndarray | None = None) -> dict:
    """``sim.reset_info`` computed by the kernels (the same values the autoreset writes)."""
    cm = compiled(model, state)
    idx = state.ar if idx is None else np.ascontiguousarray(idx, dtype=np.int64)
    fout = np.empty((idx.shape[0], N_FLOAT))
    bout = np.empty((idx.shape[0], N_BOOL), dtype=np.bool_)
    _reset_info_kernel(idx, fout, bout, state.chaser_pos, state.chaser_vel, state.prey, state.t,
                       state.ring, state.head, state.waypoint, cm.cf, cm.ci)
    return _info_dict(fout, bout)


@numba.njit(cache=True)
def _reset_one(i, k, ep_len_new, replay_new, t, ep_len, key, chaser_pos, chaser_vel, fw_speed,
               fw_heading, fw_trig, prey, prey_end, in_fov_hist, replay_id, tables, R, ring, head,
               sense_start, drop_run, last_valid_c, last_action, waypoint, oov, weave, obs, low,
               high, p, c, sopt, plan, first_fill, prey_scratch, pre, noise_scratch):
    """``sim.reset`` of sub-env ``i`` with episode key ``k`` (``head``: the ring's head after
    the call; the scratch as the kernels allocate it per chunk: ``prey_scratch`` at least
    ``first_fill + 1`` rows, ``pre`` ``(1, H, 6)``, ``noise_scratch`` at least ``4 H``)."""
    salts, mul, add, scale, c_start, c_len, c_jit, d_prob, log_stay, n_jit = plan
    H, n, P, W, dt = c.H, c.n, c.P, c.W, c.dt
    key[i] = k
    t[i] = 0
    ep_len[i] = ep_len_new
    # Prey.
    if c.evasive:
        u0 = uniform_at(k, _SALT_ROUTE, 0)
        u1 = uniform_at(k, _SALT_ROUTE, 1)
        u2 = uniform_at(k, _SALT_ROUTE, 2)
        h = _TWO_PI * u0 if sopt[0] > 0.5 else 0.0
        v0x = sopt[1] * math.cos(h)
        v0y = sopt[1] * math.sin(h)
        weave[i, 0] = _TWO_PI * (0.05 + 0.15 * u1)
        weave[i, 1] = _TWO_PI * u2
        for s in range(c.L):
            tau = min(s - P, 0) * dt
            prey[i, s, 0] = v0x * tau
            prey[i, s, 1] = v0y * tau
            prey[i, s, 2] = v0x
            prey[i, s, 3] = v0y
        prey_end[i] = c.L
    else:
        replay_id[i] = replay_new
        if replay_new < 0:
            routes.params_one(c.code, k, i, R, sopt, c.n_route, dt)
        _fill_prey_one(i, k, 0, first_fill, prey, prey_end, replay_id, tables, R, sopt, c,
                       prey_scratch)
    s0 = P % W
    p0x, p0y, vpx, vpy = prey[i, s0, 0], prey[i, s0, 1], prey[i, s0, 2], prey[i, s0, 3]
    # Chaser: above the prey at alt_start, matching its velocity, optionally perturbed.
    u0 = uniform_at(k, _SALT_INIT, 0)
    u1 = uniform_at(k, _SALT_INIT, 1)
    u2 = uniform_at(k, _SALT_INIT, 2)
    u3 = uniform_at(k, _SALT_INIT, 3)
    rad = c.init_offset * math.sqrt(u0)
    ang = _TWO_PI * u1
    cx = p0x + rad * math.cos(ang)
    cy = p0y + rad * math.sin(ang)
    cz = c.alt_start
    sp = math.hypot(vpx, vpy)
    hd = math.atan2(vpy, vpx) + c.init_heading * (2 * u2 - 1)
    speed = ops.clip(sp + c.init_speed * (2 * u3 - 1), c.speed_min, c.speed_max)
    chaser_pos[i, 0], chaser_pos[i, 1], chaser_pos[i, 2] = cx, cy, cz
    fw_speed[i] = speed
    fw_heading[i] = hd
    sh, ch = trig.sincos(hd)
    vx, vy, vz = _fw_velocity_cols(ops, speed, hd, 0.0, ch, sh)
    chaser_vel[i, 0], chaser_vel[i, 1], chaser_vel[i, 2] = vx, vy, vz
    fw_trig[i, 0], fw_trig[i, 1] = ch, sh
    # FOV history: the pre-roll counts as in view.
    for s in range(W):
        in_fov_hist[i, s] = True
    d, r, inside = _fov_cols(ops, cx, cy, cz, p0x, p0y, c.tan)
    in_fov_hist[i, s0] = inside
    oov[i] = 0 if inside else 1
    # Sensing: draw and deliver the H pre-roll rows; the next row starts a fresh block.
    drop_run[i] = draw_rows_one(k, 0, H, -1, pre, 0, noise_scratch, salts, mul, add, scale,
                                c_start, c_len, c_jit, d_prob, log_stay, n_jit)
    sense_start[i] = H - c.block
    best = _NEVER
    for row in range(H):
        jit = np.int64(pre[0, row, 5])
        cap = P + row - (H - 1) - n - jit
        cs = _wrap(cap, W)
        valid = pre[0, row, 4] == 0.0
        if c.gated:
            valid = valid and in_fov_hist[i, cs]
        pos = (head + (H - 1 - row)) % H
        for q in range(4):
            ring[i, pos, q] = pre[0, row, q] + prey[i, cs, q]
        ring[i, pos, 4] = 1.0 if valid else 0.0
        ring[i, pos, 5] = (n + jit) * dt
        if valid and cap > best:
            best = cap
    last_valid_c[i] = best
    # Hold-position action as the "previous" action.
    waypoint[i, 0], waypoint[i, 1], waypoint[i, 2] = cx, cy, cz
    last_action[i, 0] = ops.clip((cx - cx) / p.max_offset, -1.0, 1.0)
    last_action[i, 1] = ops.clip((cy - cy) / p.max_offset, -1.0, 1.0)
    last_action[i, 2] = ops.clip((cz - p.mid_band) / p.half_band, -1.0, 1.0)
    _observe_one(i, obs, ring, head, chaser_pos, chaser_vel, last_action, t, last_valid_c,
                 low, high, c)


def _reset_kernel(idx, keys, ep_len_new, replay_new, t, ep_len, key, chaser_pos, chaser_vel,
                  fw_speed, fw_heading, fw_trig, prey, prey_end, in_fov_hist, replay_id, tables, R, ring,
                  head, sense_start, drop_run, last_valid_c, last_action, waypoint, oov, weave,
                  obs, low, high, cf, ci, sopt, plan, first_fill):
    """Reset sub-envs ``idx`` with episode keys ``keys``."""
    n_idx = idx.shape[0]
    for chunk in numba.prange((n_idx + RESET_CHUNK - 1) // RESET_CHUNK):  # independent: any thread
        # Per chunk, as in the step kernel: constants and scratch (prey samples, pre-roll rows
        # and their noise).
        p, c, _ = _unpack(cf, ci)
        prey_scratch = np.empty((first_fill + 1, 2))
        pre = np.empty((1, c.H, 6))
        noise_scratch = np.empty(4 * c.H)
        for j in range(chunk * RESET_CHUNK, min(n_idx, (chunk + 1) * RESET_CHUNK)):
            _reset_one(idx[j], keys[j], ep_len_new, replay_new, t, ep_len, key, chaser_pos, chaser_vel,
                       fw_speed, fw_heading, fw_trig, prey, prey_end, in_fov_hist, replay_id, tables, R,
                       ring, head, sense_start, drop_run, last_valid_c, last_action, waypoint, oov, weave,
                       obs, low, high, p, c, sopt, plan, first_fill, prey_scratch, pre, noise_scratch)


def _variants(kernel):
    """The kernel compiled serially and for Numba's thread pool (``prange`` runs serially in
    the first), under distinct names so that their cache entries do not collide."""
    out = {}
    for parallel in (False, True):
        clone = types.FunctionType(kernel.__code__, kernel.__globals__, kernel.__name__)
        clone.__qualname__ = kernel.__qualname__ + ("_parallel" if parallel else "_serial")
        clone.__module__ = kernel.__module__
        out[parallel] = numba.njit(cache=True, parallel=parallel)(clone)
    return out


_RESET = _variants(_reset_kernel)

#: A reset costs tens of steps of one sub-env, so a handful of them already pay for waking the
#: thread pool.
PARALLEL_MIN_RESETS = 16


def _pick(cm: Compiled, kernels: dict, n: int, min_n: int = PARALLEL_MIN_ENVS):
    """The serial or the threaded kernel for ``n`` sub-envs (setting the pool's width)."""
    if cm.threads > 1 and n >= min_n:
        want = min(cm.threads, numba.config.NUMBA_NUM_THREADS)
        if numba.get_num_threads() != want:  # (per calling thread; the call is not free)
            numba.set_num_threads(want)
        return kernels[True]
    return kernels[False]


def reset(state, model, idx: np.ndarray, keys: np.ndarray, track: np.ndarray | None) -> None:
    """``sim.reset`` through the compiled kernel (same arguments, same resulting state)."""
    _reset(state, model, np.ascontiguousarray(idx, dtype=np.int64),
           np.ascontiguousarray(keys, dtype=np.uint64), track)


_NO_KEYS = np.zeros(0, dtype=np.uint64)


def _reset(state, model, idx, keys, track) -> None:
    m = model
    cm = compiled(m, state)
    if track is None and m.cfg.scenario == "replay":
        raise ValueError(
            "scenario 'replay' needs a prey_trajectory: pass prey_trajectory=... to the env or "
            "reset(options={'prey_trajectory': ...})"
        )
    ep_len_new, replay_new = _episode_setup(state, m, track, None)
    _own_obs_buffer(state)
    _pick(cm, _RESET, idx.shape[0], PARALLEL_MIN_RESETS)(
        idx, keys, ep_len_new, replay_new, state.t, state.ep_len, state.key, state.chaser_pos,
        state.chaser_vel, state.fw_speed, state.fw_heading, state.fw_trig, state.prey, state.prey_end,
        state.in_fov_hist, state.replay_id, cm_tables(state), cm.route(state), state.ring, state.head,
        state.sense_start, state.drop_run, state.last_valid_c, state.last_action, state.waypoint,
        state.oov, state.weave, state.obs_buf, m.obs_low64[:, 0], m.obs_high64[:, 0], cm.cf, cm.ci,
        cm.sopt, cm.plan, state.first_fill,
    )
    if m.wind_on:
        keys_now = state.key[idx]
        state.wind[idx] = ref._draw_wind(keys_now, model)


def _episode_setup(state, m, track: np.ndarray | None, cap: int | None) -> tuple[int, int]:
    """What the sub-envs reset now share: their horizon (capped at ``cap``) and the replay
    table of ``track`` (-1 without one); the route arrays are allocated at the first reset."""
    replay_new = -1
    if m.lazy:
        if track is None:
            if state.route is None:
                params = scenarios.route_params(m.cfg.scenario, np.zeros(1, dtype=np.uint64), m.L, m.dt,
                                                m.cfg.scenario_options)
                state.route = {name: np.zeros((state.n,) + v.shape[1:], v.dtype)
                               for name, v in params.items()}  # cm.route() lays it out
                if m.cfg.scenario == "paper":  # legs are built as the episode reaches them
                    state.route["resume"] = np.zeros((state.n, routes.RESUME_LEN))
        else:
            replay_new = ref._replay_table(state, m, track)
    ep_len_new = m.K if track is None else min(m.K, track.shape[0] - 1)
    if cap is not None:
        ep_len_new = min(ep_len_new, int(cap))
    return ep_len_new, replay_new


def _own_obs_buffer(state) -> None:
    """Copy the observation buffer if it was handed out (before the kernels write into it)."""
    if state.obs_given:
        state.obs_buf = state.obs_buf.copy()
        state.obs_given = False


# --------------------------------------------------------------------------- step
def _step_kernel(action, t, ep_len, key, chaser_pos, chaser_vel, fw_speed, fw_heading, fw_trig, prey,
                 prey_end, in_fov_hist, replay_id, tables, R, ring, head, sense, sense_start,
                 drop_run, last_valid_c, last_action, waypoint, oov, weave, wind, obs, low, high,
                 fout, bout, cf, ci, sopt, plan, pending, base_keys, episode, ep_len_new, replay_new,
                 first_fill, done):
    """Step every sub-env; or, where ``pending`` (if not empty) is set, reset it instead as
    ``_reset_kernel``'s next-step autoreset does (advance its episode counter, derive its key,
    write its reset info). ``done``: terminated or truncated, per sub-env."""
    salts, mul, add, scale, c_start, c_len, c_jit, d_prob, log_stay, n_jit = plan
    h_new = (head - 1) % ci[0]
    n_env = t.shape[0]
    autoreset = pending.shape[0] > 0
    for chunk in numba.prange((n_env + STEP_CHUNK - 1) // STEP_CHUNK):  # independent: any thread
        # Per chunk: the constants (a NamedTuple cannot enter a threaded loop from outside it)
        # and the scratch of a prey block and of a sensing block's noise (an allocation per
        # sub-env would cost as much as the block's arithmetic; numba.get_thread_id() breaks
        # when the kernel is cached).
        p, c, evasive_prm = _unpack(cf, ci)
        prey_scratch = np.empty((max(c.prey_block, first_fill) + 1, 2))
        noise_scratch = np.empty(4 * max(c.block, c.H))
        pre = np.empty((1, c.H, 6))
        H, n, P, W, dt = c.H, c.n, c.P, c.W, c.dt
        for i in range(chunk * STEP_CHUNK, min(n_env, (chunk + 1) * STEP_CHUNK)):
            if autoreset and pending[i]:
                episode[i] += np.uint64(1)
                _reset_one(i, episode_key(base_keys[i], episode[i]), ep_len_new, replay_new, t, ep_len,
                           key, chaser_pos, chaser_vel, fw_speed, fw_heading, fw_trig, prey, prey_end,
                           in_fov_hist, replay_id, tables, R, ring, h_new, sense_start, drop_run,
                           last_valid_c, last_action, waypoint, oov, weave, obs, low, high, p, c, sopt,
                           plan, first_fill, prey_scratch, pre, noise_scratch)
                _reset_info_row(i, i, fout, bout, chaser_pos, chaser_vel, prey, t, ring, h_new,
                                waypoint, c)
                done[i] = False
                continue
            ti = t[i]
            i_now = P + ti
            a0, a1, a2 = action[i, 0], action[i, 1], action[i, 2]
            cx, cy, cz = chaser_pos[i, 0], chaser_pos[i, 1], chaser_pos[i, 2]
            wx = cx + p.max_offset * a0
            wy = cy + p.max_offset * a1
            wz = p.mid_band + p.half_band * a2
            # Prey after the step.
            if c.evasive:
                s = _wrap(i_now, W)
                qx, qy, qvx, qvy = _evasive_prey_cols(ops, prey[i, s, 0], prey[i, s, 1], prey[i, s, 2],
                                                     prey[i, s, 3], cx, cy, ti * dt, weave[i, 0],
                                                     weave[i, 1], dt, evasive_prm)
            else:
                if i_now + 1 >= prey_end[i]:
                    _fill_prey_one(i, key[i], prey_end[i], c.prey_block, prey, prey_end, replay_id,
                                   tables, R, sopt, c, prey_scratch)
                s = _wrap(i_now + 1, W)
                qx, qy, qvx, qvy = prey[i, s, 0], prey[i, s, 1], prey[i, s, 2], prey[i, s, 3]
            # Chaser.
            if c.fixed_wing:
                # cos/sin of the heading were computed for the velocity at the step before (or at
                # reset): the same values fixed_wing_cols would compute.
                ch, sh = fw_trig[i, 0], fw_trig[i, 1]
                if c.wind_on:
                    npx, npy, npz, spd, hd, nvz = _fixed_wing_cols(
                        ops, p, cx, cy, cz, fw_speed[i], fw_heading[i], chaser_vel[i, 2], wx, wy, wz,
                        wind[i, ti, 0], wind[i, ti, 1], ch, sh)
                else:
                    npx, npy, npz, spd, hd, nvz = _fixed_wing_cols(
                        ops, p, cx, cy, cz, fw_speed[i], fw_heading[i], chaser_vel[i, 2], wx, wy, wz,
                        None, None, ch, sh)
                sh, ch = trig.sincos(hd)  # (within 2 ulp of libm, no calls: tests/test_numba_trig.py)
                nvx, nvy, nvz = _fw_velocity_cols(ops, spd, hd, nvz, ch, sh)
                fw_speed[i] = spd
                fw_heading[i] = hd
                fw_trig[i, 0], fw_trig[i, 1] = ch, sh
            else:
                if c.wind_on:
                    npx, npy, npz, nvx, nvy, nvz = _hover_cols(
                        ops, p, cx, cy, cz, chaser_vel[i, 0], chaser_vel[i, 1], chaser_vel[i, 2], wx, wy,
                        wz, wind[i, ti, 0], wind[i, ti, 1])
                else:
                    npx, npy, npz, nvx, nvy, nvz = _hover_cols(
                        ops, p, cx, cy, cz, chaser_vel[i, 0], chaser_vel[i, 1], chaser_vel[i, 2], wx, wy,
                        wz)
            ti += 1
            d, r, inside = _fov_cols(ops, npx, npy, npz, qx, qy, c.tan)
            terms = _term_values_cols(ops, d, r, inside, npz, (a0, a1, a2),
                                      (last_action[i, 0], last_action[i, 1], last_action[i, 2]),
                                      c.alt_min, c.alt_band)
            # reward.combine: the non-zero weights' terms summed in TERMS order.
            total = 0.0
            used = False
            ws = (c.w_in_view, c.w_fov_cost, c.w_altitude, c.w_smoothness)
            for q in range(4):
                if ws[q] != 0.0:
                    total = total + ws[q] * terms[q]
                    used = True
            if not used:
                total = 0.0 * terms[0]
            o = 0 if inside else oov[i] + 1
            # State.
            waypoint[i, 0], waypoint[i, 1], waypoint[i, 2] = wx, wy, wz
            chaser_pos[i, 0], chaser_pos[i, 1], chaser_pos[i, 2] = npx, npy, npz
            chaser_vel[i, 0], chaser_vel[i, 1], chaser_vel[i, 2] = nvx, nvy, nvz
            i_new = i_now + 1
            if c.evasive:
                prey[i, i_new, 0], prey[i, i_new, 1], prey[i, i_new, 2], prey[i, i_new, 3] = qx, qy, qvx, qvy
            t[i] = ti
            in_fov_hist[i, _wrap(i_new, W)] = inside
            last_action[i, 0], last_action[i, 1], last_action[i, 2] = a0, a1, a2
            oov[i] = o
            # Deliver the measurement of step ti (sim._deliver).
            jrow = ti + (H - 1) - sense_start[i]
            if jrow >= c.block:
                first_row = sense_start[i] + jrow
                drop_run[i] = draw_rows_one(key[i], first_row, c.block, drop_run[i], sense, i,
                                            noise_scratch, salts, mul, add, scale, c_start, c_len,
                                            c_jit, d_prob, log_stay, n_jit)
                sense_start[i] = first_row
                jrow = 0
            jit = np.int64(sense[i, jrow, 5])
            cap = P + ti - n - jit
            cs = _wrap(cap, W)
            valid = sense[i, jrow, 4] == 0.0
            if c.gated:
                valid = valid and in_fov_hist[i, cs]
            for q in range(4):
                ring[i, h_new, q] = sense[i, jrow, q] + prey[i, cs, q]
            ring[i, h_new, 4] = 1.0 if valid else 0.0
            ring[i, h_new, 5] = (n + jit) * dt
            if valid and cap > last_valid_c[i]:
                last_valid_c[i] = cap
            # Info.
            fout[i, F_POS], fout[i, F_POS + 1], fout[i, F_POS + 2] = npx, npy, npz
            fout[i, F_VEL], fout[i, F_VEL + 1], fout[i, F_VEL + 2] = nvx, nvy, nvz
            fout[i, F_PREY], fout[i, F_PREY + 1], fout[i, F_PREY + 2], fout[i, F_PREY + 3] = qx, qy, qvx, qvy
            fout[i, F_WP], fout[i, F_WP + 1], fout[i, F_WP + 2] = wx, wy, wz
            fout[i, F_R] = r
            fout[i, F_D] = d
            fout[i, F_TIME] = ti * dt
            for q in range(4):
                fout[i, F_TERMS + q] = terms[q]
            fout[i, F_REW] = total
            bout[i, B_FOV] = inside
            bout[i, B_VALID] = valid
            term = o >= c.n_lost
            trunc = ti >= ep_len[i]
            bout[i, B_TERM] = term
            bout[i, B_TRUNC] = trunc
            done[i] = term or trunc
            _observe_one(i, obs, ring, h_new, chaser_pos, chaser_vel, last_action, t, last_valid_c,
                         low, high, c)
    return h_new


_STEP = _variants(_step_kernel)


def step_arrays(state, model, action: np.ndarray, autoreset: tuple | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the step kernel: the float and bool info blocks ``(N, N_FLOAT)``, ``(N, N_BOOL)``
    and whether each sub-env's episode ended.

    ``autoreset``: ``(pending, base_keys, episode, max_episode_steps, track)`` resets the
    sub-envs ``pending`` marks instead of stepping them (see :func:`step_autoreset`)."""
    m = model
    cm = compiled(m, state)
    n = state.n
    if autoreset is None:
        pending, base, episode, ep_len_new, replay_new = _NO_PENDING, _NO_KEYS, _NO_KEYS, 0, -1
    else:
        pending, base, episode, cap, track = autoreset
        ep_len_new, replay_new = _episode_setup(state, m, track, cap)
    fout = np.empty((n, N_FLOAT))
    bout = np.empty((n, N_BOOL), dtype=np.bool_)
    done = np.empty(n, dtype=np.bool_)
    state.obs_buf = np.empty_like(state.obs_buf)  # every row is written by the kernel
    state.obs_given = False
    wind = state.wind if m.wind_on else cm.no_wind
    state.head = _pick(cm, _STEP, n)(
        action, state.t, state.ep_len, state.key, state.chaser_pos, state.chaser_vel,
        state.fw_speed, state.fw_heading, state.fw_trig, state.prey, state.prey_end, state.in_fov_hist,
        state.replay_id, cm_tables(state), cm.route(state), state.ring, state.head, state.sense,
        state.sense_start, state.drop_run, state.last_valid_c, state.last_action, state.waypoint,
        state.oov, state.weave, wind, state.obs_buf, m.obs_low64[:, 0], m.obs_high64[:, 0],
        fout, bout, cm.cf, cm.ci, cm.sopt, cm.plan, pending, base, episode, ep_len_new, replay_new,
        state.first_fill, done,
    )
    return fout, bout, done


_NO_PENDING = np.zeros(0, dtype=np.bool_)


_NO_TABLES = np.zeros((1, 1, 4))


def cm_tables(state) -> np.ndarray:
    """The stacked replay tables, rebuilt only when the list of tables changed."""
    if not state.replay_tables:  # no replay: one shared dummy
        return _NO_TABLES
    cached = getattr(state, "_tables_cache", None)
    same = cached is not None and len(cached[0]) == len(state.replay_tables) and all(
        a is b for a, b in zip(cached[0], state.replay_tables, strict=True))
    if not same:
        cached = state._tables_cache = (tuple(state.replay_tables), _tables(state))
    return cached[1]


@numba.njit(cache=True)
def _clip_actions(a, out):
    """``a`` clipped to [-1, 1] into ``out`` (float64); False if any entry is NaN or inf.

    No early exit and no branch (``x - x`` is 0 for finite ``x``, NaN otherwise; an integer
    OR, unlike a float sum, may be reordered), so the loop vectorises; ``out`` is discarded
    when the check fails."""
    a = a.reshape(-1)
    out = out.reshape(-1)
    bad = False
    for k in range(a.shape[0]):
        x = np.float64(a[k])
        bad |= (x - x) != 0.0
        out[k] = ops.clip(x, -1.0, 1.0)
    return not bad


def clip_actions(a: np.ndarray) -> np.ndarray:
    """``sim.check_action``'s finiteness check and clip of a float ``(N, 3)`` array, in one pass."""
    out = np.empty(a.shape, dtype=np.float64)
    if not _clip_actions(a, out):
        raise ValueError("action contains NaN or inf")
    return out


def step(state, model, action: np.ndarray):
    """``sim.step`` through the kernel: reward, terminated, truncated and the info arrays."""
    fout, bout, _ = step_arrays(state, model, action)
    return fout[:, F_REW], bout[:, B_TERM], bout[:, B_TRUNC], _info_dict(fout, bout)


def step_autoreset(state, model, action: np.ndarray, pending: np.ndarray, base_keys: np.ndarray,
                   episode: np.ndarray, max_episode_steps: int | None, track: np.ndarray | None):
    """:func:`step` with the vector env's next-step autoreset in the same compiled call: the
    sub-envs ``pending`` marks are reset instead of stepped (their ``episode`` counters
    advanced, keys ``rng.episode_keys(base_keys, episode)``, horizon capped at
    ``max_episode_steps``), and their rows of the info hold their reset info with zero reward
    and flags: what stepping every sub-env and then resetting these would return.

    Returns:
        reward, terminated, truncated, the info arrays, and terminated or truncated (a new
        array: the next step's ``pending``).
    """
    fout, bout, done = step_arrays(state, model, action, (pending, base_keys, episode,
                                                          max_episode_steps, track))
    if model.wind_on:
        idx = np.flatnonzero(pending)
        if idx.shape[0]:
            state.wind[idx] = ref._draw_wind(state.key[idx], model)
    return fout[:, F_REW], bout[:, B_TERM], bout[:, B_TRUNC], _info_dict(fout, bout), done


def step_single(state, model, action: list[float]):
    """``sim.step_single`` through the kernel (N = 1): Python scalars and the single env's info."""
    fout, bout, _ = step_arrays(state, model, np.array([action], dtype=np.float64))
    f = fout[0].tolist()
    b = bout[0].tolist()
    info = {
        "chaser_pos": fout[0, F_POS:F_POS + 3].copy(),
        "chaser_vel": fout[0, F_VEL:F_VEL + 3].copy(),
        "prey_pos": fout[0, F_PREY:F_PREY + 2].copy(),
        "prey_vel": fout[0, F_PREY + 2:F_PREY + 4].copy(),
        "in_fov": b[B_FOV],
        "fov_radius": f[F_R],
        "distance": f[F_D],
        "measurement_valid": b[B_VALID],
        "waypoint": fout[0, F_WP:F_WP + 3].copy(),
        "time": f[F_TIME],
        "reward_terms": dict(zip(reward.TERMS, f[F_TERMS:F_TERMS + 4], strict=True)),
    }
    return f[F_REW], b[B_TERM], b[B_TRUNC], info


def observe(state, model, out: np.ndarray | None = None) -> np.ndarray:
    """The observations the kernels wrote, ``(N, D)`` float32: into ``out``, or the buffer
    itself the first time (see the module docstring), a copy after that."""
    if out is not None:
        out[...] = state.obs_buf
        return out
    if state.obs_given:
        return state.obs_buf.copy()
    state.obs_given = True
    return state.obs_buf
