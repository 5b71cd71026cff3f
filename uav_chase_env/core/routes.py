"""The exogenous prey routes (``paper``, ``random``, ``stop_and_go``), written once in column form.

An episode's route is fixed at reset by a few parameters drawn from its key (``core.rng``,
streams ``ROUTE`` and ``ROUTE_B``); its positions are then evaluated in blocks of samples as
the episode reaches them. The model of each scenario is the ``*_cols`` functions below:
elementwise expressions over columns (``core.ops``: NumPy arrays of any shape, or scalars)
and an ``xp`` namespace. Two drivers run them:

* NumPy (:func:`route_params`, :func:`route_block` here): the columns are arrays over episodes,
  legs, components or samples, one call each;
* compiled (``core.numba_kernels.routes``): the same functions compiled with
  ``core.numba_kernels.ops`` as ``xp``, one episode and one sample at a time.

What a driver does itself is what NumPy and compiled code do differently: drawing the uniforms
(``rng.uniform`` for a whole table, ``uniform_at`` for one entry: the same numbers), gathering
a piece's parameters, running sums (piece start times, distances, the random route's
positions), sums over sinusoid components, and finding the piece active at a sample (a sorted
search in NumPy, a forward scan compiled; both count the pieces whose first sample is at or
before it, exact integer arithmetic).

Reproducibility. Each backend reproduces itself bit for bit for a key, and a track evaluated in
blocks of any sizes equals the track evaluated in one block. Between the two backends the
routes agree within a tolerance, not bit for bit: NumPy may round ``cos``, ``sin`` and
``arctan2`` differently from the C library the compiled code calls (SIMD kernels), and it sums
sinusoid components pairwise where the compiled code sums them in order. The prey positions
of the two backends agree within ``1e-9`` relative plus ``1e-9`` m over a whole episode
(:data:`BACKEND_RTOL`, :data:`BACKEND_ATOL`; ``tests/test_numba_routes.py``): a piece start that
rounds across a sample time moves a piece boundary by one sample, where the route is
continuous, so the positions still agree to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from uav_chase_env.core import rng
from uav_chase_env.core.ops import NUMPY
from uav_chase_env.core.rng import Stream

#: Scenarios whose prey follows an exogenous route (evaluated lazily, in blocks of samples).
LAZY = ("paper", "random", "stop_and_go")

#: Agreement of the prey positions between the NumPy and the compiled backend (see above):
#: ``|x_numba - x_numpy| <= BACKEND_ATOL + BACKEND_RTOL |x_numpy|`` [m].
BACKEND_RTOL = 1e-9
BACKEND_ATOL = 1e-9

#: Sample indices are counted up to this bound beyond the track (blocks may run past its end).
SAMPLE_CAP_MARGIN = 4096

#: Numbers per leg of the paper route's ``leg`` table ``(M, legs, LEG_FIELDS)``, in this order:
#: the straight's peak speed, acceleration time, cruise time, start x/y and direction x/y; the
#: quarter circle after it: centre x/y, start angle, angular rate.
LEG_FIELDS = 11
#: Numbers per cycle of the stop-and-go ``cyc`` table: cruise speed, acceleration time, cruise
#: time, distance of the go phase and distance driven before the cycle.
CYC_FIELDS = 5

# pack_options layouts (indices into the float vector the column functions take).
P_BLOCK, P_ROWS, P_EAST, P_VERT, P_VT, P_VMAX, P_ACC = range(7)
R_VMAX, R_AMAX, R_BW = range(3)
S_ACC, S_VMIN, S_VMAX, S_CLO, S_CHI, S_SLO, S_SHI, S_HEAD = range(8)

_TWO_PI = 2 * math.pi
_SQRT2 = math.sqrt(2.0)


def pack_options(scenario: str, opt: Mapping[str, Any]) -> np.ndarray:
    """The scenario's numeric options as the float64 vector the column functions read.

    Args:
        scenario: one of :data:`LAZY`.
        opt: validated options (``scenarios.validate_options``): booleans become 0/1,
            (low, high) pairs two entries, in the ``P_``, ``R_``, ``S_`` order of this module.

    Raises:
        ValueError: if ``scenario`` has no route.
    """
    if scenario == "paper":
        keys = ("block", "n_rows", "max_east_blocks", "max_vertical_blocks", "v_turn", "v_max", "accel")
        vals = [opt[k] for k in keys]
    elif scenario == "random":
        vals = [opt["v_max"], opt["accel_max"], opt["bandwidth"]]
    elif scenario == "stop_and_go":
        (c_lo, c_hi), (s_lo, s_hi) = opt["cruise_time"], opt["stop_time"]
        vals = [opt["accel"], opt["v_min"], opt["v_max"], c_lo, c_hi, s_lo, s_hi,
                1.0 if opt["heading_random"] else 0.0]
    else:
        raise ValueError(f"invalid scenario={scenario!r}: routes exist for {list(LAZY)}")
    return np.array(vals, dtype=np.float64)


# --------------------------------------------------------------------------- shared pieces
def first_sample_cols(xp, t, dt, cap):
    """Smallest sample ``k`` (as a float) with ``k * dt >= t``, clipped to ``[0, cap]``.

    The division rounds, so the result steps once each way to let the very comparison
    ``k * dt >= t`` decide that the samples' times make."""
    c = xp.ceil(xp.minimum(t / dt, cap))
    c = xp.where((c - 1.0) * dt >= t, c - 1.0, c)
    c = xp.where(c * dt < t, c + 1.0, c)
    return xp.clip(c, 0.0, cap)


def trapezoid_cols(xp, tau, v0, v_pk, accel, t_acc, t_cruise):
    """Distance [m] after ``tau`` s on a straight: ``v0`` to ``v_pk`` at ``+accel``, cruise for
    ``t_cruise`` s, back to ``v0`` at ``-accel`` (then constant)."""
    half = 0.5 * accel
    ta = xp.minimum(tau, t_acc)
    s = v0 * ta + half * (ta * ta)
    s = s + v_pk * xp.clip(tau - t_acc, 0.0, t_cruise)
    td = xp.clip(tau - t_acc - t_cruise, 0.0, t_acc)
    return s + xp.where(tau > t_acc + t_cruise, v_pk * td - half * (td * td), 0.0)


# --------------------------------------------------------------------------- paper road grid
def paper_n_legs(n_samples: int, dt: float, c: np.ndarray) -> int:
    """Legs drawn per route: enough for ``n_samples`` samples at top speed, plus three."""
    return int(math.ceil(n_samples * dt * c[P_VMAX] / c[P_BLOCK])) + 3


def paper_vertical(leg: int, c: np.ndarray) -> bool:
    """Whether leg ``leg`` runs north-south (odd legs on a grid of several rows)."""
    return c[P_ROWS] > 1.0 and leg % 2 == 1


def grid_start_cols(xp, u2, c):
    """The route's first row (as a float) from draw ``u[0, 2]``; corner 0 is ``(0, row block)``."""
    return xp.floor(u2 * c[P_ROWS])


def grid_leg_cols(xp, u0, u1, vertical, row, c):
    """One leg on the street grid from draws ``u[leg, 0:2]``: its direction, its displacement
    [m] and the row after it.

    East legs are 1..``max_east_blocks`` blocks; north-south legs (``vertical``) go up or down
    (a coin, unless the route is on the top or bottom row) by 1..``max_vertical_blocks``
    blocks, staying within the rows. Rows are whole numbers held as floats: exact.

    Returns:
        ``(dx, dy, ex, ey, row)``.
    """
    block = c[P_BLOCK]
    if not vertical:
        k = 1.0 + xp.floor(u0 * c[P_EAST])
        return 1.0, 0.0, k * block, 0.0, row
    up_room, down_room = c[P_ROWS] - 1.0 - row, row
    go_up = xp.where(up_room == 0.0, False, xp.where(down_room == 0.0, True, u1 < 0.5))
    room = xp.where(go_up, up_room, down_room)
    k = 1.0 + xp.floor(u0 * xp.minimum(room, c[P_VERT]))
    sgn = xp.where(go_up, 1.0, -1.0)
    return 0.0, sgn, 0.0, sgn * (k * block), row + sgn * k


def turn_cols(dx, dy, d1x, d1y):
    """+1 for a left turn from direction d to d1, -1 for a right turn, 0 straight on."""
    return d1x * dy * -1.0 + dx * d1y


def paper_leg_cols(xp, cx, cy, nx, ny, dpx, dpy, dx, dy, d1x, d1y, last, c):
    """The straight of one leg and the quarter circle that turns into the next.

    The leg runs from corner ``(cx, cy)`` to corner ``(nx, ny)`` in direction ``(dx, dy)``; the
    legs before and after it have directions ``(dpx, dpy)`` and ``(d1x, d1y)`` (zeros where
    there is none). A turn cuts a radius ``v_turn^2 / accel`` off each leg it joins and is
    driven at ``v_turn``; on the straight the prey accelerates at ``accel`` to at most
    ``v_max`` and brakes back to ``v_turn`` for the next turn (the ``last`` leg never ends).

    Returns:
        The leg's table row (see :data:`LEG_FIELDS`), then the straight's and the arc's
        durations [s].
    """
    v_t, v_max, acc = c[P_VT], c[P_VMAX], c[P_ACC]
    radius = v_t * v_t / acc
    turn_in = turn_cols(dpx, dpy, dx, dy)
    turn = turn_cols(dx, dy, d1x, d1y)
    trim_s = xp.where(turn_in * turn_in > 0.25, radius, 0.0)
    turning = turn * turn > 0.25
    trim_e = xp.where(turning, radius, 0.0)
    seg_x, seg_y = nx - cx, ny - cy
    straight = xp.where(last, 1e9, xp.sqrt(seg_x * seg_x + seg_y * seg_y) - trim_s - trim_e)
    v_pk = xp.minimum(xp.sqrt(v_t * v_t + acc * straight), v_max)
    t_acc = (v_pk - v_t) / acc
    d_acc = (v_pk * v_pk - v_t * v_t) / (2.0 * acc)
    t_cr = xp.maximum(straight - 2.0 * d_acc, 0.0) / v_pk
    # The arc's centre lies a radius to the side of the point a radius before the corner.
    bx, by = nx - radius * dx, ny - radius * dy
    rt = radius * turn
    ctr_x, ctr_y = bx + rt * -dy, by + rt * dx
    theta0 = xp.arctan2(by - ctr_y, bx - ctr_x)
    omega = turn * (v_t / radius)
    t_arc = xp.where(turning, 0.5 * math.pi * radius / v_t, 0.0)
    return (v_pk, t_acc, t_cr, cx + dx * trim_s, cy + dy * trim_s, dx, dy, ctr_x, ctr_y, theta0,
            omega, 2.0 * t_acc + t_cr, t_arc)


def paper_straight_cols(xp, tau, v_pk, t_acc, t_cr, sx, sy, dx, dy, c):
    """Position ``tau`` s into a leg's straight (its table row's first seven numbers)."""
    s = trapezoid_cols(xp, tau, c[P_VT], v_pk, c[P_ACC], t_acc, t_cr)
    return sx + dx * s, sy + dy * s


def paper_arc_cols(xp, tau, ctr_x, ctr_y, theta0, omega, c):
    """Position ``tau`` s into the quarter circle after a leg (its table row's last four)."""
    radius = c[P_VT] * c[P_VT] / c[P_ACC]
    theta = theta0 + omega * tau
    return ctr_x + radius * xp.cos(theta), ctr_y + radius * xp.sin(theta)


# --------------------------------------------------------------------------- random
def random_component_cols(xp, u0, u1, u2, c):
    """One sinusoid of the band-limited velocity from draws ``u[axis, comp, 0:3]``: angular
    frequency [rad/s] up to ``2 pi bandwidth``, phase [rad] and relative amplitude."""
    w = _TWO_PI * c[R_BW] * (0.2 + 0.8 * u0)
    return w, _TWO_PI * u1, 0.2 + 0.8 * u2


def random_mean_cols(xp, h0, h1, c):
    """Mean speed [m/s] (up to half of ``v_max``) and mean velocity from draws ``ROUTE_B[0:2]``."""
    v_mean = 0.5 * c[R_VMAX] * h0
    ang = _TWO_PI * h1
    return v_mean, v_mean * xp.cos(ang), v_mean * xp.sin(ang)


def random_gain_cols(xp, v_mean, sum_rel, sum_rel_w, c):
    """Scale of an axis' relative amplitudes: the most that keeps the speed below ``v_max``
    and the acceleration below ``accel_max`` whatever the phases (each axis gets a
    ``1/sqrt(2)`` share), given the sums of the relative amplitudes and of amplitude times
    frequency over the components."""
    c_v = (c[R_VMAX] - v_mean) / _SQRT2 / sum_rel
    c_a = c[R_AMAX] / _SQRT2 / sum_rel_w
    return xp.minimum(c_v, c_a)


def sinusoid_cols(xp, amp, w, phase, t):
    """One component's velocity [m/s] at time ``t`` [s]."""
    return amp * xp.cos(w * t + phase)


# --------------------------------------------------------------------------- stop and go
def stop_and_go_n_cycles(n_samples: int, dt: float, c: np.ndarray) -> int:
    """Go/stop cycles drawn per route: enough for ``n_samples`` samples of the shortest cycle."""
    min_cycle = max(c[S_SLO], 0.0) + c[S_CLO] + 2 * c[S_VMIN] / c[S_ACC]
    return int(math.ceil(n_samples * dt / max(min_cycle, dt))) + 2


def stop_and_go_cycle_cols(xp, u0, u1, u2, c):
    """One cycle from draws ``u[cycle, 0:3]``: cruise speed [m/s], acceleration time, cruise
    time, distance [m] of the go phase, and the go and stop durations [s]."""
    acc = c[S_ACC]
    v_c = c[S_VMIN] + (c[S_VMAX] - c[S_VMIN]) * u0
    t_cr = c[S_CLO] + (c[S_CHI] - c[S_CLO]) * u1
    t_st = c[S_SLO] + (c[S_SHI] - c[S_SLO]) * u2
    t_acc = v_c / acc
    return v_c, t_acc, t_cr, v_c * t_acc + v_c * t_cr, 2.0 * t_acc + t_cr, t_st


def stop_and_go_heading_cols(xp, h0, c):
    """Unit vector of the road from draw ``ROUTE_B[0]`` (east unless ``heading_random``)."""
    h = xp.where(c[S_HEAD] != 0.0, _TWO_PI * h0, 0.0)
    return xp.cos(h), xp.sin(h)


def stop_and_go_position_cols(xp, tau, going, v_c, t_acc, t_cr, dist, s_start, hx, hy, c):
    """Position ``tau`` s into the go (``going``) or stop phase of a cycle."""
    s_go = trapezoid_cols(xp, tau, 0.0, v_c, c[S_ACC], t_acc, t_cr)
    s = s_start + xp.where(going, s_go, dist)
    return s * hx, s * hy


# --------------------------------------------------------------------------- NumPy driver
def _exclusive_cumsum(x: np.ndarray) -> np.ndarray:
    """Running sums along axis 1 starting at zero (``[0, x0, x0 + x1, ...]``, same length)."""
    out = np.zeros_like(x)
    np.cumsum(x[:, :-1], axis=1, out=out[:, 1:])
    return out


def _interleaved_starts(first: np.ndarray, second: np.ndarray, n_pieces: int) -> np.ndarray:
    """Start times of pieces alternating between durations ``first`` and ``second``
    ``(M, n)``: running sums from zero, ``n_pieces`` of them."""
    dur = np.empty((first.shape[0], 2 * first.shape[1]))
    dur[:, 0::2], dur[:, 1::2] = first, second
    return _exclusive_cumsum(dur[:, :n_pieces])


def _first_samples(t_start: np.ndarray, dt: float, cap: int) -> np.ndarray:
    return first_sample_cols(NUMPY, t_start, dt, float(cap)).astype(np.int64)


def _paper_params(keys, n_samples, dt, c):
    m = keys.shape[0]
    n_legs = paper_n_legs(n_samples, dt, c)
    u = rng.uniform(keys, Stream.ROUTE, (n_legs, 3))
    direc = np.zeros((m, n_legs + 2, 2))  # a zero direction before the first and after the last
    corner = np.empty((m, n_legs + 1, 2))
    row = grid_start_cols(NUMPY, u[:, 0, 2], c)
    corner[:, 0, 0], corner[:, 0, 1] = 0.0, row * c[P_BLOCK]
    for leg in range(n_legs):  # the row after a leg depends on the row before it
        dx, dy, ex, ey, row = grid_leg_cols(NUMPY, u[:, leg, 0], u[:, leg, 1], paper_vertical(leg, c),
                                            row, c)
        direc[:, leg + 1, 0], direc[:, leg + 1, 1] = dx, dy
        corner[:, leg + 1, 0] = corner[:, leg, 0] + ex
        corner[:, leg + 1, 1] = corner[:, leg, 1] + ey
    last = np.arange(n_legs) == n_legs - 1
    *row_vals, t_go, t_arc = paper_leg_cols(
        NUMPY, corner[:, :-1, 0], corner[:, :-1, 1], corner[:, 1:, 0], corner[:, 1:, 1],
        direc[:, :-2, 0], direc[:, :-2, 1], direc[:, 1:-1, 0], direc[:, 1:-1, 1],
        direc[:, 2:, 0], direc[:, 2:, 1], last, c)
    leg_table = np.empty((m, n_legs, LEG_FIELDS))
    for q, v in enumerate(row_vals):
        leg_table[:, :, q] = v
    t_start = _interleaved_starts(t_go, t_arc, 2 * n_legs - 1)
    return {"t_start": t_start, "first_k": _first_samples(t_start, dt, n_samples + SAMPLE_CAP_MARGIN),
            "leg": leg_table}


def _random_params(keys, n_samples, dt, c, nc):
    u = rng.uniform(keys, Stream.ROUTE, (2, nc, 3))
    w, phase, rel = random_component_cols(NUMPY, u[..., 0], u[..., 1], u[..., 2], c)
    head = rng.uniform(keys, Stream.ROUTE_B, (2,))
    v_mean, mx, my = random_mean_cols(NUMPY, head[:, 0], head[:, 1], c)
    gain = random_gain_cols(NUMPY, v_mean[:, None], rel.sum(-1), (rel * w).sum(-1), c)
    return {"amp": gain[..., None] * rel, "w": w, "phase": phase, "mean": np.stack([mx, my], -1),
            "carry": np.zeros((keys.shape[0], 2))}


def _stop_and_go_params(keys, n_samples, dt, c):
    n_cyc = stop_and_go_n_cycles(n_samples, dt, c)
    u = rng.uniform(keys, Stream.ROUTE, (n_cyc, 3))
    v_c, t_acc, t_cr, dist, t_go, t_st = stop_and_go_cycle_cols(NUMPY, u[..., 0], u[..., 1], u[..., 2], c)
    t_start = _interleaved_starts(t_go, t_st, 2 * n_cyc)
    hx, hy = stop_and_go_heading_cols(NUMPY, rng.uniform(keys, Stream.ROUTE_B, (1,))[:, 0], c)
    return {"t_start": t_start, "first_k": _first_samples(t_start, dt, n_samples + SAMPLE_CAP_MARGIN),
            "cyc": np.stack([v_c, t_acc, t_cr, dist, _exclusive_cumsum(dist)], -1),
            "heading": np.stack([hx, hy], -1)}


def _block_pieces(first_k: np.ndarray, rows: np.ndarray, k: np.ndarray, cap: int) -> np.ndarray:
    """Active piece ``(M, B)`` at samples ``k`` of episodes ``rows``: the pieces whose first
    sample is at or before ``min(k, cap)``, minus one, clipped to the table (one sorted search
    over all episodes: each row's non-decreasing first samples are offset into their own range)."""
    fk = first_k[rows]  # (M, J), values in [0, cap]
    m, j = fk.shape
    off = (np.arange(m, dtype=np.int64) * (cap + 1))[:, None]
    started = np.searchsorted((fk + off).ravel(), (np.minimum(k, cap) + off).ravel(), side="right")
    started = started.reshape(k.shape) - off // (cap + 1) * j
    return np.minimum(np.maximum(started - 1, 0), j - 1)


def _paper_block(p, rows, k, dt, c, cap):
    piece = _block_pieces(p["first_k"], rows, k, cap)
    tau = k * dt - p["t_start"][rows[:, None], piece]
    table = p["leg"]
    base = (rows[:, None] * table.shape[1] + piece // 2) * LEG_FIELDS
    flat = table.ravel()
    g = [flat.take(base + q) for q in range(LEG_FIELDS)]
    sx, sy = paper_straight_cols(NUMPY, tau, *g[:7], c)
    ax, ay = paper_arc_cols(NUMPY, tau, *g[7:], c)
    is_arc = (piece % 2) == 1
    return np.stack([np.where(is_arc, ax, sx), np.where(is_arc, ay, sy)], -1)


def _random_block(p, rows, k, dt, c, cap):
    # Positions are the running sum of velocity * dt: block [k0, k0 + B] continues from the
    # carried position at k0 (the last sample of the block before).
    t = (k[:, :-1] * dt)[:, :, None, None]
    terms = sinusoid_cols(NUMPY, p["amp"][rows][:, None], p["w"][rows][:, None],
                          p["phase"][rows][:, None], t)
    out = np.empty(k.shape + (2,))
    out[:, 0] = p["carry"][rows]
    out[:, 1:] = (p["mean"][rows][:, None, :] + terms.sum(-1)) * dt
    np.cumsum(out, axis=1, out=out)
    return out


def _stop_and_go_block(p, rows, k, dt, c, cap):
    piece = _block_pieces(p["first_k"], rows, k, cap)
    tau = k * dt - p["t_start"][rows[:, None], piece]
    cyc = p["cyc"][rows[:, None], piece // 2]  # (M, B, CYC_FIELDS)
    head = p["heading"][rows][:, None, :]
    x, y = stop_and_go_position_cols(NUMPY, tau, piece % 2 == 0, *np.moveaxis(cyc, -1, 0),
                                     head[..., 0], head[..., 1], c)
    return np.stack([x, y], -1)


def _check(scenario: str) -> None:
    if scenario not in LAZY:
        raise ValueError(f"invalid scenario={scenario!r}: routes exist for {list(LAZY)}")


def route_params(scenario: str, keys: np.ndarray, n_samples: int, dt: float, opt) -> dict[str, np.ndarray]:
    """Per-episode parameters ``{name: (M, ...)}`` of routes drawn for ``n_samples`` samples.

    Args:
        scenario: one of :data:`LAZY`.
        keys: ``(M,)`` uint64 episode keys.
        n_samples: track length [samples] the routes must cover.
        dt: sample period [s].
        opt: the scenario's validated options.

    Returns:
        paper: ``t_start``, ``first_k`` (start time [s] and first sample of each piece:
        straights and arcs alternating), ``leg`` (``(M, legs, LEG_FIELDS)``); random: ``amp``,
        ``w``, ``phase`` (``(M, 2, n_components)``), ``mean`` and ``carry`` (the position at the
        first sample of the next block, updated by :func:`route_block`); stop_and_go:
        ``t_start``, ``first_k`` (go and stop phases alternating), ``cyc``
        (``(M, cycles, CYC_FIELDS)``) and ``heading``.

    Raises:
        ValueError: if ``scenario`` has no route.
    """
    _check(scenario)
    c = pack_options(scenario, opt)
    if scenario == "paper":
        return _paper_params(keys, n_samples, dt, c)
    if scenario == "random":
        return _random_params(keys, n_samples, dt, c, opt["n_components"])
    return _stop_and_go_params(keys, n_samples, dt, c)


_BLOCKS = {"paper": _paper_block, "random": _random_block, "stop_and_go": _stop_and_go_block}


def route_block(scenario: str, params: dict[str, np.ndarray], rows: np.ndarray, first: np.ndarray,
                n: int, n_samples: int, dt: float, opt) -> np.ndarray:
    """Positions ``(M, n, 2)`` [m] at samples ``first .. first + n - 1`` of the routes ``rows``.

    ``params`` are :func:`route_params` of all episodes (``rows`` index them) for tracks of
    ``n_samples`` samples. Blocks of an episode are evaluated in order from sample 0, each
    starting at the previous one's last sample (``first`` = previous ``first + n - 1``): the
    random route continues its running sum from there and updates ``params["carry"][rows]``.
    Any block sizes give the same positions, bit for bit (samples up to
    ``n_samples + SAMPLE_CAP_MARGIN`` take their own piece; later ones the piece there).

    Raises:
        ValueError: if ``scenario`` has no route.
    """
    _check(scenario)
    k = first[:, None] + np.arange(n)
    out = _BLOCKS[scenario](params, rows, k.astype(np.float64) if scenario == "random" else k, dt,
                            pack_options(scenario, opt), n_samples + SAMPLE_CAP_MARGIN)
    if scenario == "random":
        params["carry"][rows] = out[:, -1]
    return out
