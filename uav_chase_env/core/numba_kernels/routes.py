"""The compiled driver of the exogenous prey routes: ``core.routes``' column functions, compiled,
run one episode and one sample at a time.

The kernels read and write the arrays ``route_params`` returns, in its layout, so the compiled
backend keeps the route state where the NumPy backend keeps it. :func:`params_one` fills row
``i`` with the parameters of that episode's key, :func:`positions_one` evaluates one block of
samples of row ``i`` (the random route continues from and updates ``carry[i]``). The model is
``core.routes``' (see its docstring for what agrees with the NumPy driver and how closely);
this module only draws the uniforms, keeps the running sums, gathers a piece's numbers and
finds the active piece by a forward scan.

The paper route's legs are built as the samples reach them: a reset only starts the route
(the state of the leg-by-leg construction goes into a ``resume`` row of :data:`RESUME_LEN`
numbers, which the compiled backend's route state carries), and a block first builds the legs
it reaches; a 400-step episode reaches about a third of the legs drawn for it.
"""

from __future__ import annotations

import numba
import numpy as np

from uav_chase_env.core import routes as cols
from uav_chase_env.core import scenarios
from uav_chase_env.core.numba_kernels import ops
from uav_chase_env.core.numba_kernels.columns import jit_columns
from uav_chase_env.core.numba_kernels.rng import stream_salt, uniform_at
from uav_chase_env.core.rng import Stream

#: The scenarios this driver evaluates, by the code the kernels dispatch on.
SCENARIO_CODE = {"paper": 0, "random": 1, "stop_and_go": 2}
#: The code of a scenario without a route (the evasive prey, a replayed track).
NO_ROUTE = -1
_PAPER, _RANDOM, _STOP_AND_GO = SCENARIO_CODE["paper"], SCENARIO_CODE["random"], SCENARIO_CODE["stop_and_go"]

ROUTE_FIELDS = ("t_start", "first_k", "leg", "amp", "w", "phase", "mean", "carry", "cyc", "heading",
                "resume")
#: Length of a row of the paper route's ``resume`` array: the next leg to build, the grid row,
#: corners ``cx, cy, nx, ny``, the directions of the leg before and of the next leg, and the
#: running time.
RESUME_LEN = 11

# dtype and ndim of each field; a scenario without the field gets a (1, ...) dummy of this kind
# so that every scenario's tuple has one Numba type (one compilation for all of them).
_FIELD_KIND = {
    "t_start": (np.float64, 2), "first_k": (np.int64, 2), "leg": (np.float64, 3),
    "amp": (np.float64, 3), "w": (np.float64, 3), "phase": (np.float64, 3),
    "mean": (np.float64, 2), "carry": (np.float64, 2), "cyc": (np.float64, 3),
    "heading": (np.float64, 2), "resume": (np.float64, 2),
}
# Which fields each scenario uses, and the second dimension of the fixed-size ones.
_FIELDS = {
    "paper": ("t_start", "first_k", "leg", "resume"),
    "random": ("amp", "w", "phase", "mean", "carry"),
    "stop_and_go": ("t_start", "first_k", "cyc", "heading"),
}
_FIXED = {"leg": (2, cols.LEG_FIELDS), "cyc": (2, cols.CYC_FIELDS), "mean": (1, 2), "carry": (1, 2),
          "heading": (1, 2), "resume": (1, RESUME_LEN)}

# Module-level NumPy scalars and ints are frozen into the compiled code as constants.
_SALT_ROUTE = stream_salt(Stream.ROUTE)
#: False as a typed value, not a literal: a literal argument would compile the callee once more.
_NOT_VERTICAL = np.bool_(False)
_SALT_ROUTE_B = stream_salt(Stream.ROUTE_B)
_CAP_MARGIN = cols.SAMPLE_CAP_MARGIN
_LEG_FIELDS = cols.LEG_FIELDS
#: Length of pack_options' vector, by scenario code.
_N_OPTIONS = tuple(len(cols.pack_options(s, scenarios.validate_options(s, {})))
                   for s in sorted(SCENARIO_CODE, key=SCENARIO_CODE.get))

_first_sample = jit_columns(cols.first_sample_cols)
_trapezoid = jit_columns(cols.trapezoid_cols)
_vertical = numba.njit(cache=True)(cols.paper_vertical)
_grid_start = jit_columns(cols.grid_start_cols)
_grid_leg = jit_columns(cols.grid_leg_cols)
_turn = numba.njit(inline="always", cache=True)(cols.turn_cols)
_paper_leg = jit_columns(cols.paper_leg_cols, turn_cols=_turn)
_paper_straight = jit_columns(cols.paper_straight_cols, trapezoid_cols=_trapezoid)
_paper_arc = jit_columns(cols.paper_arc_cols)
_random_component = jit_columns(cols.random_component_cols)
_random_mean = jit_columns(cols.random_mean_cols)
_random_gain = jit_columns(cols.random_gain_cols)
_sinusoid = jit_columns(cols.sinusoid_cols)
_cycle = jit_columns(cols.stop_and_go_cycle_cols)
_heading = jit_columns(cols.stop_and_go_heading_cols)
_stop_and_go_position = jit_columns(cols.stop_and_go_position_cols, trapezoid_cols=_trapezoid)


def unsupported(scenario: str) -> str | None:
    """Why this driver cannot run ``scenario``, or ``None``: it evaluates the routes of
    :data:`SCENARIO_CODE`, and a scenario without a route (``core.scenarios.EXOGENOUS`` does not
    name it: the evasive prey, a replayed or a controlled one) needs none."""
    if scenario in SCENARIO_CODE or (scenario in scenarios.SCENARIO_DEFAULTS
                                     and scenario not in scenarios.EXOGENOUS):
        return None
    return f"the compiled routes are {sorted(SCENARIO_CODE)}, not scenario={scenario!r}"


def scenario_code(scenario: str) -> int:
    """The kernels' code of ``scenario``: :data:`SCENARIO_CODE`, or :data:`NO_ROUTE` for a
    scenario without a route (``evasive``, ``replay``, ``controlled``).

    Raises:
        ValueError: for a scenario with a route this driver does not evaluate, or an unknown
            one (the kernels would have no branch for it).
    """
    why = unsupported(scenario)
    if why is not None:
        raise ValueError(f"invalid scenario={scenario!r} for backend='numba': {why}; use backend='numpy'")
    return SCENARIO_CODE.get(scenario, NO_ROUTE)


def pack_options(scenario: str, opt: dict) -> np.ndarray:
    """``core.routes.pack_options`` of the options, validated (defaults fill missing keys).

    Raises:
        ValueError: for a scenario without a compiled route, or invalid options.
    """
    if scenario_code(scenario) == NO_ROUTE:
        raise ValueError(f"invalid scenario={scenario!r}: compiled routes exist for {sorted(SCENARIO_CODE)}")
    return cols.pack_options(scenario, scenarios.validate_options(scenario, opt))


def route_tuple(route: dict) -> tuple:
    """The route arrays in :data:`ROUTE_FIELDS` order, as the kernels take them.

    Args:
        route: a ``route_params``-shaped dict of ``(N, ...)`` arrays of one scenario (the paper
            route with a ``resume`` array of :data:`RESUME_LEN` columns), or ``{}`` for a
            scenario without a route.

    Returns:
        The dict's own arrays (no copy: kernel writes land in them); a field the scenario lacks
        is a small zero array of the field's dtype and ndim.

    Raises:
        ValueError: if the fields are not those of one scenario, or one has the wrong dtype,
            number of dimensions or shape (the kernels index them without bounds checks).
    """
    scenario = next((s for s, f in _FIELDS.items() if set(f) == set(route)), None)
    if scenario is None and route:
        raise ValueError(f"invalid route: fields {sorted(route)} are not one of {list(_FIELDS.values())}")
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
        if name in _FIXED and arr.shape[_FIXED[name][0]] != _FIXED[name][1]:
            raise ValueError(f"invalid route[{name!r}]: shape {arr.shape}, axis {_FIXED[name][0]} "
                             f"must be {_FIXED[name][1]}")
        out.append(arr)
    if scenario is not None:
        _check_shapes(scenario, route)
    return tuple(out)


def _check_shapes(scenario: str, r: dict) -> None:
    """The shape relations the kernels' indexing relies on (rows alike, pieces per leg/cycle)."""
    n = {v.shape[0] for v in r.values()}
    if len(n) != 1:
        raise ValueError(f"invalid route: the arrays have different numbers of rows {sorted(n)}")
    if scenario == "random":
        if not r["amp"].shape == r["w"].shape == r["phase"].shape or r["amp"].shape[1] != 2:
            raise ValueError("invalid route: amp, w and phase must all be (N, 2, n_components)")
        return
    per = (2 * r["leg"].shape[1] - 1) if scenario == "paper" else 2 * r["cyc"].shape[1]
    if r["t_start"].shape != r["first_k"].shape or r["t_start"].shape[1] != per or per < 1:
        raise ValueError(f"invalid route: t_start and first_k must be (N, {per}) for this table, "
                         f"got {r['t_start'].shape} and {r['first_k'].shape}")


# --------------------------------------------------------------------------- shared pieces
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


@numba.njit(inline="always", cache=True)
def _set_first(t_start, first_k, i, p, t, dt, cap):
    t_start[i, p] = t
    first_k[i, p] = np.int64(_first_sample(ops, t, dt, float(cap)))


# --------------------------------------------------------------------------- paper
@numba.njit(cache=True)
def _paper_params(key, i, t_start, first_k, resume, c, n_samples, dt):
    """Start episode ``i``'s road route: piece 0 and the state before leg 0 (the legs follow
    in :func:`_paper_legs`); later pieces get a first sample past the cap, so that no sample
    selects them before they are built."""
    cap = n_samples + _CAP_MARGIN
    row = _grid_start(ops, uniform_at(key, _SALT_ROUTE, 2), c)
    dx, dy, ex, ey, row = _grid_leg(ops, uniform_at(key, _SALT_ROUTE, 0), 0.0, _NOT_VERTICAL, row, c)
    _set_first(t_start, first_k, i, 0, 0.0, dt, cap)
    for p in range(1, t_start.shape[1]):
        first_k[i, p] = cap + 1
    cy = row * c[cols.P_BLOCK]
    st = (0.0, row, 0.0, cy, ex, cy + ey, 0.0, 0.0, dx, dy, 0.0)
    for q in range(RESUME_LEN):
        resume[i, q] = st[q]


@numba.njit(cache=True)
def _paper_legs(key, i, t_start, first_k, table, resume, c, dt, cap, q_last):
    """Build the legs of episode ``i`` from its ``resume`` state until the next leg's straight
    starts after sample ``q_last`` (all of them once ``q_last`` reaches the cap); each writes
    its table row and the start times and first samples of its arc and the next straight."""
    n_legs = table.shape[1]
    leg = np.int64(resume[i, 0])
    if leg < 0:
        raise ValueError("route resume row out of range")
    row, cx, cy, nx, ny = resume[i, 1], resume[i, 2], resume[i, 3], resume[i, 4], resume[i, 5]
    dpx, dpy, dx, dy, t_run = resume[i, 6], resume[i, 7], resume[i, 8], resume[i, 9], resume[i, 10]
    while leg < n_legs and first_k[i, 2 * leg] <= q_last:
        last = leg == n_legs - 1
        d1x, d1y, ex, ey = 0.0, 0.0, 0.0, 0.0
        if not last:
            j = 3 * (leg + 1)
            d1x, d1y, ex, ey, row = _grid_leg(ops, uniform_at(key, _SALT_ROUTE, j),
                                              uniform_at(key, _SALT_ROUTE, j + 1),
                                              _vertical(leg + 1, c), row, c)
        v = _paper_leg(ops, cx, cy, nx, ny, dpx, dpy, dx, dy, d1x, d1y, last, c)
        for q in range(_LEG_FIELDS):
            table[i, leg, q] = v[q]
        t_run = t_run + v[_LEG_FIELDS]
        if not last:
            _set_first(t_start, first_k, i, 2 * leg + 1, t_run, dt, cap)
            t_run = t_run + v[_LEG_FIELDS + 1]
            _set_first(t_start, first_k, i, 2 * leg + 2, t_run, dt, cap)
        cx, cy, nx, ny = nx, ny, nx + ex, ny + ey
        dpx, dpy, dx, dy = dx, dy, d1x, d1y
        leg += 1
    st = (float(leg), row, cx, cy, nx, ny, dpx, dpy, dx, dy, t_run)
    for q in range(RESUME_LEN):
        resume[i, q] = st[q]


@numba.njit(cache=True)
def _paper_positions(key, t_start, first_k, table, resume, i, first, n, c, n_samples, dt, out):
    cap = n_samples + _CAP_MARGIN
    _paper_legs(key, i, t_start, first_k, table, resume, c, dt, cap, min(first + n - 1, cap))
    started = _started(first_k, i, min(first, cap))
    for j in range(n):
        started, piece, tau = _piece_at(t_start, first_k, i, started, first + j, cap, dt)
        leg = piece // 2
        if piece % 2 == 1:
            x, y = _paper_arc(ops, tau, table[i, leg, 7], table[i, leg, 8], table[i, leg, 9],
                              table[i, leg, 10], c)
        else:
            x, y = _paper_straight(ops, tau, table[i, leg, 0], table[i, leg, 1], table[i, leg, 2],
                                   table[i, leg, 3], table[i, leg, 4], table[i, leg, 5],
                                   table[i, leg, 6], c)
        out[j, 0], out[j, 1] = x, y


# --------------------------------------------------------------------------- random
@numba.njit(cache=True)
def _random_params(key, i, amp, w, phase, mean, carry, c):
    nc = amp.shape[2]
    v_mean, mx, my = _random_mean(ops, uniform_at(key, _SALT_ROUTE_B, 0),
                                  uniform_at(key, _SALT_ROUTE_B, 1), c)
    mean[i, 0], mean[i, 1] = mx, my
    for a in range(2):
        sum_rel, sum_rel_w = 0.0, 0.0
        for j in range(nc):
            base = 3 * (a * nc + j)  # u has shape (2, nc, 3)
            wj, pj, rel = _random_component(ops, uniform_at(key, _SALT_ROUTE, base),
                                            uniform_at(key, _SALT_ROUTE, base + 1),
                                            uniform_at(key, _SALT_ROUTE, base + 2), c)
            w[i, a, j], phase[i, a, j], amp[i, a, j] = wj, pj, rel  # rel, scaled below
            sum_rel += rel
            sum_rel_w += rel * wj
        gain = _random_gain(ops, v_mean, sum_rel, sum_rel_w, c)
        for j in range(nc):
            amp[i, a, j] = gain * amp[i, a, j]
    carry[i, 0], carry[i, 1] = 0.0, 0.0


@numba.njit(cache=True)
def _random_positions(amp, w, phase, mean, carry, i, first, n, dt, out):
    nc = amp.shape[2]
    # The running sum of velocity * dt from the carried position.
    x, y = carry[i, 0], carry[i, 1]
    out[0, 0], out[0, 1] = x, y
    for j in range(1, n):
        t = np.float64(first + j - 1) * dt
        vx, vy = 0.0, 0.0
        for q in range(nc):
            vx += _sinusoid(ops, amp[i, 0, q], w[i, 0, q], phase[i, 0, q], t)
            vy += _sinusoid(ops, amp[i, 1, q], w[i, 1, q], phase[i, 1, q], t)
        x = x + (mean[i, 0] + vx) * dt
        y = y + (mean[i, 1] + vy) * dt
        out[j, 0], out[j, 1] = x, y
    carry[i, 0], carry[i, 1] = x, y


# --------------------------------------------------------------------------- stop and go
@numba.njit(cache=True)
def _stop_and_go_params(key, i, t_start, first_k, cyc, heading, c, n_samples, dt):
    cap = n_samples + _CAP_MARGIN
    t_run, s_run = 0.0, 0.0
    for j in range(cyc.shape[1]):
        v_c, t_acc, t_cr, dist, t_go, t_st = _cycle(ops, uniform_at(key, _SALT_ROUTE, 3 * j),
                                                    uniform_at(key, _SALT_ROUTE, 3 * j + 1),
                                                    uniform_at(key, _SALT_ROUTE, 3 * j + 2), c)
        cyc[i, j, 0], cyc[i, j, 1], cyc[i, j, 2], cyc[i, j, 3], cyc[i, j, 4] = v_c, t_acc, t_cr, dist, s_run
        s_run = s_run + dist
        _set_first(t_start, first_k, i, 2 * j, t_run, dt, cap)
        t_run = t_run + t_go
        _set_first(t_start, first_k, i, 2 * j + 1, t_run, dt, cap)
        t_run = t_run + t_st
    heading[i, 0], heading[i, 1] = _heading(ops, uniform_at(key, _SALT_ROUTE_B, 0), c)


@numba.njit(cache=True)
def _stop_and_go_positions(t_start, first_k, cyc, heading, i, first, n, c, n_samples, dt, out):
    cap = n_samples + _CAP_MARGIN
    started = _started(first_k, i, min(first, cap))
    for j in range(n):
        started, piece, tau = _piece_at(t_start, first_k, i, started, first + j, cap, dt)
        q = piece // 2
        out[j, 0], out[j, 1] = _stop_and_go_position(
            ops, tau, piece % 2 == 0, cyc[i, q, 0], cyc[i, q, 1], cyc[i, q, 2], cyc[i, q, 3],
            cyc[i, q, 4], heading[i, 0], heading[i, 1], c)


# --------------------------------------------------------------------------- entry points
# Compiled on first use, for the argument types of the kernels' calls (int64 counts and rows,
# a uint64 key: the kernels pass no literals, which would each get a variant of their own).
# Not at import: a helper process compiling the step's functions on another core imports this
# module too (see .split_compile).
@numba.njit(cache=True)
def _check_args(R, i, code, sopt):
    """Row ``i`` exists in the scenario's arrays (``route_tuple`` checked that they agree) and
    ``sopt`` is as long as the scenario's options."""
    rows = R[0].shape[0] if code != _RANDOM else R[3].shape[0]
    if i < 0 or i >= rows:
        raise ValueError("route row out of range")
    if 0 <= code < len(_N_OPTIONS) and sopt.shape[0] < _N_OPTIONS[code]:
        raise ValueError("route options too short for the scenario")


@numba.njit(cache=True)
def params_one(code, key, i, R, sopt, n_samples, dt):
    """Fill row ``i`` of the route arrays with episode ``key``'s parameters.

    The arrays' sizes (legs, components, cycles) are taken as allocated by ``route_params``
    for the same ``(scenario, n_samples, dt, opt)``. The paper route is only started (see the
    module docstring): :func:`positions_one` builds its legs; the random route's ``carry[i]``
    is reset to zero.

    Args:
        code: ``SCENARIO_CODE[scenario]``.
        key: the episode key (``np.uint64``).
        i: the row to fill.
        R: :func:`route_tuple` of the arrays.
        sopt: :func:`pack_options` of the scenario.
        n_samples: track length the routes are drawn for.
        dt: sample period [s].

    Raises:
        ValueError: for an unknown ``code`` or a row outside the arrays.
    """
    _check_args(R, i, code, sopt)
    if code == _PAPER:
        _paper_params(key, i, R[0], R[1], R[10], sopt, n_samples, dt)
    elif code == _RANDOM:
        _random_params(key, i, R[3], R[4], R[5], R[6], R[7], sopt)
    elif code == _STOP_AND_GO:
        _stop_and_go_params(key, i, R[0], R[1], R[8], R[9], sopt, n_samples, dt)
    else:
        raise ValueError("unknown route code")


@numba.njit(cache=True)
def positions_one(code, key, R, i, first, n, sopt, n_samples, dt, out):
    """Positions of samples ``first .. first + n - 1`` of episode ``i`` into ``out[:n]``.

    Blocks of an episode go in order from sample 0, each starting at the previous one's last
    sample; the random route continues from ``carry[i]`` and leaves its last position there.

    Args:
        code: ``SCENARIO_CODE[scenario]``.
        key: the episode key (the paper route builds its legs as the blocks reach them).
        R: :func:`route_tuple` of the arrays filled by :func:`params_one`.
        i: the episode's row.
        first: the block's first sample index (>= 0).
        n: number of samples (1 .. ``out.shape[0]``).
        sopt: :func:`pack_options` of the scenario.
        n_samples: track length the routes were drawn for (sets the sample cap).
        dt: sample period [s].
        out: float64 ``(>= n, 2)`` scratch that receives the positions [m].

    Raises:
        ValueError: for an unknown ``code``, a row outside the arrays or a block that does not
            fit ``out``.
    """
    _check_args(R, i, code, sopt)
    if n < 1 or n > out.shape[0] or out.shape[1] != 2 or first < 0:
        raise ValueError("route block does not fit its output")
    if code == _PAPER:
        _paper_positions(key, R[0], R[1], R[2], R[10], i, first, n, sopt, n_samples, dt,
                         out)
    elif code == _RANDOM:
        _random_positions(R[3], R[4], R[5], R[6], R[7], i, first, n, dt, out)
    elif code == _STOP_AND_GO:
        _stop_and_go_positions(R[0], R[1], R[8], R[9], i, first, n, sopt, n_samples, dt, out)
    else:
        raise ValueError("unknown route code")
