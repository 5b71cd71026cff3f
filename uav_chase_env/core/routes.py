"""The exogenous prey routes (``paper``, ``random``, ``stop_and_go``), written once.

An episode's route is fixed at reset by a few parameters drawn from its key (``core.rng``,
streams ``ROUTE`` and ``ROUTE_B``); its positions are then evaluated in blocks of samples as
the episode reaches them. Everything a route computes is written here, once, and run by both
drivers:

* the ``*_cols`` functions: elementwise expressions over columns (``core.ops``: NumPy arrays of
  any shape, or scalars) and an ``xp`` namespace;
* the ``*_rows`` functions: what a reset writes into the route arrays (:data:`ROUTE_FIELDS`,
  laid out by :func:`route_arrays`) for the episodes ``i``, and the piece of a route at a
  sample. ``i`` is an index array in NumPy (``arr[i, j]`` is then a column over those
  episodes) and one episode's row when compiled (a scalar); loops over legs, cycles and
  components are plain loops, the same in both.

The drivers keep only what NumPy and compiled code do differently: NumPy (:func:`route_params`,
:func:`route_block` here) calls the functions once over all episodes (and all samples of a
block), the compiled driver (``core.numba_kernels.routes``) compiles them with
``core.numba_kernels.ops`` as ``xp`` and calls them one episode and one sample at a time.
Besides that loop, a driver finds the piece active at a sample (a sorted search in NumPy, a
forward scan compiled; both count the pieces whose first sample is at or before it, exact
integer arithmetic) and keeps the random route's running sum of positions. Both build the
paper route's legs as the samples reach them (:func:`paper_leg_rows`; :func:`route_params`
builds all of them at once): the same function per leg, so the same table.

Reproducibility. Each backend reproduces itself bit for bit for a key, and a track evaluated in
blocks of any sizes equals the track evaluated in one block. Between the two backends the
routes agree within a tolerance, not bit for bit: NumPy may round ``cos``, ``sin`` and
``arctan2`` differently from the compiled code. The prey positions of the two backends agree
within ``1e-9`` relative plus ``1e-9`` m over a whole episode (:data:`BACKEND_RTOL`,
:data:`BACKEND_ATOL`; ``tests/test_numba_routes.py``): a piece start that rounds across a sample
time moves a piece boundary by one sample, where the route is continuous, so the positions
still agree to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from uav_chase_env.core.ops import NUMPY, SCALAR
from uav_chase_env.core.rng import Stream, stream_salt, uniform_at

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

#: Numbers per row of the paper route's ``resume`` array: the next leg to build, the grid row,
#: corners ``cx, cy, nx, ny``, the directions of the leg before and of the next leg, and the
#: running time [s].
RESUME_LEN = 11

#: The route arrays, in the order the compiled kernels take them (``numba_kernels.routes``).
ROUTE_FIELDS = ("t_start", "first_k", "leg", "amp", "w", "phase", "mean", "carry", "cyc", "heading",
                "resume")
#: dtype and number of dimensions of each field.
FIELD_KIND = {
    "t_start": (np.float64, 2), "first_k": (np.int64, 2), "leg": (np.float64, 3),
    "amp": (np.float64, 3), "w": (np.float64, 3), "phase": (np.float64, 3),
    "mean": (np.float64, 2), "carry": (np.float64, 2), "cyc": (np.float64, 3),
    "heading": (np.float64, 2), "resume": (np.float64, 2),
}
#: The fields each route keeps.
FIELDS = {
    "paper": ("t_start", "first_k", "leg", "resume"),
    "random": ("amp", "w", "phase", "mean", "carry"),
    "stop_and_go": ("t_start", "first_k", "cyc", "heading"),
}
#: Fixed sizes: ``field: (axis, size)``.
FIXED = {"leg": (2, LEG_FIELDS), "cyc": (2, CYC_FIELDS), "mean": (1, 2), "carry": (1, 2), "heading": (1, 2),
         "resume": (1, RESUME_LEN)}

_TWO_PI = 2 * math.pi
_SQRT2 = math.sqrt(2.0)
# Module-level NumPy scalars are frozen into the compiled code as constants.
_SALT_ROUTE = stream_salt(Stream.ROUTE)
_SALT_ROUTE_B = stream_salt(Stream.ROUTE_B)
# False and 0 as typed values, not literals: a literal argument would compile the callee once more.
_NOT_VERTICAL = np.bool_(False)
_PIECE_0 = np.int64(0)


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


def paper_vertical_cols(leg, c):
    """Whether leg ``leg`` runs north-south (odd legs on a grid of several rows)."""
    return (leg % 2 == 1) & (c[P_ROWS] > 1.0)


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
    k_east = 1.0 + xp.floor(u0 * c[P_EAST])
    up_room, down_room = c[P_ROWS] - 1.0 - row, row
    go_up = xp.where(up_room == 0.0, False, xp.where(down_room == 0.0, True, u1 < 0.5))
    room = xp.where(go_up, up_room, down_room)
    k = 1.0 + xp.floor(u0 * xp.minimum(room, c[P_VERT]))
    sgn = xp.where(go_up, 1.0, -1.0)
    return (xp.where(vertical, 0.0, 1.0), xp.where(vertical, sgn, 0.0),
            xp.where(vertical, 0.0, k_east * block), xp.where(vertical, sgn * (k * block), 0.0),
            xp.where(vertical, row + sgn * k, row))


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


# --------------------------------------------------------------------------- route arrays
def n_pieces(scenario: str, n_samples: int, dt: float, c: np.ndarray) -> tuple[int, int]:
    """Rows of a piecewise route's table (legs or cycles) and its pieces (straights and arcs, go
    and stop phases) for tracks of ``n_samples`` samples.

    Raises:
        ValueError: for a route without pieces (``random``) or no route."""
    if scenario == "paper":
        legs = paper_n_legs(n_samples, dt, c)
        return legs, 2 * legs - 1
    if scenario == "stop_and_go":
        cycles = stop_and_go_n_cycles(n_samples, dt, c)
        return cycles, 2 * cycles
    raise ValueError(f"invalid scenario={scenario!r}: pieces exist for 'paper' and 'stop_and_go'")


def route_arrays(scenario: str, m: int, n_samples: int, dt: float,
                 opt: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Zeroed route arrays ``{field: (m, ...)}`` of :data:`FIELDS` ``[scenario]`` for tracks of
    ``n_samples`` samples (the layout both drivers fill and read).

    Raises:
        ValueError: if ``scenario`` has no route.
    """
    c = pack_options(scenario, opt)
    if scenario == "random":
        nc = opt["n_components"]
        shapes = {"amp": (2, nc), "w": (2, nc), "phase": (2, nc), "mean": (2,), "carry": (2,)}
    else:
        rows, pieces = n_pieces(scenario, n_samples, dt, c)
        shapes = {"t_start": (pieces,), "first_k": (pieces,), "leg": (rows, LEG_FIELDS),
                  "resume": (RESUME_LEN,), "cyc": (rows, CYC_FIELDS), "heading": (2,)}
    return {f: np.zeros((m,) + shapes[f], FIELD_KIND[f][0]) for f in FIELDS[scenario]}


# --------------------------------------------------------------------------- rows (both drivers)
def set_first_rows(xp, t_start, first_k, i, p, t, dt, cap):
    """Piece ``p`` of episodes ``i`` starts at ``t`` [s]: its start time and first sample."""
    t_start[i, p] = t
    first_k[i, p] = xp.floor_int(first_sample_cols(xp, t, dt, float(cap)))


def paper_start_rows(xp, key, i, t_start, first_k, resume, c, n_samples, dt):
    """Start the road routes of episodes ``i`` (keys ``key``): piece 0 and the state before leg 0
    in ``resume``; :func:`paper_leg_rows` builds the legs. Later pieces get a first sample past
    the cap, so that no sample selects them before they are built."""
    cap = n_samples + SAMPLE_CAP_MARGIN
    row = grid_start_cols(xp, uniform_at(key, _SALT_ROUTE, 2), c)
    dx, dy, ex, ey, row = grid_leg_cols(xp, uniform_at(key, _SALT_ROUTE, 0), 0.0, _NOT_VERTICAL, row, c)
    set_first_rows(xp, t_start, first_k, i, _PIECE_0, 0.0, dt, cap)
    for p in range(1, t_start.shape[1]):
        first_k[i, p] = cap + 1
    cy = row * c[P_BLOCK]
    resume[i, 0], resume[i, 1], resume[i, 2], resume[i, 3] = 0.0, row, 0.0, cy
    resume[i, 4], resume[i, 5], resume[i, 6], resume[i, 7] = ex, cy + ey, 0.0, 0.0
    resume[i, 8], resume[i, 9], resume[i, 10] = dx, dy, 0.0


def paper_leg_rows(xp, key, i, leg, t_start, first_k, table, resume, c, n_samples, dt):
    """Build leg ``leg`` of episodes ``i`` (keys ``key``) from their ``resume`` state, which must
    be at that leg: its table row, the start times and first samples of its arc and of the next
    straight, and the state before the next leg (whose direction comes from draws
    ``u[leg + 1, 0:2]``). ``leg`` is a column too: the episodes may be at different legs."""
    cap = n_samples + SAMPLE_CAP_MARGIN
    n_legs, n_pieces = table.shape[1], t_start.shape[1]
    row, cx, cy, nx, ny = resume[i, 1], resume[i, 2], resume[i, 3], resume[i, 4], resume[i, 5]
    dpx, dpy, dx, dy, t_run = resume[i, 6], resume[i, 7], resume[i, 8], resume[i, 9], resume[i, 10]
    last = leg == n_legs - 1  # no leg after it: no direction, no arc, the corner stays
    j = 3 * (leg + 1)
    d1x, d1y, ex, ey, row1 = grid_leg_cols(xp, uniform_at(key, _SALT_ROUTE, j),
                                           uniform_at(key, _SALT_ROUTE, j + 1),
                                           paper_vertical_cols(leg + 1, c), row, c)
    d1x, d1y = xp.where(last, 0.0, d1x), xp.where(last, 0.0, d1y)
    ex, ey, row = xp.where(last, 0.0, ex), xp.where(last, 0.0, ey), xp.where(last, row, row1)
    v = paper_leg_cols(xp, cx, cy, nx, ny, dpx, dpy, dx, dy, d1x, d1y, last, c)
    for q in range(LEG_FIELDS):
        table[i, leg, q] = v[q]
    t_arc = t_run + v[LEG_FIELDS]
    t_next = t_arc + v[LEG_FIELDS + 1]
    # The arc and the next straight; after the last leg both indices are its own straight,
    # rewritten with its own start.
    p_arc, p_next = xp.minimum(2 * leg + 1, n_pieces - 1), xp.minimum(2 * leg + 2, n_pieces - 1)
    set_first_rows(xp, t_start, first_k, i, p_arc, xp.where(last, t_start[i, p_arc], t_arc), dt, cap)
    set_first_rows(xp, t_start, first_k, i, p_next, xp.where(last, t_start[i, p_next], t_next), dt, cap)
    resume[i, 0], resume[i, 1], resume[i, 2], resume[i, 3] = leg + 1.0, row, nx, ny
    resume[i, 4], resume[i, 5], resume[i, 6], resume[i, 7] = nx + ex, ny + ey, dx, dy
    resume[i, 8], resume[i, 9], resume[i, 10] = d1x, d1y, xp.where(last, t_arc, t_next)


def paper_piece_cols(xp, table, i, piece, tau, arc, c):
    """Position ``tau`` s into piece ``piece`` of episodes ``i``: the straight of leg
    ``piece // 2``, or the quarter circle after it where ``arc`` (``piece`` odd; one value for
    all the columns of a call)."""
    leg = piece // 2
    if arc:
        return paper_arc_cols(xp, tau, table[i, leg, 7], table[i, leg, 8], table[i, leg, 9],
                              table[i, leg, 10], c)
    return paper_straight_cols(xp, tau, table[i, leg, 0], table[i, leg, 1], table[i, leg, 2],
                               table[i, leg, 3], table[i, leg, 4], table[i, leg, 5], table[i, leg, 6], c)


def random_start_rows(xp, key, i, amp, w, phase, mean, carry, c):
    """The band-limited routes of episodes ``i``: each axis' sinusoids (draws ``u[axis, comp,
    0:3]``), scaled by :func:`random_gain_cols`, the mean velocity, and the position carried
    into the first block (zero)."""
    nc = amp.shape[2]
    v_mean, mx, my = random_mean_cols(xp, uniform_at(key, _SALT_ROUTE_B, 0),
                                      uniform_at(key, _SALT_ROUTE_B, 1), c)
    mean[i, 0], mean[i, 1] = mx, my
    for a in range(2):
        sum_rel, sum_rel_w = 0.0, 0.0
        for j in range(nc):
            base = 3 * (a * nc + j)
            wj, pj, rel = random_component_cols(xp, uniform_at(key, _SALT_ROUTE, base),
                                                uniform_at(key, _SALT_ROUTE, base + 1),
                                                uniform_at(key, _SALT_ROUTE, base + 2), c)
            w[i, a, j], phase[i, a, j], amp[i, a, j] = wj, pj, rel  # rel, scaled below
            sum_rel = sum_rel + rel
            sum_rel_w = sum_rel_w + rel * wj
        gain = random_gain_cols(xp, v_mean, sum_rel, sum_rel_w, c)
        for j in range(nc):
            amp[i, a, j] = gain * amp[i, a, j]
    carry[i, 0], carry[i, 1] = 0.0, 0.0


def random_velocity_cols(xp, amp, w, phase, mean, i, t):
    """Velocity ``(vx, vy)`` [m/s] of episodes ``i`` at time ``t`` [s]: the mean plus the
    sinusoids, summed in order."""
    vx, vy = 0.0, 0.0
    for q in range(amp.shape[2]):
        vx = vx + sinusoid_cols(xp, amp[i, 0, q], w[i, 0, q], phase[i, 0, q], t)
        vy = vy + sinusoid_cols(xp, amp[i, 1, q], w[i, 1, q], phase[i, 1, q], t)
    return mean[i, 0] + vx, mean[i, 1] + vy


def stop_and_go_start_rows(xp, key, i, t_start, first_k, cyc, heading, c, n_samples, dt):
    """The go/stop cycles of episodes ``i`` (draws ``u[cycle, 0:3]``), their pieces' start
    times and first samples, and the road's heading."""
    cap = n_samples + SAMPLE_CAP_MARGIN
    t_run, s_run = 0.0, 0.0
    for j in range(cyc.shape[1]):
        v_c, t_acc, t_cr, dist, t_go, t_st = stop_and_go_cycle_cols(
            xp, uniform_at(key, _SALT_ROUTE, 3 * j), uniform_at(key, _SALT_ROUTE, 3 * j + 1),
            uniform_at(key, _SALT_ROUTE, 3 * j + 2), c)
        cyc[i, j, 0], cyc[i, j, 1], cyc[i, j, 2], cyc[i, j, 3], cyc[i, j, 4] = v_c, t_acc, t_cr, dist, s_run
        s_run = s_run + dist
        set_first_rows(xp, t_start, first_k, i, 2 * j, t_run, dt, cap)
        t_run = t_run + t_go
        set_first_rows(xp, t_start, first_k, i, 2 * j + 1, t_run, dt, cap)
        t_run = t_run + t_st
    heading[i, 0], heading[i, 1] = stop_and_go_heading_cols(xp, uniform_at(key, _SALT_ROUTE_B, 0), c)


def stop_and_go_piece_cols(xp, cyc, heading, i, piece, tau, c):
    """Position ``tau`` s into piece ``piece`` of episodes ``i``: the go (even) or the stop
    phase of cycle ``piece // 2``."""
    q = piece // 2
    return stop_and_go_position_cols(xp, tau, piece % 2 == 0, cyc[i, q, 0], cyc[i, q, 1], cyc[i, q, 2],
                                     cyc[i, q, 3], cyc[i, q, 4], heading[i, 0], heading[i, 1], c)


# --------------------------------------------------------------------------- NumPy driver
def _block_pieces(first_k: np.ndarray, rows: np.ndarray, k: np.ndarray, cap: int) -> np.ndarray:
    """Active piece ``(M, B)`` at samples ``k`` of episodes ``rows``: the pieces whose first
    sample is at or before ``min(k, cap)``, minus one, clipped to the table (one sorted search
    over all episodes: each row's non-decreasing first samples are offset into their own range)."""
    fk = first_k[rows]  # (M, J), values in [0, cap + 1]
    m, j = fk.shape
    off = (np.arange(m, dtype=np.int64) * (cap + 2))[:, None]
    started = np.searchsorted((fk + off).ravel(), (np.minimum(k, cap) + off).ravel(), side="right")
    started = started.reshape(k.shape) - off // (cap + 2) * j
    return np.minimum(np.maximum(started - 1, 0), j - 1)


def _check(scenario: str) -> None:
    if scenario not in LAZY:
        raise ValueError(f"invalid scenario={scenario!r}: routes exist for {list(LAZY)}")


def _scalar_or_columns(keys: np.ndarray):
    """How the NumPy driver calls the row functions on episodes ``keys``: every row at once (a
    slice: views, not gathers), or one episode as Python scalars, which costs a tenth of
    NumPy's per-call overhead on arrays of one (the same bits, ``core.ops``)."""
    if keys.shape[0] == 1:
        return SCALAR, 0, keys[0]
    return NUMPY, slice(None), keys


def route_start(scenario: str, keys: np.ndarray, n_samples: int, dt: float, opt) -> dict[str, np.ndarray]:
    """Route arrays ``{name: (M, ...)}`` of episodes ``keys`` as a reset leaves them:
    :func:`route_arrays` filled by the scenario's ``*_start_rows``. The paper route's legs are
    built by :func:`route_block` as its samples reach them (or all by :func:`route_params`).

    Raises:
        ValueError: if ``scenario`` has no route.
    """
    _check(scenario)
    keys = np.asarray(keys, dtype=np.uint64)
    c = pack_options(scenario, opt)
    r = route_arrays(scenario, keys.shape[0], n_samples, dt, opt)
    xp, i, key = _scalar_or_columns(keys)
    with np.errstate(over="ignore"):  # the draws' hash wraps around on purpose (``core.rng``)
        if scenario == "paper":
            paper_start_rows(xp, key, i, r["t_start"], r["first_k"], r["resume"], c, n_samples, dt)
        elif scenario == "random":
            random_start_rows(xp, key, i, r["amp"], r["w"], r["phase"], r["mean"], r["carry"], c)
        else:
            stop_and_go_start_rows(xp, key, i, r["t_start"], r["first_k"], r["cyc"], r["heading"], c,
                                   n_samples, dt)
    return r


def route_params(scenario: str, keys: np.ndarray, n_samples: int, dt: float, opt) -> dict[str, np.ndarray]:
    """Per-episode parameters ``{name: (M, ...)}`` of routes drawn for ``n_samples`` samples,
    whole: :func:`route_start`, and every leg of the paper route.

    Args:
        scenario: one of :data:`LAZY`.
        keys: ``(M,)`` uint64 episode keys.
        n_samples: track length [samples] the routes must cover.
        dt: sample period [s].
        opt: the scenario's validated options.

    Returns:
        paper: ``t_start``, ``first_k`` (start time [s] and first sample of each piece:
        straights and arcs alternating), ``leg`` (``(M, legs, LEG_FIELDS)``) and ``resume``
        (the construction's state after the last leg); random: ``amp``, ``w``, ``phase``
        (``(M, 2, n_components)``), ``mean`` and ``carry`` (the position at the first sample of
        the next block, updated by :func:`route_block`); stop_and_go: ``t_start``, ``first_k``
        (go and stop phases alternating), ``cyc`` (``(M, cycles, CYC_FIELDS)``) and ``heading``.

    Raises:
        ValueError: if ``scenario`` has no route.
    """
    r = route_start(scenario, keys, n_samples, dt, opt)
    if scenario == "paper":  # the legs a sample at the cap reaches: all of them
        m = r["leg"].shape[0]
        _build_legs(r, np.arange(m), keys, np.full(m, n_samples + SAMPLE_CAP_MARGIN),
                    pack_options(scenario, opt), n_samples, dt)
    return r


def _build_legs(params, rows, keys, q_last, c, n_samples, dt) -> None:
    """Build the paper route's legs of episodes ``rows`` until the next one's straight starts
    after sample ``q_last`` (per row), one leg per row and round."""
    table, resume, first_k = params["leg"], params["resume"], params["first_k"]
    n_legs = table.shape[1]
    keys = None if keys is None else np.asarray(keys, dtype=np.uint64)
    todo = np.arange(rows.shape[0])
    while True:
        leg = resume[rows[todo], 0].astype(np.int64)
        if (leg < 0).any():
            raise ValueError("invalid route: a resume row out of range")
        need = leg < n_legs
        need[need] = first_k[rows[todo][need], 2 * leg[need]] <= q_last[todo][need]
        todo, leg = todo[need], leg[need]
        if todo.size == 0:
            return
        if keys is None:
            raise ValueError("invalid keys=None: the paper route's legs are built from the episode keys")
        key = keys[todo]
        xp, i, key, leg = (SCALAR, int(rows[todo[0]]), key[0], int(leg[0])) if todo.size == 1 else \
            (NUMPY, rows[todo], key, leg)
        with np.errstate(over="ignore"):
            paper_leg_rows(xp, key, i, leg, params["t_start"], first_k, table, resume, c, n_samples, dt)


def route_block(scenario: str, params: dict[str, np.ndarray], rows: np.ndarray, first: np.ndarray,
                n: int, n_samples: int, dt: float, opt, keys: np.ndarray | None = None) -> np.ndarray:
    """Positions ``(M, n, 2)`` [m] at samples ``first .. first + n - 1`` of the routes ``rows``.

    ``params`` are :func:`route_start` or :func:`route_params` of all episodes (``rows`` index
    them) for tracks of ``n_samples`` samples; ``keys`` are the episode keys of ``rows``, from
    which the paper route builds the legs the block reaches (not needed once all are built).
    Blocks of an episode are evaluated in order from sample 0, each
    starting at the previous one's last sample (``first`` = previous ``first + n - 1``): the
    random route continues its running sum from there and updates ``params["carry"][rows]``.
    Any block sizes give the same positions, bit for bit (samples up to
    ``n_samples + SAMPLE_CAP_MARGIN`` take their own piece; later ones the piece there).

    Raises:
        ValueError: if ``scenario`` has no route, or legs are to be built without ``keys``.
    """
    _check(scenario)
    c = pack_options(scenario, opt)
    k = first[:, None] + np.arange(n)
    i = rows[:, None]
    out = np.empty(k.shape + (2,))
    if scenario == "random":
        # The running sum of velocity * dt from the carried position at the block's first sample.
        vx, vy = random_velocity_cols(NUMPY, params["amp"], params["w"], params["phase"], params["mean"],
                                      i, k[:, :-1].astype(np.float64) * dt)
        out[:, 0] = params["carry"][rows]
        out[:, 1:, 0], out[:, 1:, 1] = vx * dt, vy * dt
        np.cumsum(out, axis=1, out=out)
        params["carry"][rows] = out[:, -1]
        return out
    cap = n_samples + SAMPLE_CAP_MARGIN
    if scenario == "paper":
        _build_legs(params, rows, keys, np.minimum(first + n - 1, cap), c, n_samples, dt)
    piece = _block_pieces(params["first_k"], rows, k, cap)
    tau = k * dt - params["t_start"][i, piece]
    if scenario == "stop_and_go":
        out[..., 0], out[..., 1] = stop_and_go_piece_cols(NUMPY, params["cyc"], params["heading"], i, piece,
                                                          tau, c)
        return out
    ib = np.broadcast_to(i, k.shape)
    for arc in (False, True):
        sel = (piece % 2 == 1) == arc
        out[sel, 0], out[sel, 1] = paper_piece_cols(NUMPY, params["leg"], ib[sel], piece[sel], tau[sel],
                                                    arc, c)
    return out
