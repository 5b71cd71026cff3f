"""The compiled driver of the exogenous prey routes: ``core.routes``' functions, compiled, run
one episode and one sample at a time.

The kernels read and write the arrays of ``core.routes.route_arrays``, in its layout, so the
compiled backend keeps the route state where the NumPy backend keeps it. :func:`params_one`
fills row ``i`` with the parameters of that episode's key (the scenario's ``*_start_rows``),
:func:`positions_one` evaluates one block of samples of row ``i`` (the scenario's piece
function or velocity at each sample). Everything a route computes is ``core.routes``' (see its
docstring for what agrees with the NumPy driver and how closely); this module only loops over
the samples, keeps the random route's running sum, finds the active piece by a forward scan and
dispatches on the scenario's code.

The paper route's legs are built as the samples reach them: a reset only starts the route
(the state of the leg-by-leg construction is its ``resume`` row), and a block first builds the
legs it reaches with ``core.routes.paper_leg_rows``; a 400-step episode reaches about a third of
the legs drawn for it.
"""

from __future__ import annotations

import numba
import numpy as np

from uav_chase_env.core import routes as cols
from uav_chase_env.core import scenarios
from uav_chase_env.core.numba_kernels import ops
from uav_chase_env.core.numba_kernels import rng as _compiled_rng  # noqa: F401  (the inlined draws)
from uav_chase_env.core.numba_kernels.columns import jit_model

#: The scenarios this driver evaluates, by the code the kernels dispatch on.
SCENARIO_CODE = {"paper": 0, "random": 1, "stop_and_go": 2}
#: The code of a scenario without a route (the evasive prey, a replayed track).
NO_ROUTE = -1
_PAPER, _RANDOM, _STOP_AND_GO = SCENARIO_CODE["paper"], SCENARIO_CODE["random"], SCENARIO_CODE["stop_and_go"]

ROUTE_FIELDS = cols.ROUTE_FIELDS
RESUME_LEN = cols.RESUME_LEN
# A scenario without a field gets a (1, ...) dummy of the field's kind, so that every
# scenario's tuple has one Numba type (one compilation for all of them).
_FIELD_KIND, _FIELDS, _FIXED = cols.FIELD_KIND, cols.FIELDS, cols.FIXED
# Positions in ROUTE_FIELDS of the arrays the kernels pass on.
(_T_START, _FIRST_K, _LEG, _AMP, _W, _PHASE, _MEAN, _CARRY, _CYC, _HEADING,
 _RESUME) = range(len(ROUTE_FIELDS))

_CAP_MARGIN = cols.SAMPLE_CAP_MARGIN
#: Length of pack_options' vector, by scenario code.
_N_OPTIONS = tuple(len(cols.pack_options(s, scenarios.validate_options(s, {})))
                   for s in sorted(SCENARIO_CODE, key=SCENARIO_CODE.get))

# What runs at every sample is inlined into the sample loops (a call would pass the arrays
# field by field at each sample); what runs per reset or per leg is called.
_INLINE = {"inline": "always"}
_paper_start = jit_model(cols.paper_start_rows)
_paper_leg = jit_model(cols.paper_leg_rows)
_paper_piece = jit_model(cols.paper_piece_cols, _INLINE)
_random_start = jit_model(cols.random_start_rows)
_random_velocity = jit_model(cols.random_velocity_cols, _INLINE)
_stop_and_go_start = jit_model(cols.stop_and_go_start_rows)
_stop_and_go_piece = jit_model(cols.stop_and_go_piece_cols, _INLINE)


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


# --------------------------------------------------------------------------- pieces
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


@numba.njit(cache=True)
def _paper_positions(key, t_start, first_k, table, resume, i, first, n, c, n_samples, dt, out):
    cap = n_samples + _CAP_MARGIN
    # Build the legs whose straight starts by the block's last sample (all once it reaches the cap).
    q_last = min(first + n - 1, cap)
    leg = np.int64(resume[i, 0])
    if leg < 0:
        raise ValueError("route resume row out of range")
    while leg < table.shape[1] and first_k[i, 2 * leg] <= q_last:
        _paper_leg(ops, key, i, leg, t_start, first_k, table, resume, c, n_samples, dt)
        leg += 1
    started = _started(first_k, i, min(first, cap))
    for j in range(n):
        started, piece, tau = _piece_at(t_start, first_k, i, started, first + j, cap, dt)
        out[j, 0], out[j, 1] = _paper_piece(ops, table, i, piece, tau, piece % 2 == 1, c)


@numba.njit(cache=True)
def _random_positions(amp, w, phase, mean, carry, i, first, n, dt, out):
    # The running sum of velocity * dt from the carried position.
    x, y = carry[i, 0], carry[i, 1]
    out[0, 0], out[0, 1] = x, y
    for j in range(1, n):
        vx, vy = _random_velocity(ops, amp, w, phase, mean, i, np.float64(first + j - 1) * dt)
        x = x + vx * dt
        y = y + vy * dt
        out[j, 0], out[j, 1] = x, y
    carry[i, 0], carry[i, 1] = x, y


@numba.njit(cache=True)
def _stop_and_go_positions(t_start, first_k, cyc, heading, i, first, n, c, n_samples, dt, out):
    cap = n_samples + _CAP_MARGIN
    started = _started(first_k, i, min(first, cap))
    for j in range(n):
        started, piece, tau = _piece_at(t_start, first_k, i, started, first + j, cap, dt)
        out[j, 0], out[j, 1] = _stop_and_go_piece(ops, cyc, heading, i, piece, tau, c)


# --------------------------------------------------------------------------- entry points
# Compiled on first use, for the argument types of the kernels' calls (int64 counts and rows,
# a uint64 key: the kernels pass no literals, which would each get a variant of their own).
# Not at import: a helper process compiling the step's functions on another core imports this
# module too (see .split_compile).
@numba.njit(cache=True)
def _check_args(R, i, code, sopt):
    """Row ``i`` exists in the scenario's arrays (``route_tuple`` checked that they agree) and
    ``sopt`` is as long as the scenario's options."""
    rows = R[_T_START].shape[0] if code != _RANDOM else R[_AMP].shape[0]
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
        _paper_start(ops, key, i, R[_T_START], R[_FIRST_K], R[_RESUME], sopt, n_samples, dt)
    elif code == _RANDOM:
        _random_start(ops, key, i, R[_AMP], R[_W], R[_PHASE], R[_MEAN], R[_CARRY], sopt)
    elif code == _STOP_AND_GO:
        _stop_and_go_start(ops, key, i, R[_T_START], R[_FIRST_K], R[_CYC], R[_HEADING], sopt, n_samples, dt)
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
        _paper_positions(key, R[_T_START], R[_FIRST_K], R[_LEG], R[_RESUME], i, first, n, sopt,
                         n_samples, dt, out)
    elif code == _RANDOM:
        _random_positions(R[_AMP], R[_W], R[_PHASE], R[_MEAN], R[_CARRY], i, first, n, dt, out)
    elif code == _STOP_AND_GO:
        _stop_and_go_positions(R[_T_START], R[_FIRST_K], R[_CYC], R[_HEADING], i, first, n, sopt,
                               n_samples, dt, out)
    else:
        raise ValueError("unknown route code")
