"""The exogenous prey routes, one episode at a time: the compiled twin of ``core.scenarios``'
lazy evaluation (``route_params`` at reset, ``route_block`` as the episode reaches its samples).

The kernels read and write the arrays ``route_params`` returns, in its layout, so the compiled
backend keeps the route state where the NumPy backend keeps it. :func:`params_one` fills row
``i`` with what ``route_params`` gives for that episode's key; :func:`positions_one` evaluates
one block of samples of row ``i`` like ``route_block`` (the random route continues from and
updates ``carry[i]``).

What is exact (``tests/test_numba_routes.py`` compares every item bit for bit, as integers):

* integers: ``first_k``, the road grid's legs (row, direction, length), the active piece;
* every float parameter of every scenario (``t_start``, ``leg``, ``amp``, ``w``, ``phase``,
  ``mean``, ``carry``, ``cyc``, ``heading``) and the paper and stop-and-go positions: the
  reference uses only ``+ - * /``, ``sqrt``, ``floor``, ``ceil``, ``min``, ``max``, ``cos``,
  ``sin`` (the C library's equal NumPy's for these) and ``arctan2`` of axis-aligned vectors
  (exact multiples of pi/2 either way), and the kernels repeat its operations in its order:
  running sums for its ``cumsum``, NumPy's pairwise summation for ``rel.sum(-1)``, derived
  constants computed in Python by :func:`pack_options` with the reference's expressions;
* the random route's positions and ``carry`` wherever NumPy's ``einsum`` adds the components
  in the order modelled here, that of its dot-product kernel on two-lane vectors with separate
  multiply and add (so on the x86-64 build this was written on, whose kernel is compiled for
  the SSE baseline; :func:`einsum_order_matches` checks the running NumPy). Another build may
  add them in another order (wider or fused vectors): the positions then differ by rounding
  only, and the test bounds them instead.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from uav_chase_env.core import scenarios
from uav_chase_env.core.numba_kernels import ops
from uav_chase_env.core.numba_kernels.rng import stream_salt, uniform_at
from uav_chase_env.core.rng import Stream

SCENARIO_CODE = {"paper": 0, "random": 1, "stop_and_go": 2}
ROUTE_FIELDS = ("t_start", "first_k", "leg", "amp", "w", "phase", "mean", "carry", "cyc", "heading",
                "resume")

#: Length of a row of the paper route's ``resume`` array (compiled backend only): where the
#: leg-by-leg construction of an episode's route stopped (see :func:`params_one`).
RESUME_LEN = 10

# dtype and ndim of each field; a scenario without the field gets a (1, ...) dummy of this kind
# so that every scenario's tuple has one Numba type (one compilation for all of them).
_FIELD_KIND = {
    "t_start": (np.float64, 2), "first_k": (np.int64, 2), "leg": (np.float64, 3),
    "amp": (np.float64, 3), "w": (np.float64, 3), "phase": (np.float64, 3),
    "mean": (np.float64, 2), "carry": (np.float64, 2), "cyc": (np.float64, 3),
    "heading": (np.float64, 2), "resume": (np.float64, 2),
}

# Module-level NumPy scalars and ints are frozen into the compiled code as constants.
_SALT_ROUTE = stream_salt(Stream.ROUTE)
_SALT_ROUTE_B = stream_salt(Stream.ROUTE_B)
_CAP_MARGIN = scenarios._SAMPLE_CAP_MARGIN
_TWO_PI = 2 * math.pi

# pack_options layouts. Derived constants are computed here in Python, with the reference's
# expressions, so that the kernels use the very same doubles.
# paper: the 7 options, then radius, v_turn**2, 2 accel, 0.5 accel, arc duration, v_turn/radius
_P_BLOCK, _P_ROWS, _P_EAST, _P_VERT, _P_VT, _P_VMAX, _P_ACC = range(7)
_P_RADIUS, _P_VT2, _P_2ACC, _P_HALF_ACC, _P_T_ARC, _P_OMEGA = range(7, 13)
# random: the 4 options, then 2 pi bandwidth, 0.5 v_max, accel_max / sqrt(2), sqrt(2)
_R_VMAX, _R_AMAX, _R_BW, _R_NC, _R_W_SCALE, _R_HALF_VMAX, _R_AMAX_S2, _R_S2 = range(8)
# stop_and_go: the options (pairs as two entries, heading_random as 0/1), then the spans and 0.5 accel
_S_ACC, _S_VMIN, _S_VMAX, _S_CLO, _S_CHI, _S_SLO, _S_SHI, _S_HEAD = range(8)
_S_DV, _S_DC, _S_DS, _S_HALF_ACC = range(8, 12)


def leg_major(leg: np.ndarray) -> np.ndarray:
    """The paper route's ``(N, 11, legs)`` table stored leg by leg: same shape and values, but
    the 11 numbers of one leg adjacent in memory (a copy unless it already is)."""
    if leg.transpose(0, 2, 1).flags.c_contiguous:
        return leg
    return np.ascontiguousarray(leg.transpose(0, 2, 1)).transpose(0, 2, 1)


def to_kernel_layout(route: dict) -> dict:
    """``route`` with its ``leg`` table (if any) replaced by :func:`leg_major`, in place."""
    if "leg" in route:
        route["leg"] = leg_major(route["leg"])
    return route


def route_tuple(route: dict) -> tuple:
    """The route arrays in :data:`ROUTE_FIELDS` order, as the kernels take them.

    The paper route's ``leg`` table goes in as ``(N, legs, 11)``, the transpose of the
    ``route_params`` layout: a block of samples reads one leg's numbers, which then share one
    or two cache lines instead of lying 24 doubles apart (the table of a sub-env was last read
    thousands of sub-envs ago, so each line is a miss).

    Args:
        route: a ``route_params``-shaped dict of ``(N, ...)`` arrays (one scenario's fields),
            its ``leg`` table stored leg by leg (:func:`to_kernel_layout`).

    Returns:
        The dict's own arrays (no copy: kernel writes land in them); a field the scenario lacks
        is a small zero array of the field's dtype and ndim.

    Raises:
        ValueError: if a field has the wrong dtype or number of dimensions, or ``leg`` is not
            stored leg by leg.
    """
    out = []
    for name in ROUTE_FIELDS:
        dtype, ndim = _FIELD_KIND[name]
        if name not in route:
            out.append(np.zeros((1,) * ndim, dtype=dtype))
            continue
        arr = route[name]
        if not isinstance(arr, np.ndarray) or arr.dtype != dtype or arr.ndim != ndim:
            raise ValueError(
                f"invalid route[{name!r}]: expected a {ndim}-D {np.dtype(dtype).name} array, got "
                f"{getattr(arr, 'ndim', '?')}-D {getattr(arr, 'dtype', type(arr).__name__)}"
            )
        if name == "leg":
            arr = arr.transpose(0, 2, 1)
            if not arr.flags.c_contiguous:
                raise ValueError("route['leg'] must be stored leg by leg: see to_kernel_layout")
        out.append(arr)
    return tuple(out)


def pack_options(scenario: str, opt: dict) -> np.ndarray:
    """The scenario's numeric options (and constants derived from them) as a float64 vector.

    The layout is this module's (the ``_P_``, ``_R_``, ``_S_`` indices): booleans as 0/1,
    (low, high) pairs as two entries.

    Args:
        scenario: one of :data:`SCENARIO_CODE`.
        opt: scenario options (validated again here; defaults fill missing keys).

    Raises:
        ValueError: for a scenario without a lazy route or invalid options.
    """
    if scenario not in SCENARIO_CODE:
        raise ValueError(f"invalid scenario={scenario!r}: compiled routes exist for {sorted(SCENARIO_CODE)}")
    o = scenarios.validate_options(scenario, opt)
    if scenario == "paper":
        v_t, acc = o["v_turn"], o["accel"]
        radius = v_t**2 / acc
        vals = [o["block"], o["n_rows"], o["max_east_blocks"], o["max_vertical_blocks"], v_t,
                o["v_max"], acc, radius, v_t**2, 2 * acc, 0.5 * acc, 0.5 * math.pi * radius / v_t,
                v_t / radius]
    elif scenario == "random":
        s2 = math.sqrt(2.0)
        vals = [o["v_max"], o["accel_max"], o["bandwidth"], o["n_components"],
                2 * math.pi * o["bandwidth"], 0.5 * o["v_max"], o["accel_max"] / s2, s2]
    else:
        (c_lo, c_hi), (s_lo, s_hi) = o["cruise_time"], o["stop_time"]
        vals = [o["accel"], o["v_min"], o["v_max"], c_lo, c_hi, s_lo, s_hi,
                1.0 if o["heading_random"] else 0.0, o["v_max"] - o["v_min"], c_hi - c_lo,
                s_hi - s_lo, 0.5 * o["accel"]]
    return np.array(vals, dtype=np.float64)


def einsum_order_matches(n_components: int, trials: int = 64) -> bool:
    """Whether the running NumPy's ``einsum`` adds the random route's ``n_components`` terms in
    the order :func:`positions_one` follows (tried on random parameters); if not, the random
    route's positions agree with NumPy's up to rounding only.

    Args:
        n_components: the random scenario's ``n_components``.
        trials: number of random (component set, time) cases tried.
    """
    gen = np.random.default_rng(n_components)
    amp = gen.random((trials, 2, n_components))
    w = 2.0 * gen.random((trials, 2, n_components))
    phase = 6.0 * gen.random((trials, 2, n_components))
    t = 40.0 * gen.random((trials, 4))
    # The expression of scenarios._random_block.
    want = np.einsum("mac,mtac->mta", amp, np.cos(w[:, None] * t[:, :, None, None] + phase[:, None]))
    return bool(np.array_equal(want, _dot_rows(amp, w, phase, t)))


# --------------------------------------------------------------------------- shared pieces
# np.minimum / np.maximum (no NaNs here): the second operand only if strictly better.
_min, _max = ops.minimum, ops.maximum


@numba.njit(inline="always", cache=True)
def _piece_at(t_start, first_k, i, started, k, cap, dt):
    """The piece of episode ``i`` active at sample ``k`` and the time into it.

    Advances ``started`` (pieces started by sample ``min(k, cap)``; samples only move forward
    within a block) and returns it with the active piece, clipped to the table, and
    ``k * dt - t_start[piece]``."""
    n_pieces = t_start.shape[1]
    q = min(k, cap)
    while started < n_pieces and first_k[i, started] <= q:
        started += 1
    piece = min(max(started - 1, 0), n_pieces - 1)
    return started, piece, k * dt - t_start[i, piece]


@numba.njit(inline="always", cache=True)
def _first_sample(t, dt, cap):
    """``scenarios._first_samples`` for one piece start ``t``: smallest ``k`` with
    ``k * dt >= t``, clipped to ``cap``."""
    lim = _min(t / dt, float(cap))
    c = np.ceil(lim)
    if (c - 1.0) * dt >= t:
        c = c - 1.0
    if c * dt < t:
        c = c + 1.0
    return np.int64(_min(_max(c, 0.0), float(cap)))


@numba.njit(inline="always", cache=True)
def _trapezoid(tau, v0, v_pk, half_acc, t_acc, t_cruise):
    """``scenarios._trapezoid_distance`` for one sample (``half_acc`` = ``0.5 * accel``)."""
    ta = _min(tau, t_acc)
    s = v0 * ta + half_acc * (ta * ta)
    tc = _min(_max(tau - t_acc, 0.0), t_cruise)
    s = s + v_pk * tc
    td = _min(_max(tau - t_acc - t_cruise, 0.0), t_acc)
    if tau > t_acc + t_cruise:
        return s + (v_pk * td - half_acc * (td * td))
    return s + 0.0  # np.where's other branch is added too (it only matters for -0.0)


@numba.njit(inline="always", cache=True)
def _started(first_k, i, q):
    """How many pieces of episode ``i`` start at or before sample ``q`` (bisect right)."""
    lo, hi = 0, first_k.shape[1]
    while lo < hi:
        mid = (lo + hi) >> 1
        if first_k[i, mid] <= q:
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(cache=True)
def _fill_first_k(t_start, first_k, i, dt, cap):
    for p in range(t_start.shape[1]):
        first_k[i, p] = _first_sample(t_start[i, p], dt, cap)


# --------------------------------------------------------------------------- paper
@numba.njit(inline="always", cache=True)
def _axis_atan2(y, x):
    """``math.atan2(y, x)``, with its IEEE special cases for a zero argument answered without
    the library call (about 30 ns, and a route's reset takes one per leg): the road grid's
    arcs start at axis-aligned radii, so one component is a (signed) zero."""
    if y == 0.0 and x > 0.0:
        return y  # +-0
    if y == 0.0 and x < 0.0:
        return math.copysign(math.pi, y)
    if x == 0.0 and y > 0.0:
        return 0.5 * math.pi
    if x == 0.0 and y < 0.0:
        return -0.5 * math.pi
    return math.atan2(y, x)


@numba.njit(inline="always", cache=True)
def _paper_leg(key, leg, row, n_rows, n_east, n_vert, block):
    """Direction, displacement and the row after leg ``leg`` (``scenarios._paper_route``)."""
    u0 = uniform_at(key, _SALT_ROUTE, 3 * leg)
    if n_rows == 1 or leg % 2 == 0:
        k = 1 + math.floor(u0 * n_east)
        return 1.0, 0.0, k * block, 0.0, row
    u1 = uniform_at(key, _SALT_ROUTE, 3 * leg + 1)
    up_room, down_room = n_rows - 1 - row, row
    if up_room == 0:
        go_up = False
    elif down_room == 0:
        go_up = True
    else:
        go_up = u1 < 0.5
    room = up_room if go_up else down_room
    k = 1 + math.floor(u0 * min(room, n_vert))
    sgn = 1.0 if go_up else -1.0
    kb = k * block
    # The reference writes direc * (k * block): 0.0 * kb east-west, sgn * kb north-south.
    return 0.0, sgn, 0.0 * kb, sgn * kb, row + np.int64(sgn * k)


@numba.njit(cache=True)
def _paper_params(key, i, t_start, first_k, table, sopt, n_samples, dt, resume):
    """``scenarios._paper_route`` for episode ``i``: the legs' table, piece start times and
    first samples, streamed leg by leg (:func:`_paper_legs`). With a ``resume`` array of
    ``RESUME_LEN`` columns only the start is made, and the legs are built as samples reach
    them; otherwise all of them now."""
    block, n_rows = sopt[_P_BLOCK], np.int64(sopt[_P_ROWS])
    n_east, n_vert = np.int64(sopt[_P_EAST]), np.int64(sopt[_P_VERT])
    cap = n_samples + _CAP_MARGIN
    row = np.int64(math.floor(uniform_at(key, _SALT_ROUTE, 2) * n_rows))
    # Corner l (cx, cy), corner l + 1 (nx, ny) and the direction of leg l (dx, dy) are all the
    # next leg and the turn after it need. Corners are running sums of the displacements, as
    # the reference's cumsum.
    cx, cy = 0.0, row * block
    dx, dy, ex, ey, row = _paper_leg(key, 0, row, n_rows, n_east, n_vert, block)
    t_start[i, 0] = 0.0
    first_k[i, 0] = _first_sample(0.0, dt, cap)
    for q in range(1, t_start.shape[1]):
        first_k[i, q] = cap + 1  # not built yet: no sample reaches the piece
    start = (np.int64(0), row, cx, cy, cx + ex, cy + ey, dx, dy, 0.0, 0.0)
    if resume.shape[1] == RESUME_LEN:
        _store_resume(resume, i, start)
    else:
        _paper_legs(key, i, t_start, first_k, table, sopt, dt, cap, cap, start)


@numba.njit(inline="always", cache=True)
def _store_resume(resume, i, st):
    leg, row, cx, cy, nx, ny, dx, dy, trim_s, t_run = st
    resume[i, 0], resume[i, 1], resume[i, 2], resume[i, 3], resume[i, 4] = leg, row, cx, cy, nx
    resume[i, 5], resume[i, 6], resume[i, 7], resume[i, 8], resume[i, 9] = ny, dx, dy, trim_s, t_run


@numba.njit(cache=True)
def _paper_legs(key, i, t_start, first_k, table, sopt, dt, cap, q_last, st):
    """Build legs of episode ``i`` from the loop state ``st`` (next leg, grid row, corners
    ``cx, cy, nx, ny``, direction ``dx, dy``, trim at the leg's start, running time) until the
    next leg's straight starts after sample ``q_last`` (all legs for ``q_last >= cap``), and
    return the advanced state. Each leg writes its table row and the start times and first
    samples of its arc and of the next straight, as the reference's whole-route arrays have
    them; the same operations in the same order, so bit for bit its values."""
    n_legs = table.shape[1]  # (N, legs, 11): see route_tuple
    block, n_rows = sopt[_P_BLOCK], np.int64(sopt[_P_ROWS])
    n_east, n_vert = np.int64(sopt[_P_EAST]), np.int64(sopt[_P_VERT])
    v_t, v_max, acc = sopt[_P_VT], sopt[_P_VMAX], sopt[_P_ACC]
    radius, v_t2, two_acc = sopt[_P_RADIUS], sopt[_P_VT2], sopt[_P_2ACC]
    t_arc_turn, omega_turn = sopt[_P_T_ARC], sopt[_P_OMEGA]
    leg, row, cx, cy, nx, ny, dx, dy, trim_s, t_run = st
    leg, row = np.int64(leg), np.int64(row)
    while leg < n_legs and first_k[i, 2 * leg] <= q_last:
        last = leg == n_legs - 1
        turns = 0.0
        d1x, d1y, e1x, e1y = 0.0, 0.0, 0.0, 0.0
        if not last:
            d1x, d1y, e1x, e1y, row = _paper_leg(key, leg + 1, row, n_rows, n_east, n_vert, block)
            turns = d1x * dy * -1 + dx * d1y
        turning = abs(turns) > 0.5
        trim_e = radius if turning else 0.0
        seg_x, seg_y = nx - cx, ny - cy
        straight = math.sqrt(seg_x * seg_x + seg_y * seg_y) - trim_s - trim_e
        if last:
            straight = 1e9
        v_pk = _min(math.sqrt(v_t2 + acc * straight), v_max)
        t_acc = (v_pk - v_t) / acc
        d_acc = (v_pk * v_pk - v_t2) / two_acc
        t_cr = _max(straight - 2 * d_acc, 0.0) / v_pk
        table[i, leg, 0] = v_pk
        table[i, leg, 1] = t_acc
        table[i, leg, 2] = t_cr
        table[i, leg, 3] = cx + dx * trim_s
        table[i, leg, 4] = cy + dy * trim_s
        table[i, leg, 5] = dx
        table[i, leg, 6] = dy
        t_run = t_run + (2 * t_acc + t_cr)
        if last:
            for q in range(7, 11):
                table[i, leg, q] = 0.0
            leg += 1
            break
        t_start[i, 2 * leg + 1] = t_run
        first_k[i, 2 * leg + 1] = _first_sample(t_run, dt, cap)
        # The quarter circle after leg l: its centre lies a radius to the side of the point a
        # radius before corner l + 1.
        bx, by = nx - radius * dx, ny - radius * dy
        rt = radius * turns
        ctr_x, ctr_y = bx + rt * -dy, by + rt * dx
        table[i, leg, 7] = ctr_x
        table[i, leg, 8] = ctr_y
        table[i, leg, 9] = _axis_atan2(by - ctr_y, bx - ctr_x)
        table[i, leg, 10] = turns * omega_turn
        t_run = t_run + (t_arc_turn if turning else 0.0)
        t_start[i, 2 * leg + 2] = t_run
        first_k[i, 2 * leg + 2] = _first_sample(t_run, dt, cap)
        cx, cy, nx, ny = nx, ny, nx + e1x, ny + e1y
        dx, dy = d1x, d1y
        trim_s = trim_e
        leg += 1
    return leg, row, cx, cy, nx, ny, dx, dy, trim_s, t_run


@numba.njit(cache=True)
def _paper_positions(key, t_start, first_k, table, resume, i, first, n, sopt, n_samples, dt, out):
    v_t, radius, half_acc = sopt[_P_VT], sopt[_P_RADIUS], sopt[_P_HALF_ACC]
    cap = n_samples + _CAP_MARGIN
    if resume.shape[1] == RESUME_LEN:  # build the legs the block reaches (_paper_params)
        st = (np.int64(resume[i, 0]), np.int64(resume[i, 1]), resume[i, 2], resume[i, 3], resume[i, 4],
              resume[i, 5], resume[i, 6], resume[i, 7], resume[i, 8], resume[i, 9])
        _store_resume(resume, i, _paper_legs(key, i, t_start, first_k, table, sopt, dt, cap,
                                              min(first + n - 1, cap), st))
    started = _started(first_k, i, min(first, cap))
    for j in range(n):
        started, piece, tau = _piece_at(t_start, first_k, i, started, first + j, cap, dt)
        leg = piece // 2
        if piece % 2 == 1:
            theta = table[i, leg, 9] + table[i, leg, 10] * tau
            out[j, 0] = table[i, leg, 7] + radius * math.cos(theta)
            out[j, 1] = table[i, leg, 8] + radius * math.sin(theta)
        else:
            s = _trapezoid(tau, v_t, table[i, leg, 0], half_acc, table[i, leg, 1], table[i, leg, 2])
            out[j, 0] = table[i, leg, 3] + table[i, leg, 5] * s
            out[j, 1] = table[i, leg, 4] + table[i, leg, 6] * s


# --------------------------------------------------------------------------- random
@numba.njit(inline="always", cache=True)
def _term(x, y, use_y, c):
    return x[c] * y[c] if use_y else x[c]


@numba.njit(cache=True)
def _pairwise_leaf(x, y, use_y, lo, n):
    """NumPy's ``pairwise_sum`` of ``n <= 128`` terms: a plain running sum below 8 terms,
    else eight interleaved running sums combined as a tree, then the remainder."""
    if n < 8:
        res = 0.0
        for c in range(lo, lo + n):
            res += _term(x, y, use_y, c)
        return res
    r0 = _term(x, y, use_y, lo)
    r1 = _term(x, y, use_y, lo + 1)
    r2 = _term(x, y, use_y, lo + 2)
    r3 = _term(x, y, use_y, lo + 3)
    r4 = _term(x, y, use_y, lo + 4)
    r5 = _term(x, y, use_y, lo + 5)
    r6 = _term(x, y, use_y, lo + 6)
    r7 = _term(x, y, use_y, lo + 7)
    c = 8
    while c < n - n % 8:
        b = lo + c
        r0 += _term(x, y, use_y, b)
        r1 += _term(x, y, use_y, b + 1)
        r2 += _term(x, y, use_y, b + 2)
        r3 += _term(x, y, use_y, b + 3)
        r4 += _term(x, y, use_y, b + 4)
        r5 += _term(x, y, use_y, b + 5)
        r6 += _term(x, y, use_y, b + 6)
        r7 += _term(x, y, use_y, b + 7)
        c += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while c < n:
        res += _term(x, y, use_y, lo + c)
        c += 1
    return res


@numba.njit(cache=True)
def _pairwise(x, y, use_y, n):
    """NumPy's pairwise summation (``add.reduce`` along a contiguous axis) of ``x[:n]``, or of
    ``x * y`` there if ``use_y``, in its order: above 128 terms the sum of the two halves (the
    first a multiple of 8 long), each summed the same way.

    The halving is an explicit stack, not recursion: a recursive function loaded from Numba's
    cache crashes (numba/numba#6061); it is only allocated beyond 128 terms.
    """
    if n <= 128:
        return _pairwise_leaf(x, y, use_y, np.int64(0), n)
    depth_max = 64  # halving from at most 2**63 terms
    st_lo = np.empty(depth_max, np.int64)
    st_n = np.empty(depth_max, np.int64)
    st_stage = np.empty(depth_max, np.int64)
    st_left = np.empty(depth_max)
    st_lo[0], st_n[0], st_stage[0] = 0, n, 0
    depth, ret = 1, 0.0
    while depth > 0:
        top = depth - 1
        f_lo, f_n = st_lo[top], st_n[top]
        if f_n <= 128:
            ret = _pairwise_leaf(x, y, use_y, f_lo, f_n)
            depth -= 1
            continue
        half = f_n // 2
        half -= half % 8
        if st_stage[top] == 0:  # sum the first half
            st_stage[top] = 1
            st_lo[depth], st_n[depth], st_stage[depth] = f_lo, half, 0
            depth += 1
        elif st_stage[top] == 1:  # keep it, sum the second half
            st_left[top] = ret
            st_stage[top] = 2
            st_lo[depth], st_n[depth], st_stage[depth] = f_lo + half, f_n - half, 0
            depth += 1
        else:
            ret = st_left[top] + ret
            depth -= 1
    return ret


@numba.njit(inline="always", cache=True)
def _product(amp, w, phase, i, a, c, t):
    return amp[i, a, c] * math.cos(w[i, a, c] * t + phase[i, a, c])


@numba.njit(inline="always", cache=True)
def _lane_dot(amp, w, phase, i, a, t, nc):
    """``sum_c amp * cos(w t + phase)`` in the order of NumPy's einsum kernel
    (``sum_of_products_contig_contig_outstride0_two`` with two-lane vectors and unfused
    multiply-add): lanes take alternate terms, blocks of 8 are added last-to-first, then the
    remaining pairs; finally the two lanes are added."""
    l0, l1 = 0.0, 0.0
    c = 0
    while nc - c >= 8:
        b0 = _product(amp, w, phase, i, a, c + 6, t) + l0
        b1 = _product(amp, w, phase, i, a, c + 7, t) + l1
        b0 = _product(amp, w, phase, i, a, c + 4, t) + b0
        b1 = _product(amp, w, phase, i, a, c + 5, t) + b1
        b0 = _product(amp, w, phase, i, a, c + 2, t) + b0
        b1 = _product(amp, w, phase, i, a, c + 3, t) + b1
        l0 = _product(amp, w, phase, i, a, c, t) + b0
        l1 = _product(amp, w, phase, i, a, c + 1, t) + b1
        c += 8
    while c < nc:
        l0 = _product(amp, w, phase, i, a, c, t) + l0
        # A lane past the end holds 0 * 0.
        l1 = (_product(amp, w, phase, i, a, c + 1, t) if c + 1 < nc else 0.0) + l1
        c += 2
    return l0 + l1


@numba.njit(cache=True)
def _random_params(key, i, amp, w, phase, mean, carry, sopt):
    nc = amp.shape[2]
    w_scale, amax_s2, s2 = sopt[_R_W_SCALE], sopt[_R_AMAX_S2], sopt[_R_S2]
    # u has shape (2, nc, 3): the draw of (axis a, component c, q) is at flat 3 (a nc + c) + q.
    for a in range(2):
        for c in range(nc):
            base = 3 * (a * nc + c)
            w[i, a, c] = w_scale * (0.2 + 0.8 * uniform_at(key, _SALT_ROUTE, base))
            phase[i, a, c] = _TWO_PI * uniform_at(key, _SALT_ROUTE, base + 1)
            amp[i, a, c] = 0.2 + 0.8 * uniform_at(key, _SALT_ROUTE, base + 2)  # rel, scaled below
    v_mean = sopt[_R_HALF_VMAX] * uniform_at(key, _SALT_ROUTE_B, 0)
    ang = _TWO_PI * uniform_at(key, _SALT_ROUTE_B, 1)
    mean[i, 0] = v_mean * math.cos(ang)
    mean[i, 1] = v_mean * math.sin(ang)
    for a in range(2):
        rel, wa = amp[i, a], w[i, a]
        # One call site with a run-time flag: Numba would compile a copy per literal flag.
        c_v, c_a = 0.0, 0.0
        for use_y in range(2):
            total = _pairwise(rel, wa, use_y == 1, nc)
            if use_y == 0:
                c_v = (sopt[_R_VMAX] - v_mean) / s2 / total  # rel.sum(-1)
            else:
                c_a = amax_s2 / total  # (rel * w).sum(-1)
        gain = _min(c_v, c_a)
        for c in range(nc):
            rel[c] = gain * rel[c]
    carry[i, 0] = 0.0
    carry[i, 1] = 0.0


@numba.njit(cache=True)
def _random_positions(amp, w, phase, mean, carry, i, first, n, dt, out):
    nc = amp.shape[2]
    # A running sum of velocity * dt from the carried position, as the reference's cumsum
    # over [carry, v(first) dt, v(first + 1) dt, ...]; the einsum's output starts at zero.
    x, y = carry[i, 0], carry[i, 1]
    out[0, 0], out[0, 1] = x, y
    for j in range(1, n):
        t = np.float64(first + j - 1) * dt
        vx = mean[i, 0] + (0.0 + _lane_dot(amp, w, phase, i, 0, t, nc))
        vy = mean[i, 1] + (0.0 + _lane_dot(amp, w, phase, i, 1, t, nc))
        x = x + vx * dt
        y = y + vy * dt
        out[j, 0], out[j, 1] = x, y
    carry[i, 0], carry[i, 1] = x, y


@numba.njit(cache=True)
def _dot_rows(amp, w, phase, t):
    """``einsum("mac,mtac->mta", amp, cos(w t + phase))`` by :func:`_lane_dot` (the probe of
    :func:`einsum_order_matches`)."""
    m, nt = amp.shape[0], t.shape[1]
    out = np.empty((m, nt, 2))
    for r in range(m):
        for s in range(nt):
            for a in range(2):
                out[r, s, a] = 0.0 + _lane_dot(amp, w, phase, r, a, t[r, s], amp.shape[2])
    return out


# --------------------------------------------------------------------------- stop and go
@numba.njit(cache=True)
def _stop_and_go_params(key, i, t_start, first_k, cyc, heading, sopt, n_samples, dt):
    n_cyc = cyc.shape[1]
    acc = sopt[_S_ACC]
    # Running sums of the durations (go, stop, go, ...) and of the distances, as the cumsums.
    t_run, s_run = 0.0, 0.0
    t_start[i, 0] = 0.0
    for c in range(n_cyc):
        v_c = sopt[_S_VMIN] + sopt[_S_DV] * uniform_at(key, _SALT_ROUTE, 3 * c)
        t_cr = sopt[_S_CLO] + sopt[_S_DC] * uniform_at(key, _SALT_ROUTE, 3 * c + 1)
        t_st = sopt[_S_SLO] + sopt[_S_DS] * uniform_at(key, _SALT_ROUTE, 3 * c + 2)
        t_acc = v_c / acc
        dist = v_c * t_acc + v_c * t_cr
        cyc[i, c, 0] = v_c
        cyc[i, c, 1] = t_acc
        cyc[i, c, 2] = t_cr
        cyc[i, c, 3] = dist
        cyc[i, c, 4] = s_run
        s_run = s_run + dist
        t_run = t_run + (2 * t_acc + t_cr)
        t_start[i, 2 * c + 1] = t_run
        t_run = t_run + t_st
        if c + 1 < n_cyc:
            t_start[i, 2 * c + 2] = t_run
    h = _TWO_PI * uniform_at(key, _SALT_ROUTE_B, 0) if sopt[_S_HEAD] != 0.0 else 0.0
    heading[i, 0] = math.cos(h)
    heading[i, 1] = math.sin(h)
    _fill_first_k(t_start, first_k, i, dt, n_samples + _CAP_MARGIN)


@numba.njit(cache=True)
def _stop_and_go_positions(t_start, first_k, cyc, heading, i, first, n, sopt, n_samples, dt, out):
    half_acc = sopt[_S_HALF_ACC]
    cap = n_samples + _CAP_MARGIN
    started = _started(first_k, i, min(first, cap))
    for j in range(n):
        started, piece, tau = _piece_at(t_start, first_k, i, started, first + j, cap, dt)
        c = piece // 2
        s_go = _trapezoid(tau, 0.0, cyc[i, c, 0], half_acc, cyc[i, c, 1], cyc[i, c, 2])
        s = cyc[i, c, 4] + (s_go if piece % 2 == 0 else cyc[i, c, 3])
        out[j, 0] = s * heading[i, 0]
        out[j, 1] = s * heading[i, 1]


# --------------------------------------------------------------------------- entry points
@numba.njit(cache=True)
def params_one(code, key, i, R, sopt, n_samples, dt):
    """Fill row ``i`` of the route arrays with episode ``key``'s parameters.

    Equal to row ``i`` of ``route_params(scenario, keys, n_samples, dt, opt)`` when
    ``keys[i] == key``; the random route's ``carry[i]`` is reset to zero. The arrays' sizes
    (legs, components, cycles) are taken as allocated by ``route_params`` for the same
    ``(scenario, n_samples, dt, opt)``.

    If ``R`` has a ``resume`` array (``RESUME_LEN`` columns; the compiled backend's states
    have one), the paper route is only started: :func:`positions_one` builds its legs as the
    blocks reach them (a 400-step episode reaches at most a third of its 24 legs, a reset
    costs a fraction of the whole table), with the same values; the pieces not built yet
    have ``first_k`` past the sample cap, so that no sample selects them.

    Args:
        code: ``SCENARIO_CODE[scenario]``.
        key: the episode key (``np.uint64``; a signed integer is reinterpreted).
        i: the row to fill.
        R: :func:`route_tuple` of the arrays.
        sopt: :func:`pack_options` of the scenario.
        n_samples: track length the routes are drawn for.
        dt: sample period [s].
    """
    key = np.uint64(key)  # an int64 key would turn the hash's mixed-sign arithmetic into floats
    if code == 0:
        _paper_params(key, i, R[0], R[1], R[2], sopt, n_samples, dt, R[10])
    elif code == 1:
        _random_params(key, i, R[3], R[4], R[5], R[6], R[7], sopt)
    else:
        _stop_and_go_params(key, i, R[0], R[1], R[8], R[9], sopt, n_samples, dt)


@numba.njit(cache=True)
def positions_one(code, key, R, i, first, n, sopt, n_samples, dt, out):
    """Positions of samples ``first .. first + n - 1`` of episode ``i`` into ``out[:n]``.

    Equal to row ``i`` of ``route_block(scenario, params, rows, first, n, n_samples, dt, opt)``.
    Blocks of an episode go in order from sample 0, each starting at the previous one's last
    sample; the random route continues from ``carry[i]`` and leaves its last position there.

    Args:
        code: ``SCENARIO_CODE[scenario]``.
        key: the episode key (the paper route builds its legs as the blocks reach them).
        R: :func:`route_tuple` of the arrays filled by :func:`params_one` (or ``route_params``).
        i: the episode's row.
        first: the block's first sample index.
        n: number of samples (>= 1).
        sopt: :func:`pack_options` of the scenario.
        n_samples: track length the routes were drawn for (sets the sample cap).
        dt: sample period [s].
        out: float64 ``(>= n, 2)`` scratch that receives the positions [m].
    """
    if code == 0:
        _paper_positions(np.uint64(key), R[0], R[1], R[2], R[10], i, first, n, sopt, n_samples, dt,
                         out)
    elif code == 1:
        _random_positions(R[3], R[4], R[5], R[6], R[7], i, first, n, dt, out)
    else:
        _stop_and_go_positions(R[0], R[1], R[8], R[9], i, first, n, sopt, n_samples, dt, out)
