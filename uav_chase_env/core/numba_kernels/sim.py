"""The compiled driver: ``core.sim``'s reset, step and observation as loops over sub-envs.

The model is not written here. Each sub-env's step is ``core.step.advance``, its start state
``core.step.start_chaser``, its measurements ``core.step.measurement`` and its observation
``core.observation.own_cols`` / ``slot_cols``: the very functions the NumPy driver runs,
compiled by :func:`.columns.jit_model` with :mod:`.ops` as the namespace and the config's
``core.params.Params`` as a record. What is here is what a compiled driver needs and NumPy
does not: the loop over sub-envs (threaded for large vector envs), reading and writing the
state arrays one sub-env at a time, the blocks of pre-drawn randomness and the info buffers.

The state is the same :class:`uav_chase_env.core.sim.ChaseState` (the same arrays; with this
backend the measurement ring and the sensing block are sub-env major, the ring is a plain ring
of H slots, the prey ring a power of two long and a prey block fills the rest of it, the paper
route's leg table is stored leg by leg (``routes.route_tuple``), and sensing blocks are
``sim.COMPILED_BLOCK`` rows), so pickling, copying, ``full_track`` and the renderer do not care
which backend stepped it (the per-sub-env scalars and short vectors are packed, see
``sim.PACKED_FLOAT``). The arrays enter the kernel as one positional list in the order of
:class:`Arrays` (:func:`state_arrays`), are named inside, and are borrowed (:mod:`.borrow`).

Two compiled functions do the work on a range of sub-envs: the step kernel, :func:`_step_chunks`,
and the reset kernel, :func:`_reset_chunks` (the explicit resets, the reset info and the
autoresets), each compiled once, on its own core the first time (:mod:`.split_compile`). The
serial path calls them on all sub-envs; the threaded kernel, :func:`_threaded`, is a loop over
chunks of sub-envs calling them on each (compiled when a vector env first runs on threads). Beyond
``core.sim``, a step also writes the observation of every sub-env (while its data are in cache)
into ``state.obs_buf``, and a reset the reset sub-envs' observations. ``observe`` hands that
buffer out once without a copy (a copy afterwards); a reset after the hand-out first copies it, so
an array given to the caller is never written again. For the vector env's next-step autoreset a
step resets the sub-envs whose episodes ended at the last step instead of stepping them
(:func:`step_autoreset`), for the same-step autoreset those whose episode ends, right after their
step (:func:`step_same_step`): on the thread pool within the step's own pass, chunk by chunk;
serially, a reset kernel call beside the step's, only when some sub-env needs it.

Agreement with the NumPy driver: the same functions, so the same arithmetic, except where the
compiled namespace uses its own primitives (``ops.sincos`` and the sensing log/cos, within an
ulp or two of libm) and where NumPy's SIMD transcendental functions round differently from the
C library; ``tests/test_numba_backend.py`` states and tests the bound. Within the backend
everything is exact: sub-env ``i`` of the vector env reproduces a single env seeded the same
way bit for bit, whatever the thread count.
"""

from __future__ import annotations

import operator
import threading
from typing import NamedTuple

import numba
import numpy as np

from uav_chase_env.core import buildings, camera, observation, params, reward, scenarios, sensing, step
from uav_chase_env.core import sim as ref
from uav_chase_env.core.numba_kernels import PARALLEL_MIN_ENVS, first_use, ops, routes, split_compile
from uav_chase_env.core.numba_kernels.borrow import borrowed
from uav_chase_env.core.numba_kernels.columns import jit_model
from uav_chase_env.core.numba_kernels.prefetch import prefetch
from uav_chase_env.core.numba_kernels.rng import episode_key, stream_salt, uniform_at
from uav_chase_env.core.numba_kernels.sensing import draw_rows_one, plan_arrays
from uav_chase_env.core.observation import N_INFO_BOOL, N_INFO_FLOAT, N_OWN, SLOT, B, F
from uav_chase_env.core.rng import Stream
from uav_chase_env.core.routes import route_arrays

# The model's functions, compiled.
_advance = jit_model(step.advance, {"inline": "always"})  # called once, in the sub-env step
_start_state = jit_model(step.start_state)
_capture_index = jit_model(step.capture_index)
_sensing_row = jit_model(step.sensing_row, {"inline": "always"})
_delivery_step = jit_model(step.delivery_step, {"inline": "always"})
_measurement = jit_model(step.measurement)
_own_cols = jit_model(observation.own_cols)
_slot_cols = jit_model(observation.slot_cols)
_sight_cols = jit_model(camera.sight_cols)
_camera_cols = jit_model(observation.camera_cols)
_height_cols = jit_model(buildings.height_cols)
_evasive_start = jit_model(scenarios.evasive_start_cols)

_NEVER = ref._NEVER
#: 0 and 1 as int64 values, not literals: a literal argument makes Numba compile the callee
#: once more, specialised on the constant (a callee called with 0 and with a variable was
#: compiled twice).
_I0, _I1 = np.int64(0), np.int64(1)
_SALT_INIT = stream_salt(Stream.INIT)
_SALT_ROUTE = stream_salt(Stream.ROUTE)
_SALT_BUILDINGS = stream_salt(Stream.BUILDINGS)
_NADIR = camera.NADIR
_DROP, _JIT = sensing.DROP, sensing.JIT
_VALID = observation.MEAS_VALID

# Info block columns (observation.INFO_FLOAT / INFO_BOOL), as compile-time constants.
F_POS, F_VEL, F_PREY, F_WP = F["chaser_pos"], F["chaser_vel"], F["prey_pos"], F["waypoint"]
F_R, F_D, F_TIME, F_TERMS, F_REW = F["fov_radius"], F["distance"], F["time"], F["reward_terms"], F["reward"]
F_CAM = F["camera_dir"]
B_FOV, B_VALID, B_TERM, B_TRUNC = B["in_fov"], B["measurement_valid"], B["terminated"], B["truncated"]
B_CLEAR, B_VISIBLE = B["line_of_sight_clear"], B["visible"]
N_TERMS = len(reward.TERMS)
_ZERO_TERMS = (0.0,) * N_TERMS  # a reset's reward terms (a constant tuple to the compiler)
# Columns of the packed per-sub-env state (core.sim.PACKED_FLOAT / PACKED_INT).
C_CHASER_POS = ref.FSTATE["chaser_pos"]
C_CHASER_VEL = ref.FSTATE["chaser_vel"]
C_LAST_ACTION = ref.FSTATE["last_action"]
C_WAYPOINT = ref.FSTATE["waypoint"]
C_FW_SPEED = ref.FSTATE["fw_speed"]
C_FW_HEADING = ref.FSTATE["fw_heading"]
C_FW_TRIG = ref.FSTATE["fw_trig"]
C_WEAVE = ref.FSTATE["weave"]
C_PREY_ACTION = ref.FSTATE["prey_action"]
C_CAMERA_DIR = ref.FSTATE["camera_dir"]
C_GIMBAL = ref.FSTATE["gimbal"]
C_T = ref.ISTATE["t"]
C_EP_LEN = ref.ISTATE["ep_len"]
C_PREY_END = ref.ISTATE["prey_end"]
C_REPLAY_ID = ref.ISTATE["replay_id"]
C_SENSE_START = ref.ISTATE["sense_start"]
C_DROP_RUN = ref.ISTATE["drop_run"]
C_LAST_VALID_C = ref.ISTATE["last_valid_c"]
C_OOV = ref.ISTATE["oov"]

#: How many sub-envs ahead the step kernel prefetches the prey rows a step reads.
PREFETCH_AHEAD = 4

#: Sub-envs per iteration of the kernel's (threaded) outer loop, each with its own rows of
#: scratch (``Compiled.scratch``). Small enough that PARALLEL_MIN_ENVS sub-envs still make
#: several chunks per thread.
STEP_CHUNK = 32


class Layout(NamedTuple):
    """The compiled state's sizes (``ChaseState``) and the route's scenario code."""

    W: int  # prey ring length (a power of two)
    L: int  # prey samples per episode
    block: int  # sensing rows per block
    prey_block: int  # prey samples per refill
    first_fill: int  # prey samples evaluated at reset
    code: int  # routes.SCENARIO_CODE of an exogenous scenario (-1: evasive or replay only)
    n_route: int  # samples the route is built for


class Arrays(NamedTuple):
    """The state arrays the kernels read and write (``ChaseState`` attributes, same names; the
    per-sub-env scalars and short vectors are columns of ``fstate`` and ``istate``, at the
    ``C_*`` columns below)."""

    key: np.ndarray
    fstate: np.ndarray
    istate: np.ndarray
    prey: np.ndarray
    in_fov_hist: np.ndarray
    ring: np.ndarray
    sense: np.ndarray
    heights: np.ndarray
    obs_buf: np.ndarray


#: The state's arrays in :class:`Arrays` order, as a tuple.
state_arrays = operator.attrgetter(*Arrays._fields)


def check_supported(cfg) -> None:
    """Raise ``ValueError`` now for a configuration the kernels have no branch for (called when
    a compiled model is built, before any state exists)."""
    routes.scenario_code(cfg.scenario)


class Compiled:
    """Everything the kernels need from a model, built once per (model, state size)."""

    def __init__(self, model, state) -> None:
        cfg = model.cfg
        self.rec = params.as_record(model.params)
        self.lay = params.as_record(Layout(
            W=state.W, L=model.L, block=state.block, prey_block=state.prey_block,
            first_fill=state.first_fill, code=routes.scenario_code(cfg.scenario), n_route=model.L))
        self.plan = plan_arrays(model.plan)
        exogenous = cfg.scenario in routes.SCENARIO_CODE
        self.sopt = routes.pack_options(cfg.scenario, cfg.scenario_options) if exogenous else np.zeros(1)
        self.no_wind = np.zeros((1, 1, 2))
        self.threads = cfg.resolved_threads
        # Scratch per chunk of the kernels' loop: a prey block, a sensing block's noise and the
        # reset's pre-roll rows (a kernel argument, so that it can be borrowed).
        chunks = -(-state.n // STEP_CHUNK)
        H = model.params.H
        self.scratch = (np.empty((chunks, max(state.prey_block, state.first_fill) + 1, 2)),
                        np.empty((chunks, 4 * max(state.block, H))), np.empty((chunks, 1, H, 6)))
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


@numba.njit(inline="always", cache=True)
def _wrap(k, W):
    """``k % W`` for ``k >= 0``; a mask when W is a power of two (integer division is slow)."""
    return k & (W - 1) if (W & (W - 1)) == 0 else k % W


@numba.njit(inline="always", cache=True)
def _row4(a, i, s):
    """``a[i, s, 0:4]`` as a tuple."""
    return a[i, s, 0], a[i, s, 1], a[i, s, 2], a[i, s, 3]


@numba.njit(inline="always", cache=True)
def _row3(a, i):
    """``a[i, 0:3]`` as a tuple."""
    return a[i, 0], a[i, 1], a[i, 2]


@numba.njit(inline="always", cache=True)
def _at3(a, c):
    """``a[c:c + 3]`` as a tuple."""
    return a[c], a[c + 1], a[c + 2]


@numba.njit(inline="always", cache=True)
def _at4(a, c):
    """``a[c:c + 4]`` as a tuple."""
    return a[c], a[c + 1], a[c + 2], a[c + 3]


# --------------------------------------------------------------------------- prey samples
@numba.njit(cache=True)
def _fill_prey_one(i, k, first, count, S, tables, R, sopt, g, dt, scratch):
    """``sim._fill_prey`` for sub-env ``i`` (episode key ``k``): samples ``first .. first +
    count - 1`` (``scratch``: at least ``count + 1`` rows of 2)."""
    ist = S.istate[i]  # sub-env i's packed state
    W, L = g.W, g.L
    rep = ist[C_REPLAY_ID]
    if rep >= 0:
        tab = tables[rep]
        for j in range(count):
            k = first + j
            kk = min(k, L - 1)
            for q in range(4):
                S.prey[i, _wrap(k, W), q] = tab[kk, q]
    else:
        routes.positions_one(g.code, k, R, i, first, count + 1, sopt, g.n_route, dt, scratch)
        pvx = pvy = 0.0
        for j in range(count):
            k = first + j
            x0, y0 = scratch[j, 0], scratch[j, 1]
            vx = (scratch[j + 1, 0] - x0) / dt
            vy = (scratch[j + 1, 1] - y0) / dt
            if k == L - 1 and j > 0:  # the last sample repeats the velocity before it
                vx, vy = pvx, pvy
            s = _wrap(k, W)
            S.prey[i, s, 0] = x0
            S.prey[i, s, 1] = y0
            S.prey[i, s, 2] = vx
            S.prey[i, s, 3] = vy
            pvx, pvy = vx, vy
    ist[C_PREY_END] = first + count


# --------------------------------------------------------------------------- observation
@numba.njit(inline="always", cache=True)  # (a call per sub-env would cost more than its body)
def _observe_one(i, S, p, head, low, high):
    """``sim.observe`` for sub-env ``i`` into ``S.obs_buf[i]`` (float64, clipped, rounded)."""
    fs, ist = S.fstate[i], S.istate[i]  # sub-env i's packed state
    vx, vy, vz = _at3(fs, C_CHASER_VEL)
    own = _own_cols(ops, p, vx, vy, vz, fs[C_CHASER_POS + 2],
                    fs[C_LAST_ACTION], fs[C_LAST_ACTION + 1], fs[C_LAST_ACTION + 2], ist[C_T],
                    ist[C_LAST_VALID_C], low, high)
    for e in range(N_OWN):
        S.obs_buf[i, e] = own[e]
    cx, cy, H = fs[C_CHASER_POS], fs[C_CHASER_POS + 1], p.H
    ring = S.ring
    for s in range(H):
        hs = head + s
        q = hs - H if hs >= H else hs  # the ring slot delivered s steps ago
        vals = _slot_cols(ops, p, ring[i, q, 0], ring[i, q, 1], ring[i, q, 2], ring[i, q, 3], ring[i, q, 4],
                          ring[i, q, 5], cx, cy, s, low, high)
        e = N_OWN + SLOT * s
        for c in range(SLOT):
            S.obs_buf[i, e + c] = vals[c]
    if p.cam_body or p.cam_gimbal:
        cam = _camera_cols(ops, p, _at3(fs, C_CAMERA_DIR), _at4(fs, C_GIMBAL), low, high)
        for c in range(4 if p.cam_gimbal else 3):
            S.obs_buf[i, p.cam_obs + c] = cam[c]


# --------------------------------------------------------------------------- info
@numba.njit(inline="always", cache=True)
def _write_info(fout, bout, row, pos, vel, prey, wp, r, d, time, terms, rew, inside, valid, term, trunc, bore,
                clear, visible):
    """One row of the info blocks (``observation.INFO_FLOAT`` / ``INFO_BOOL``)."""
    for q in range(3):
        fout[row, F_CAM + q] = bore[q]
        fout[row, F_POS + q] = pos[q]
        fout[row, F_VEL + q] = vel[q]
        fout[row, F_WP + q] = wp[q]
    for q in range(4):
        fout[row, F_PREY + q] = prey[q]
    for q in range(N_TERMS):
        fout[row, F_TERMS + q] = terms[q]
    fout[row, F_R] = r
    fout[row, F_D] = d
    fout[row, F_TIME] = time
    fout[row, F_REW] = rew
    bout[row, B_FOV] = inside
    bout[row, B_VALID] = valid
    bout[row, B_TERM] = term
    bout[row, B_TRUNC] = trunc
    bout[row, B_CLEAR] = clear
    bout[row, B_VISIBLE] = visible


@numba.njit(cache=True)
def _reset_info_row(i, row, fout, bout, S, p, g, head):
    """``sim.reset_info`` of sub-env ``i`` into row ``row``: the state right after a reset,
    zero reward terms, reward and flags."""
    fs, ist = S.fstate[i], S.istate[i]  # sub-env i's packed state
    s = _wrap(p.P + ist[C_T], g.W)
    pos = _at3(fs, C_CHASER_POS)
    bore = _at3(fs, C_CAMERA_DIR)
    d, r, inside, clear, visible = _sight_cols(ops, p, bore, pos[0], pos[1], pos[2], S.prey[i, s, 0],
                                               S.prey[i, s, 1], S.heights[i])
    _write_info(fout, bout, row, pos, _at3(fs, C_CHASER_VEL), _row4(S.prey, i, s), _at3(fs, C_WAYPOINT),
                r, d, ist[C_T] * p.dt, _ZERO_TERMS, 0.0, inside, S.ring[i, head, _VALID] > 0, False, False,
                bore, clear, visible)


# --------------------------------------------------------------------------- reset
#: Explicit resets of many sub-envs happen once per vector env ``reset`` (the autoresets run in
#: the step), so threading them pays only for large vector envs; below this count they
#: run serially, which also spares smaller vector envs compiling the threaded kernel.
PARALLEL_MIN_RESETS = PARALLEL_MIN_ENVS


def _threads_for(cm: Compiled, n: int, min_n: int = PARALLEL_MIN_ENVS) -> bool:
    """Whether ``n`` sub-envs of work run on the thread pool (setting the pool's width)."""
    if cm.threads > 1 and n >= min_n:
        want = min(cm.threads, numba.config.NUMBA_NUM_THREADS)
        if numba.get_num_threads() != want:  # (per calling thread; the call is not free)
            numba.set_num_threads(want)
        return True
    return False


def _episode_setup(state, m, track: np.ndarray | None) -> tuple[int, int]:
    """What the sub-envs an explicit reset starts share: their horizon and the replay table of
    ``track`` (-1 without one); the route arrays are allocated at the first reset."""
    replay_new = -1
    if m.lazy:
        if track is None:
            if state.route is None:  # cm.route() lays it out for the kernels
                state.route = route_arrays(m.cfg.scenario, state.n, m.L, m.dt, m.cfg.scenario_options)
        else:
            replay_new = ref._replay_table(state, m, track)
    ep_len_new = m.K if track is None else min(m.K, track.shape[0] - 1)
    return ep_len_new, replay_new


def _own_obs_buffer(state) -> None:
    """Copy the observation buffer if it was handed out (before the kernels write into it)."""
    if state.obs_given:
        state.obs_buf = state.obs_buf.copy()
        state.obs_given = False


# --------------------------------------------------------------------------- step
@numba.njit(cache=True, inline="always")
def _advance_one(i, ti, action, S, p, wind, prey_now):
    """``core.step.advance`` of sub-env ``i`` at step ``ti`` from its packed state, the action
    row, the wind and the prey's current row."""
    fs, ist = S.fstate[i], S.istate[i]
    wnd = (wind[i, ti, 0], wind[i, ti, 1]) if p.wind_on else (0.0, 0.0)
    aim = (action[i, 3], action[i, 4]) if p.cam_gimbal else (0.0, 0.0)
    return _advance(ops, p, ti, ist[C_EP_LEN], _row3(action, i), _at3(fs, C_LAST_ACTION),
                    _at3(fs, C_CHASER_POS), _at3(fs, C_CHASER_VEL),
                    (fs[C_FW_SPEED], fs[C_FW_HEADING], fs[C_FW_TRIG], fs[C_FW_TRIG + 1]), prey_now, prey_now,
                    (fs[C_WEAVE], fs[C_WEAVE + 1]), wnd, ist[C_OOV],
                    (fs[C_PREY_ACTION], fs[C_PREY_ACTION + 1]), _at4(fs, C_GIMBAL), aim, S.heights[i])


@numba.njit(cache=True, inline="always")
def _deliver_one(i, t, S, p, g, h_new, plan, noise_scratch):
    """Deliver sub-env ``i``'s measurement of step ``t`` (row ``t + H - 1`` of its episode's
    sensing rows, drawing the next block first if it needs one) into ring slot ``h_new``;
    returns whether it is valid."""
    ist = S.istate[i]
    jrow = _sensing_row(p, t) - ist[C_SENSE_START]
    if jrow >= g.block:
        first_row = ist[C_SENSE_START] + jrow
        ist[C_DROP_RUN] = draw_rows_one(S.key[i], first_row, g.block, ist[C_DROP_RUN], S.sense, i,
                                        noise_scratch, plan)
        ist[C_SENSE_START] = first_row
        jrow = 0
    jit = np.int64(S.sense[i, jrow, _JIT])
    cap = _capture_index(p, t, jit)
    cs = _wrap(cap, g.W)
    slot, valid = _measurement(ops, p, _row4(S.sense, i, jrow), S.sense[i, jrow, _DROP], jit,
                               _row4(S.prey, i, cs), S.in_fov_hist[i, cs])
    for c in range(SLOT):
        S.ring[i, h_new, c] = slot[c]
    if valid and cap > ist[C_LAST_VALID_C]:
        ist[C_LAST_VALID_C] = cap
    return valid


#: What a kernel call does (its ``mode``). The step kernel, :func:`_step_chunks`:
#:
#: * ``STEP``: step every sub-env, except those ``pending`` (if not empty) marks, whose
#:   ``done`` it clears: the vector env's next-step autoreset resets those in the same vector
#:   step, with the reset kernel in mode ``NEXT``. ``done``: terminated or truncated, per sub-env.
#: * ``SAME``: step every sub-env, as the vector env's same-step autoreset does: the rows of the
#:   sub-envs whose episode ended go to ``final`` (``(ffin, bfin, fobs)``: the step's info rows
#:   and observation), and the reset kernel (mode ``NEXT``, on ``done``) then resets them.
#:
#: The reset kernel, :func:`_reset_chunks`, on the sub-envs ``pending`` marks:
#:
#: * ``RESET``: reset them with the episode keys ``keys`` and the caller's horizon and track.
#: * ``NEXT``: start their next episode: advance the episode counter, derive its key
#:   (``rng.episode_keys``), keep the last episode's horizon and track, write the reset info row.
#: * ``INFO``: write their reset info rows.
#:
#: Two kernels, not one with every mode, so that each compiles on its own core the first time
#: (see :mod:`.split_compile`): a step calls no reset, a reset no step.
STEP, SAME, RESET, NEXT, INFO = 0, 1, 2, 3, 4
_NEXT = np.int64(NEXT)  # (a typed value: a literal would compile the reset kernel once more)


@numba.njit(inline="always", cache=True)
def _copy_row(src, dst, i):
    """``dst[i] = src[i]`` for 2-D arrays of one row length."""
    for c in range(src.shape[1]):
        dst[i, c] = src[i, c]


@numba.njit(cache=True)
def _step_chunks(mode, c0, c1, h, action, fout, bout, done, pending, keys, base_keys, episode, ep_len_new,
                 replay_new, rec, lay, wind, tables, R, sopt, plan, low, high, scratch, final, arrays):
    """The step (``STEP`` or ``SAME``) of the sub-envs of chunks ``c0 .. c1 - 1``
    (``STEP_CHUNK`` sub-envs each, the last one maybe fewer), serially, with scratch row
    ``c0``; ``h`` is the ring's head after the step.

    The serial path calls it once on all the chunks; the threaded kernel
    (:func:`_threaded`) once per chunk, on any thread. The model is compiled once, in here,
    and the arrays' pointers and shapes are loaded once per call. A sub-env's step is written
    in the loop: as a call per sub-env it took the state's nine arrays and a dozen more by
    value, with a reference-count call for each (a 4096-sub-env step: 352 -> 203 ns per
    env-step, hover, one thread); as an ``inline="always"`` function Numba copies its IR
    block by block, each copy with the whole variable scope, which took seconds of the first
    compile. The reset kernel takes the same arguments (one argument list for both)."""
    S = Arrays(*borrowed(arrays))
    (action, fout, bout, done, pending, wind, tables, R, sopt, plan, low, high, scratch, final, rec,
     lay) = borrowed((action, fout, bout, done, pending, wind, tables, R, sopt, plan, low, high, scratch,
                      final, rec, lay))
    p, g = rec[0], lay[0]
    n_env = S.istate.shape[0]
    marked = pending.shape[0] > 0
    prey_scratch, noise_scratch = scratch[0][c0], scratch[1][c0]
    W, dt = g.W, p.dt
    for i in range(c0 * STEP_CHUNK, min(n_env, c1 * STEP_CHUNK)):
        if marked and pending[i]:  # reset instead of stepped (by the reset kernel)
            done[i] = False
            continue
        ahead = i + PREFETCH_AHEAD
        if ahead < n_env:  # the prey rows that sub-env will read (see .prefetch)
            k_now = p.P + S.istate[ahead, C_T] + 1
            prefetch(S.prey, ahead, _wrap(k_now, W))
            prefetch(S.prey, ahead, _wrap(k_now - p.n, W))
        fs, ist = S.fstate[i], S.istate[i]  # sub-env i's packed state
        ti = ist[C_T]
        i_now = p.P + ti
        if p.integrated:
            prey_now = _row4(S.prey, i, _wrap(i_now, W))
        else:
            if i_now + 1 >= ist[C_PREY_END]:
                _fill_prey_one(i, S.key[i], ist[C_PREY_END], g.prey_block, S, tables, R, sopt, g, dt,
                               prey_scratch)
            prey_now = _row4(S.prey, i, _wrap(i_now + 1, W))
        o = _advance_one(i, ti, action, S, p, wind, prey_now)
        # State.
        for q in range(3):
            fs[C_WAYPOINT + q] = o.wp[q]
            fs[C_CHASER_POS + q] = o.pos[q]
            fs[C_CHASER_VEL + q] = o.vel[q]
            fs[C_LAST_ACTION + q] = action[i, q]
        fs[C_FW_SPEED], fs[C_FW_HEADING], fs[C_FW_TRIG], fs[C_FW_TRIG + 1] = o.fw
        i_new = i_now + 1
        if p.integrated:
            for q in range(4):
                S.prey[i, i_new, q] = o.prey[q]
        ist[C_T] = o.t
        S.in_fov_hist[i, _wrap(i_new, W)] = o.visible
        ist[C_OOV] = o.oov
        if p.cam_body or p.cam_gimbal:
            for q in range(3):
                fs[C_CAMERA_DIR + q] = o.bore[q]
        if p.cam_gimbal:
            for q in range(4):
                fs[C_GIMBAL + q] = o.gim[q]
        valid = _deliver_one(i, o.t, S, p, g, h, plan, noise_scratch)
        _write_info(fout, bout, i, o.pos, o.vel, o.prey, o.wp, o.r, o.d, o.t * dt, o.terms, o.reward,
                    o.inside, valid, o.terminated, o.truncated, o.bore, o.clear, o.visible)
        _observe_one(i, S, p, h, low, high)
        ended = o.terminated or o.truncated
        done[i] = ended
        if mode == SAME and ended:  # the step's rows, before the reset kernel overwrites them
            ffin, bfin, fobs = final
            _copy_row(fout, ffin, i)
            _copy_row(bout, bfin, i)
            _copy_row(S.obs_buf, fobs, i)


@numba.njit(cache=True)
def _reset_chunks(mode, c0, c1, h, action, fout, bout, done, pending, keys, base_keys, episode, ep_len_new,
                  replay_new, rec, lay, wind, tables, R, sopt, plan, low, high, scratch, final, arrays):
    """The reset work (``RESET``, ``NEXT`` or ``INFO``) of the sub-envs ``pending`` marks in
    chunks ``c0 .. c1 - 1``, as :func:`_step_chunks` steps them (``action``, ``wind`` and
    ``final`` unused): a reset is ``core.sim.reset`` of one sub-env, ``h`` the ring's head
    after it. Its body is written in the loop, as the step's is in :func:`_step_chunks`. The
    chunk's scratch rows (``cm.scratch``) must hold ``prey_scratch`` at least ``first_fill + 1``
    rows, ``pre`` ``(1, H, 6)`` and ``noise_scratch`` at least ``4 H`` floats."""
    S = Arrays(*borrowed(arrays))
    (fout, bout, pending, keys, base_keys, episode, tables, R, sopt, plan, low, high, scratch, rec,
     lay) = borrowed((fout, bout, pending, keys, base_keys, episode, tables, R, sopt, plan, low, high,
                      scratch, rec, lay))
    p, g = rec[0], lay[0]
    n_env = S.istate.shape[0]
    prey_scratch, noise_scratch, pre = scratch[0][c0], scratch[1][c0], scratch[2][c0]
    H, P, W, dt = p.H, p.P, g.W, p.dt
    for i in range(c0 * STEP_CHUNK, min(n_env, c1 * STEP_CHUNK)):
        if not pending[i]:
            continue
        if mode != INFO:
            if mode == NEXT:  # an autoreset: the next episode replays what the last one did
                episode[i] += np.uint64(1)
                k = episode_key(base_keys[i], episode[i])
                ep_len_i, replay_i = S.istate[i, C_EP_LEN], S.istate[i, C_REPLAY_ID]
            else:
                k, ep_len_i, replay_i = keys[i], ep_len_new, replay_new
            fs, ist = S.fstate[i], S.istate[i]  # sub-env i's packed state
            S.key[i] = k
            ist[C_T] = 0
            ist[C_EP_LEN] = ep_len_i
            # Prey.
            if p.integrated:
                v0x, v0y, fs[C_WEAVE], fs[C_WEAVE + 1] = _evasive_start(
                    ops, uniform_at(k, _SALT_ROUTE, 0), uniform_at(k, _SALT_ROUTE, 1),
                    uniform_at(k, _SALT_ROUTE, 2), p.ev_heading_random, p.ev_cruise_speed)
                for s in range(g.L):  # driven at constant velocity up to t = 0
                    tau = min(s - P, 0) * dt
                    S.prey[i, s, 0] = v0x * tau
                    S.prey[i, s, 1] = v0y * tau
                    S.prey[i, s, 2] = v0x
                    S.prey[i, s, 3] = v0y
                ist[C_PREY_END] = g.L
            else:
                ist[C_REPLAY_ID] = replay_i
                if replay_i < 0:
                    routes.params_one(g.code, k, i, R, sopt, g.n_route, dt)
                _fill_prey_one(i, k, _I0, g.first_fill, S, tables, R, sopt, g, dt, prey_scratch)
            s0 = P % W
            p0x, p0y, vpx, vpy = _row4(S.prey, i, s0)
            # The episode's buildings, then the chaser, the camera at rest and what it sees
            # (core.step.start_state).
            for q in range(S.heights.shape[1]):
                S.heights[i, q] = _height_cols(p, uniform_at(k, _SALT_BUILDINGS, q))
            st0 = _start_state(ops, p, uniform_at(k, _SALT_INIT, 0), uniform_at(k, _SALT_INIT, 1),
                               uniform_at(k, _SALT_INIT, 2), uniform_at(k, _SALT_INIT, 3), p0x, p0y, vpx, vpy,
                               S.heights[i])
            for q in range(3):
                fs[C_CHASER_POS + q] = st0.pos[q]
                fs[C_CHASER_VEL + q] = st0.vel[q]
                fs[C_CAMERA_DIR + q] = st0.bore[q]
                fs[C_WAYPOINT + q] = st0.wp[q]
                fs[C_LAST_ACTION + q] = st0.last_action[q]
            fs[C_FW_SPEED], fs[C_FW_HEADING], fs[C_FW_TRIG], fs[C_FW_TRIG + 1] = st0.fw
            for q in range(4):
                fs[C_GIMBAL + q] = st0.gim[q]
            # FOV history: the pre-roll counts as in view, then t = 0's own flag.
            for s in range(W):
                S.in_fov_hist[i, s] = True
            S.in_fov_hist[i, s0] = st0.visible
            ist[C_OOV] = st0.oov
            # Sensing: draw and deliver the H pre-roll rows; the next row starts a fresh block.
            ist[C_DROP_RUN] = draw_rows_one(k, _I0, H, -_I1, pre, _I0, noise_scratch, plan)
            ist[C_SENSE_START] = H - g.block
            best = _NEVER
            for row in range(H):
                jit = np.int64(pre[0, row, _JIT])
                cap = _capture_index(p, _delivery_step(p, row), jit)
                cs = _wrap(cap, W)
                slot, valid = _measurement(ops, p, _row4(pre, 0, row), pre[0, row, _DROP], jit,
                                           _row4(S.prey, i, cs), S.in_fov_hist[i, cs])
                q = (h + (H - 1 - row)) % H
                for c in range(SLOT):
                    S.ring[i, q, c] = slot[c]
                if valid and cap > best:
                    best = cap
            ist[C_LAST_VALID_C] = best
            _observe_one(i, S, p, h, low, high)
        if mode != RESET:
            _reset_info_row(i, i, fout, bout, S, p, g, h)


@numba.njit(cache=True, parallel=True)
def _threaded(mode, n_chunks, h, action, fout, bout, done, pending, keys, base_keys, episode, ep_len_new,
              replay_new, rec, lay, wind, tables, R, sopt, plan, low, high, scratch, final, arrays):
    """A call of either kernel on every chunk, spread over Numba's thread pool; a step's
    autoresets go with it, chunk by chunk (``NEXT``: before the step for the sub-envs
    ``pending`` marks, after it for those whose episode ended with ``SAME``)."""
    for chunk in numba.prange(n_chunks):  # independent chunks: any thread, any order
        c = np.int64(chunk)  # (the serial calls' type: the kernels' own signatures, not a second one)
        if mode == STEP or mode == SAME:
            if mode == STEP and pending.shape[0] > 0:
                _reset_chunks(_NEXT, c, c + 1, h, action, fout, bout, done, pending, keys, base_keys, episode,
                              ep_len_new, replay_new, rec, lay, wind, tables, R, sopt, plan, low, high,
                              scratch, final, arrays)
            _step_chunks(mode, c, c + 1, h, action, fout, bout, done, pending, keys, base_keys, episode,
                         ep_len_new, replay_new, rec, lay, wind, tables, R, sopt, plan, low, high, scratch,
                         final, arrays)
            if mode == SAME:
                _reset_chunks(_NEXT, c, c + 1, h, action, fout, bout, done, done, keys, base_keys, episode,
                              ep_len_new, replay_new, rec, lay, wind, tables, R, sopt, plan, low, high,
                              scratch, final, arrays)
        else:
            _reset_chunks(mode, c, c + 1, h, action, fout, bout, done, pending, keys, base_keys, episode,
                          ep_len_new, replay_new, rec, lay, wind, tables, R, sopt, plan, low, high, scratch,
                          final, arrays)


# --------------------------------------------------------------------------- split compile
# Compiled (never run) by the helper of .split_compile on an empty cache, before the step
# kernel: it takes the kernels' arguments, so that the callees it compiles are those of the
# very types the step kernel calls them with.
@numba.njit(cache=True)
def _step_side(mode, c0, c1, h, action, fout, bout, done, pending, keys, base_keys, episode, ep_len_new,
               replay_new, rec, lay, wind, tables, R, sopt, plan, low, high, scratch, final, arrays):
    """What a sub-env's step calls beside the prey refill: the measurement delivery and the
    observation first (the reset needs them too), then ``core.step.advance``'s callees."""
    S = Arrays(*borrowed(arrays))
    p, g = rec[0], lay[0]
    i = c0
    ti = S.istate[i, C_T]
    valid = _deliver_one(i, ti, S, p, g, h, plan, scratch[1][c0])
    _observe_one(i, S, p, h, low, high)
    o = _advance_one(i, ti, action, S, p, wind, _row4(S.prey, i, ti))
    return valid, o.r


def kernel_types(mode: int, n_chunks: int, args: tuple) -> tuple:
    """Numba's types of a kernel call's arguments (``args``: those after ``c1``)."""
    return tuple(numba.typeof(a) for a in (mode, 0, n_chunks, *args))


def compile_step_kernel(state, model, before_kernel=None) -> None:
    """Compile the step kernel and the action clip for ``state``'s kernel calls: first
    :func:`_step_side` (the step's callees but the prey refill), then ``before_kernel()`` if
    given, then :func:`_step_chunks` itself."""
    n = state.n
    args = _kernel_args(state, model, state.head, np.zeros((n, 3)), *_NO_BLOCKS, np.empty(n, dtype=np.bool_),
                        _NO_PENDING, _NO_KEYS, _NO_KEYS, _NO_KEYS)
    types = kernel_types(STEP, 1, args)
    _step_side.compile(types)
    clip_actions(np.zeros((1, 3), dtype=np.float32))
    if before_kernel is not None:
        before_kernel()
    _step_chunks.compile(types)


_NO_PENDING = np.zeros(0, dtype=np.bool_)
_NO_KEYS = np.zeros(0, dtype=np.uint64)
_NO_TABLES = np.zeros((1, 1, 4))


_NO_ACTION = np.zeros((1, 1))
_NO_BLOCKS = (np.zeros((0, N_INFO_FLOAT)), np.zeros((0, N_INFO_BOOL), dtype=np.bool_))
_NO_FINAL = (*_NO_BLOCKS, np.zeros((0, 1), dtype=np.float32))

_KERNEL_CALLED: list = []  # a kernel was called in this process
_FIRST_CALL = threading.Lock()  # (two threads' first calls start one helper)


def _kernel_args(state, m, h, action, fout, bout, done, pending, keys, base, episode, ep_len_new=0,
                 replay_new=-1, final=_NO_FINAL) -> tuple:
    """The arguments of a kernel call after ``c1`` (the same for both kernels)."""
    cm = compiled(m, state)
    wind = state.wind if m.wind_on else cm.no_wind
    return (h, action, fout, bout, done, pending, keys, base, episode, ep_len_new, replay_new, cm.rec, cm.lay,
            wind, cm_tables(state), cm.route(state), cm.sopt, cm.plan, m.obs_low64, m.obs_high64, cm.scratch,
            final, state_arrays(state))


def _first_call(stepping: bool) -> None:
    """The process's first kernel call: a reset starts the helper of :mod:`.split_compile` (on
    an empty cache), a step does not (see :func:`_run`)."""
    with _FIRST_CALL:
        if not _KERNEL_CALLED:
            _KERNEL_CALLED.append(True)
            if not stepping:
                split_compile.start_helper()


def _run(state, mode: int, threaded: bool, args: tuple) -> None:
    """One call of the step kernel (``STEP``, ``SAME``) or the reset kernel (the other modes)
    on all the sub-envs, serially, or of :func:`_threaded` (a step then also does its
    autoresets).

    On an empty cache a first call that is a reset starts the helper of :mod:`.split_compile`,
    which compiles the step kernel while this process compiles the reset kernel; the first step
    (and the threaded kernel, which calls both) waits for it and loads its work from the cache.
    A first call that is a step (an env unpickled after its reset) compiles both here."""
    stepping = mode == STEP or mode == SAME
    if not _KERNEL_CALLED:  # (once per process: the checks below cost nothing after it)
        _first_call(stepping)
    n_chunks = -(-state.n // STEP_CHUNK)
    if split_compile.helper_running():  # (only while this process's helper compiles)
        if threaded:  # the reset kernel here while the helper works
            first_use(_reset_chunks.compile)(kernel_types(mode, n_chunks, args))
        if stepping or threaded:
            first_use(split_compile.wait_for_helper)()
    if threaded:
        first_use(_threaded)(mode, n_chunks, *args)
    else:
        first_use(_step_chunks if stepping else _reset_chunks)(mode, 0, n_chunks, *args)


def _mask(n: int, idx: np.ndarray) -> np.ndarray:
    out = np.zeros(n, dtype=np.bool_)
    out[idx] = True
    return out


def reset(state, model, idx: np.ndarray, keys: np.ndarray, track: np.ndarray | None) -> None:
    """``sim.reset`` through the kernel (same arguments, same resulting state)."""
    m = model
    idx = np.asarray(idx, dtype=np.int64)
    if track is None and m.cfg.scenario == "replay":
        raise ValueError(
            "scenario 'replay' needs a prey_trajectory: pass prey_trajectory=... to the env or "
            "reset(options={'prey_trajectory': ...})"
        )
    all_keys = np.zeros(state.n, dtype=np.uint64)
    all_keys[idx] = keys
    ep_len_new, replay_new = _episode_setup(state, m, track)
    _own_obs_buffer(state)
    args = _kernel_args(state, m, state.head, _NO_ACTION, *_NO_BLOCKS, np.empty(state.n, dtype=np.bool_),
                        _mask(state.n, idx), all_keys, _NO_KEYS, _NO_KEYS, ep_len_new, replay_new)
    _run(state, RESET, _threads_for(compiled(m, state), idx.shape[0], PARALLEL_MIN_RESETS), args)
    _draw_wind(state, m, idx)


def _draw_wind(state, model, idx: np.ndarray) -> None:
    """The wind of the episodes just started in sub-envs ``idx`` (drawn after the kernel: a
    reset does not use it)."""
    if model.wind_on and idx.shape[0]:
        state.wind[idx] = ref._draw_wind(state.key[idx], model)


def reset_info(state, model, idx: np.ndarray | None = None) -> dict:
    """``sim.reset_info`` computed by the kernel (the same values the autoreset writes)."""
    n = state.n
    fout = np.empty((n, N_INFO_FLOAT))
    bout = np.empty((n, N_INFO_BOOL), dtype=np.bool_)
    pending = np.ones(n, dtype=np.bool_) if idx is None else _mask(n, idx)
    _run(state, INFO, False, _kernel_args(state, model, state.head, _NO_ACTION, fout, bout,
                                          np.empty(n, dtype=np.bool_), pending, _NO_KEYS, _NO_KEYS, _NO_KEYS))
    if idx is not None:
        fout, bout = fout[idx], bout[idx]
    return observation.info_dict(fout, bout, reward.TERMS)


def step_arrays(state, model, action: np.ndarray, autoreset: tuple | None = None, final: tuple | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the step: the float and bool info blocks ``(N, N_INFO_FLOAT)``, ``(N, N_INFO_BOOL)``
    and whether each sub-env's episode ended.

    ``autoreset``: ``(pending, base_keys, episode)``: without
    ``final``, resets the sub-envs ``pending`` marks instead of stepping them (see
    :func:`step_autoreset`); with ``final`` (``(ffin, bfin, final_obs)``, shaped like the
    blocks and the observations; ``pending`` unused), resets the sub-envs whose episode ends
    now, after their step, and writes their step's rows into ``final`` (see
    :func:`step_same_step`). An autoreset starts the sub-env's next episode as its last one
    started: the same horizon and the same replayed track, or none."""
    m = model
    n = state.n
    pending, base, episode = (_NO_PENDING, _NO_KEYS, _NO_KEYS) if autoreset is None else autoreset
    ep_len_new, replay_new = 0, -1  # (an explicit reset's; an autoreset keeps the sub-env's own)
    fout = np.empty((n, N_INFO_FLOAT))
    bout = np.empty((n, N_INFO_BOOL), dtype=np.bool_)
    done = np.empty(n, dtype=np.bool_)
    state.obs_buf = np.empty_like(state.obs_buf)  # every row is written by the kernel
    state.obs_given = False
    mode, pending, final = (STEP, pending, _NO_FINAL) if final is None else (SAME, _NO_PENDING, final)
    h = (state.head - 1) % m.params.H  # the ring's head after the step
    threaded = _threads_for(compiled(m, state), n)
    args = _kernel_args(state, m, h, action, fout, bout, done, pending, _NO_KEYS, base, episode, ep_len_new,
                        replay_new, final)
    if threaded:  # the autoresets with the steps, chunk by chunk
        _run(state, mode, True, args)
    else:  # the autoresets and the steps touch different sub-envs: either kernel may go first
        if pending.shape[0] and pending.any():
            _run(state, NEXT, False, args)
        _run(state, mode, False, args)
        if mode == SAME and done.any():  # reset right after their step: ``done`` as ``pending``
            _run(state, NEXT, False, _kernel_args(state, m, h, action, fout, bout, done, done, _NO_KEYS, base,
                                                  episode, ep_len_new, replay_new, final))
    state.head = h
    return fout, bout, done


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
    """``sim.check_action``'s finiteness check and clip of a float ``(N, act_dim)`` array, in one pass."""
    out = np.empty(a.shape, dtype=np.float64)
    if not first_use(_clip_actions)(a, out):
        raise ValueError("action contains NaN or inf")
    return out


def step(state, model, action: np.ndarray):
    """``sim.step`` through the kernel: reward, terminated, truncated and the info arrays."""
    fout, bout, _ = step_arrays(state, model, action)
    return fout[:, F_REW], bout[:, B_TERM], bout[:, B_TRUNC], observation.info_dict(fout, bout, reward.TERMS)


def step_autoreset(state, model, action: np.ndarray, pending: np.ndarray, base_keys: np.ndarray,
                   episode: np.ndarray):
    """:func:`step` with the vector env's next-step autoreset in the same kernel pass (threaded) or a
    reset kernel call beside it (serial, when any is pending): the sub-envs ``pending`` marks are
    reset instead of stepped (their ``episode`` counters advanced, keys
    ``rng.episode_keys(base_keys, episode)``, the horizon and replayed track of their last
    episode), and their rows of the info hold their reset info with zero reward and flags: what
    stepping every sub-env and then resetting these would return.

    Returns:
        reward, terminated, truncated, the info arrays, and terminated or truncated (a new
        array: the next step's ``pending``).
    """
    fout, bout, done = step_arrays(state, model, action, (pending, base_keys, episode))
    _draw_wind(state, model, np.flatnonzero(pending))
    info = observation.info_dict(fout, bout, reward.TERMS)
    return fout[:, F_REW], bout[:, B_TERM], bout[:, B_TRUNC], info, done


def step_same_step(state, model, action: np.ndarray, base_keys: np.ndarray, episode: np.ndarray):
    """The step with the vector env's same-step autoreset in the same kernel pass (threaded) or a
    reset kernel call after it (serial, when an episode ended): every sub-env is stepped, and
    those whose episode ends are reset right after (their ``episode`` counters advanced, keys
    ``rng.episode_keys(base_keys, episode)``, the horizon and replayed track of their last
    episode): what stepping every sub-env and then resetting the ended ones gives.

    Returns:
        ``(fout, bout, done, ffin, bfin, final_obs)``: the info blocks (the reset info in the
        rows of the ended sub-envs), terminated or truncated, and the ended sub-envs' step
        blocks and last observation (float32) in their rows (the other rows of ``ffin`` and
        ``bfin`` are the step's own, those of ``final_obs`` undefined).
    """
    n = state.n
    ffin, bfin = np.empty((n, N_INFO_FLOAT)), np.empty((n, N_INFO_BOOL), dtype=np.bool_)
    fobs = np.empty_like(state.obs_buf)
    fout, bout, done = step_arrays(state, model, action, (_NO_PENDING, base_keys, episode),
                                   (ffin, bfin, fobs))
    if done.any():
        keep = ~done
        ffin[keep] = fout[keep]
        bfin[keep] = bout[keep]
        _draw_wind(state, model, np.flatnonzero(done))
    else:
        ffin, bfin = fout, bout
    return fout, bout, done, ffin, bfin, fobs


def step_single(state, model, action: list[float]):
    """``sim.step_single`` through the kernel (N = 1): Python scalars and the single env's info."""
    fout, bout, _ = step_arrays(state, model, np.array([action], dtype=np.float64))
    f = fout[0].tolist()
    b = bout[0].tolist()
    return f[F_REW], b[B_TERM], b[B_TRUNC], observation.info_single(f, b, reward.TERMS, fout[0])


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
