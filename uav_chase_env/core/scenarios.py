"""Prey motion: scenario options, batched track generation, replay loading, the evasive prey.

Every exogenous scenario produces a planar position track sampled at ``dt`` for a batch of
episodes at once (no Python loop over episodes), either whole (``exogenous_tracks``) or lazily:
per-episode parameters at reset (``route_params``) and blocks of samples on demand
(``route_block``), bit-identical to the whole track. Velocities are forward differences,
``v(k) = (x(k+1) - x(k)) / T``, so the prey obeys eq. (1) of the paper *exactly*:
``x(k+1) = x(k) + T v(k)``, ``v(k+1) = v(k) + T a(k)`` with ``a(k) = (v(k+1) - v(k)) / T`` the
unknown acceleration input. The ``evasive`` prey reacts to the chaser and is integrated step by
step with eq. (1) instead (:func:`evasive_accel`).

Scenarios and their options (defaults in brackets):

``paper``: the MOUT-like road grid of Section V. Streets run east-west every ``block`` m
    [50] on ``n_rows`` rows [5] (a 200 m tall map) and north-south every ``block`` m; the route
    leaves the west edge and alternates east legs of 1..``max_east_blocks`` [3] blocks with
    north/south legs of 1..``max_vertical_blocks`` [2] blocks, chosen from the seed. On straights
    the prey is always accelerating or braking at ``accel`` [3 m/s^2] up to ``v_max``
    [25 m/s]; it takes turns at ``v_turn`` [7.5 m/s] on quarter circles of radius
    ``v_turn^2 / accel`` (18.75 m), so the magnitude of its acceleration is ``accel`` there
    too.
``random``: band-limited random velocity (sum of ``n_components`` [4] sinusoids per axis with
    frequencies up to ``bandwidth`` [0.2 Hz]) around a random mean velocity; amplitudes are
    scaled so that the speed stays below ``v_max`` [20 m/s] and the acceleration below
    ``accel_max`` [3 m/s^2].
``stop_and_go``: a straight road at a random heading (``heading_random`` [True]); cycles of
    accelerating at ``accel`` [3 m/s^2] to a cruise speed in [``v_min``, ``v_max``]
    [5, 20 m/s], cruising ``cruise_time`` [1, 5] s, braking to a stop, and waiting
    ``stop_time`` [1, 4] s.
``evasive``: reacts to the chaser (it sees the UAV): brakes hard when the chaser is within
    ``brake_radius`` [10 m] (it hides under the UAV, which a fixed wing cannot do), turns away
    and accelerates when within ``react_radius`` [60 m], otherwise weaves at ``cruise_speed``
    [12 m/s]. Limits ``v_max`` [20 m/s], ``accel_max`` [4 m/s^2].
``controlled``: the prey is an agent (``uav_chase_env.games``, ``core.prey``): eq. (1) driven
    by the agent's action, limits ``accel_max`` [3 m/s^2] and ``v_max`` [25 m/s], inside the
    square map ``|x|, |y| <= bound`` [1000 m]; it starts at the origin heading +x at
    ``cruise_speed`` [10 m/s] (a start every sub-env of a game shares). With ``road``
    [False] it drives a road grid of spacing ``block`` [50 m] and turns at ``v_turn``
    [7.5 m/s] at most (``core.prey.road_prey_cols``). In the single env the action is zero:
    a straight drive.
``replay``: a recorded ``(K, 2)`` track (array or CSV path) given as ``prey_trajectory=`` or
    ``reset(options={"prey_trajectory": ...})``; the prey is at ``track[k]`` after ``k`` steps.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from uav_chase_env.core import rng
from uav_chase_env.core.ops import NUMPY
from uav_chase_env.core.rng import Stream

SCENARIO_DEFAULTS: dict[str, dict[str, Any]] = {
    "paper": {
        "block": 50.0,
        "n_rows": 5,
        "max_east_blocks": 3,
        "max_vertical_blocks": 2,
        "v_turn": 7.5,
        "v_max": 25.0,
        "accel": 3.0,
    },
    "random": {"v_max": 20.0, "accel_max": 3.0, "bandwidth": 0.2, "n_components": 4},
    "stop_and_go": {
        "accel": 3.0,
        "v_min": 5.0,
        "v_max": 20.0,
        "cruise_time": (1.0, 5.0),
        "stop_time": (1.0, 4.0),
        "heading_random": True,
    },
    "evasive": {
        "v_max": 20.0,
        "accel_max": 4.0,
        "cruise_speed": 12.0,
        "brake_radius": 10.0,
        "react_radius": 60.0,
        "heading_random": True,
    },
    "replay": {},
    # The prey agent of uav_chase_env.games (core.prey): the paper's limits, a square map.
    "controlled": {"v_max": 25.0, "accel_max": 3.0, "cruise_speed": 10.0, "bound": 1000.0,
                   "road": False, "block": 50.0, "v_turn": 7.5},
}

MIN_TRACK_LEN = 3


# --------------------------------------------------------------------------- validation
def validate_options(scenario: str, options: Mapping[str, Any]) -> dict[str, Any]:
    """Merge ``options`` over the scenario's defaults; unknown keys or bad values raise."""
    defaults = SCENARIO_DEFAULTS[scenario]
    unknown = sorted(set(options) - set(defaults))
    if unknown:
        raise ValueError(
            f"invalid scenario_options: unknown option(s) {unknown} for scenario {scenario!r}; "
            f"valid options are {sorted(defaults)}"
        )
    out = dict(defaults)
    out.update(options)
    for key, value in out.items():
        name = f"scenario_options[{key!r}]"
        default = defaults[key]
        if isinstance(default, bool):
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"invalid {name}={value!r}: must be True or False")
            out[key] = bool(value)
        elif isinstance(default, tuple):
            try:
                lo, hi = (float(v) for v in value)
            except (TypeError, ValueError):
                raise ValueError(f"invalid {name}={value!r}: must be a (low, high) pair") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
                raise ValueError(f"invalid {name}={value!r}: need 0 <= low <= high, finite")
            out[key] = (lo, hi)
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"invalid {name}={value!r}: must be an integer >= 1")
            out[key] = int(value)
        else:
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise ValueError(f"invalid {name}={value!r}: must be a number")
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"invalid {name}={value!r}: must be finite and > 0")
            out[key] = float(value)
    if scenario == "paper" and out["v_turn"] > out["v_max"]:
        raise ValueError("invalid scenario_options['v_turn']: must be <= v_max")
    if scenario == "paper" and out["block"] < 2.0 * out["v_turn"] ** 2 / out["accel"]:
        # A one-block leg between two turns is trimmed by a turn radius v_turn^2/accel at each
        # end; a shorter block would give it a negative length (and a time-reversed schedule).
        raise ValueError(
            f"invalid scenario_options['block']={out['block']!r}: must be >= 2 v_turn^2 / accel "
            f"= {2.0 * out['v_turn'] ** 2 / out['accel']:g} m (two turn radii)"
        )
    if scenario in ("stop_and_go",) and out["v_min"] > out["v_max"]:
        raise ValueError("invalid scenario_options['v_min']: must be <= v_max")
    if scenario == "controlled" and out["block"] > out["bound"]:
        raise ValueError("invalid scenario_options['block']: must be <= bound (a street inside the map)")
    if scenario == "controlled" and out["v_turn"] > out["v_max"]:
        raise ValueError("invalid scenario_options['v_turn']: must be <= v_max")
    if scenario in ("evasive", "controlled") and out["cruise_speed"] > out["v_max"]:
        raise ValueError("invalid scenario_options['cruise_speed']: must be <= v_max")
    return out


def load_track(value: Any, dt: float, field: str = "prey_trajectory",
               speed_max: float = math.inf) -> np.ndarray:
    """Validate a recorded track: a ``(K, 2)`` array-like of positions [m] or a CSV path.

    The CSV has two numeric columns (x, y), comma separated, optionally a header line.
    Consecutive samples are ``dt`` [s] apart; the speed they imply must not exceed
    ``speed_max`` [m/s] (the config's ``replay_speed_max``): a jump in a recording is an error
    of the recording, not a prey the chaser could follow.

    Raises:
        ValueError: naming ``field`` and what is wrong (missing/unreadable file, non-numeric
            content, wrong shape, fewer than 3 samples, NaN or inf, an implied speed above
            ``speed_max`` at a named sample).
    """
    if isinstance(value, (str, os.PathLike)):
        path = os.fspath(value)
        if not os.path.isfile(path):
            raise ValueError(f"invalid {field}: no such file {path!r}")
        try:
            with open(path, encoding="utf-8") as fh:
                lines = [ln.strip() for ln in fh if ln.strip()]
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f"invalid {field}: cannot read {path!r}: {exc}") from None
        if lines and not _is_numeric_row(lines[0]):
            lines = lines[1:]  # header
        rows = []
        for i, ln in enumerate(lines):
            if not _is_numeric_row(ln):
                raise ValueError(f"invalid {field}: {path!r} line {i + 1} is not numeric: {ln[:60]!r}")
            rows.append([float(v) for v in ln.split(",")])
        if any(len(r) != 2 for r in rows):
            raise ValueError(f"invalid {field}: {path!r} must have exactly 2 columns (x, y)")
        value = rows
    try:
        track = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"invalid {field}: not a numeric (K, 2) array") from None
    if track.ndim != 2 or track.shape[1] != 2:
        raise ValueError(f"invalid {field}: shape {track.shape}, expected (K, 2) positions")
    if track.shape[0] < MIN_TRACK_LEN:
        raise ValueError(
            f"invalid {field}: {track.shape[0]} samples is too short, need at least {MIN_TRACK_LEN}"
        )
    if not np.isfinite(track).all():
        bad = int(np.argwhere(~np.isfinite(track))[0, 0])
        raise ValueError(f"invalid {field}: non-finite value (NaN/inf) at sample {bad}")
    speed = np.hypot(*np.diff(track, axis=0).T) / dt  # (K-1,) [m/s] from sample i to i + 1
    if speed.max() > speed_max:
        i = int(np.argmax(speed > speed_max))
        raise ValueError(
            f"invalid {field}: samples {i} and {i + 1} imply {speed[i]:.4g} m/s, above "
            f"replay_speed_max={speed_max:g} m/s (a jump in the recording, or the wrong dt={dt:g} s)"
        )
    track.setflags(write=False)
    return track


def _is_numeric_row(line: str) -> bool:
    try:
        [float(v) for v in line.split(",")]
    except ValueError:
        return False
    return True


# --------------------------------------------------------------------------- helpers
def velocities_from_positions(pos: np.ndarray, dt: float) -> np.ndarray:
    """Forward differences ``(x(k+1) - x(k)) / T`` along axis 1; the last sample repeats."""
    vel = np.empty_like(pos)
    vel[:, :-1] = (pos[:, 1:] - pos[:, :-1]) / dt
    vel[:, -1] = vel[:, -2]
    return vel


def _trapezoid_distance(tau, v0, v_pk, accel, t_acc, t_cruise):
    """Distance after ``tau`` s on a straight: v0 -> v_pk at +accel, cruise, back to v0."""
    ta = np.minimum(tau, t_acc)
    s = v0 * ta + 0.5 * accel * ta**2
    tc = np.minimum(np.maximum(tau - t_acc, 0.0), t_cruise)
    s = s + v_pk * tc
    td = np.minimum(np.maximum(tau - t_acc - t_cruise, 0.0), t_acc)
    s = s + np.where(tau > t_acc + t_cruise, v_pk * td - 0.5 * accel * td**2, 0.0)
    return s


# --------------------------------------------------------------------------- paper road grid
def _paper_route(u: np.ndarray, opt: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Corners ``(M, n_legs+1, 2)`` and leg directions ``(M, n_legs, 2)`` of random routes.

    Legs alternate east (1..max_east_blocks blocks) and north/south (1..max_vertical_blocks,
    staying within the rows). The row after a vertical leg depends on the row before it, so the
    vertical legs are resolved as transition tables over every possible row (vectorised), then
    chained by one gather per vertical leg.
    """
    m, n_legs, _ = u.shape
    block, n_rows = opt["block"], opt["n_rows"]
    row0 = np.floor(u[:, 0, 2] * n_rows).astype(np.int64)
    direc = np.zeros((m, n_legs, 2))
    disp = np.zeros((m, n_legs + 1, 2))
    disp[:, 0, 1] = row0 * block  # corner 0; the cumulative sum below adds the legs
    east = np.arange(n_legs) if n_rows == 1 else np.arange(0, n_legs, 2)
    k_e = 1 + np.floor(u[:, east, 0] * opt["max_east_blocks"]).astype(np.int64)
    direc[:, east, 0] = 1.0
    disp[:, east + 1, 0] = k_e * block
    if n_rows > 1:
        vert = np.arange(1, n_legs, 2)
        s = np.arange(n_rows)
        up_room, down_room = n_rows - 1 - s, s
        u0, u1 = u[:, vert, 0][..., None], u[:, vert, 1][..., None]
        go_up = np.where(up_room == 0, False, np.where(down_room == 0, True, u1 < 0.5))
        room = np.where(go_up, up_room, down_room)
        k_tab = 1 + np.floor(u0 * np.minimum(room, opt["max_vertical_blocks"])).astype(np.int64)
        sgn_tab = np.where(go_up, 1.0, -1.0)
        next_tab = s + (sgn_tab * k_tab).astype(np.int64)
        ar = np.arange(m)
        before = np.empty((m, vert.shape[0]), dtype=np.int64)
        row = row0
        for j in range(vert.shape[0]):  # a dozen vertical legs, vectorised over episodes
            before[:, j] = row
            row = next_tab[ar, j, row]
        k = k_tab[ar[:, None], np.arange(vert.shape[0]), before]
        sgn = sgn_tab[ar[:, None], np.arange(vert.shape[0]), before]
        direc[:, vert, 1] = sgn
        disp[:, vert + 1] = direc[:, vert] * (k * block)[..., None]
    # Corners are sums of whole blocks: exact in floating point, in any order.
    return np.cumsum(disp, axis=1), direc


def paper_tracks(keys: np.ndarray, n_samples: int, dt: float, opt: Mapping[str, Any]) -> np.ndarray:
    """Routes over the road grid, ``(M, n_samples, 2)`` positions [m] (one block of the lazy route)."""
    return _whole("paper", keys, n_samples, dt, opt)


# --------------------------------------------------------------------------- random
def random_tracks(keys: np.ndarray, n_samples: int, dt: float, opt: Mapping[str, Any]) -> np.ndarray:
    """Band-limited random velocity within speed and acceleration limits (one block)."""
    return _whole("random", keys, n_samples, dt, opt)


# --------------------------------------------------------------------------- stop and go
def stop_and_go_tracks(keys: np.ndarray, n_samples: int, dt: float, opt: Mapping[str, Any]) -> np.ndarray:
    """Straight road, go/stop cycles with trapezoidal speed profiles (one block)."""
    return _whole("stop_and_go", keys, n_samples, dt, opt)


def _whole(scenario: str, keys: np.ndarray, n_samples: int, dt: float, opt) -> np.ndarray:
    """A whole track: the lazy route evaluated as a single block from sample 0."""
    m = keys.shape[0]
    params = route_params(scenario, keys, n_samples, dt, opt)
    return route_block(scenario, params, np.arange(m), np.zeros(m, dtype=np.int64), n_samples,
                       n_samples, dt, opt)


EXOGENOUS = {"paper": paper_tracks, "random": random_tracks, "stop_and_go": stop_and_go_tracks}


def exogenous_tracks(scenario: str, keys: np.ndarray, n_samples: int, dt: float, opt) -> np.ndarray:
    """Positions ``(M, n_samples, 2)`` of an exogenous scenario, starting at the origin frame."""
    return EXOGENOUS[scenario](keys, n_samples, dt, opt)


def replay_positions(track: np.ndarray, n_preroll: int, n_samples: int, dt: float) -> np.ndarray:
    """``(n_samples, 2)`` positions: ``track`` starting at index ``n_preroll``, extrapolated at
    constant velocity before its start and after its end."""
    v0 = (track[1] - track[0]) / dt
    v1 = (track[-1] - track[-2]) / dt
    out = np.empty((n_samples, 2))
    k = np.arange(n_samples) - n_preroll
    inside = (k >= 0) & (k < track.shape[0])
    out[inside] = track[k[inside]]
    before = k < 0
    out[before] = track[0] + v0 * (k[before, None] * dt)
    after = k >= track.shape[0]
    out[after] = track[-1] + v1 * ((k[after, None] - track.shape[0] + 1) * dt)
    return out


# --------------------------------------------------------------------------- evasive
def evasive_start_cols(xp, u0, u1, u2, heading_random, cruise_speed):
    """The evasive prey's start velocity ``(vx, vy)`` and weave ``(frequency [rad/s], phase)``
    from its three ``Stream.ROUTE`` uniforms, in column form."""
    h = xp.where(heading_random, 2 * math.pi * u0, 0.0)
    return (cruise_speed * xp.cos(h), cruise_speed * xp.sin(h), 2 * math.pi * (0.05 + 0.15 * u1),
            2 * math.pi * u2)


def evasive_init(keys: np.ndarray, opt: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Initial velocity ``(M, 2)`` and weave parameters ``(M, 2)`` (rad/s, phase)."""
    u = rng.uniform(keys, Stream.ROUTE, (3,))
    heading_random = bool(opt.get("heading_random", False))  # (the controlled prey: never)
    vx, vy, freq, phase = evasive_start_cols(NUMPY, u[:, 0], u[:, 1], u[:, 2], heading_random,
                                             opt["cruise_speed"])
    return np.stack([vx, vy], -1), np.stack([freq, phase], -1)


#: The evasive prey's numeric options, in the order of :func:`evasive_params`.
EVASIVE_PARAMS = ("accel_max", "cruise_speed", "react_radius", "brake_radius", "v_max")


def evasive_params(opt: Mapping[str, Any]) -> tuple[float, ...]:
    """The tuple of floats the evasive column functions take (``EVASIVE_PARAMS`` of ``opt``):
    plain numbers, so that the functions also compile with Numba."""
    return tuple(float(opt[k]) for k in EVASIVE_PARAMS)


def evasive_accel_cols(xp, ppx, ppy, pvx, pvy, cx, cy, time, w_freq, w_phase, prm):
    """Acceleration ``(ax, ay)`` of the evasive prey in column form (see ``core.ops``);
    ``prm`` is :func:`evasive_params` of the scenario options."""
    a_max, cruise_speed, react_radius, brake_radius = prm[0], prm[1], prm[2], prm[3]
    dx, dy = ppx - cx, ppy - cy
    dist = xp.hypot(dx, dy)
    speed = xp.hypot(pvx, pvy)
    safe = xp.maximum(speed, 1e-6)
    moving = speed > 1e-6
    dsafe = xp.maximum(dist, 1e-6)
    fx = xp.where(moving, pvx / safe, dx / dsafe)
    fy = xp.where(moving, pvy / safe, dy / dsafe)
    lx, ly = -fy, fx
    side = xp.where(lx * dx + ly * dy >= 0, 1.0, -1.0)
    # Cruise: hold cruise speed, weave gently.
    c_fwd = xp.clip(cruise_speed - speed, -1.0, 1.0) * 0.5 * a_max
    c_left = 0.4 * a_max * xp.sin(w_freq * time + w_phase)
    cruise_x, cruise_y = c_fwd * fx + c_left * lx, c_fwd * fy + c_left * ly
    flee_x = a_max * (0.8 * side * lx + 0.6 * fx)
    flee_y = a_max * (0.8 * side * ly + 0.6 * fy)
    b = -xp.minimum(a_max, speed / 0.1)
    react = dist < react_radius
    brake = dist < brake_radius
    ax = xp.where(brake, b * fx, xp.where(react, flee_x, cruise_x))
    ay = xp.where(brake, b * fy, xp.where(react, flee_y, cruise_y))
    return ax, ay


def evasive_accel(prey_pos, prey_vel, chaser_xy, time, weave, opt) -> np.ndarray:
    """Acceleration ``(N, 2)`` of the evasive prey given the chaser's ground position."""
    ax, ay = evasive_accel_cols(NUMPY, prey_pos[:, 0], prey_pos[:, 1], prey_vel[:, 0], prey_vel[:, 1],
                                chaser_xy[:, 0], chaser_xy[:, 1], time, weave[:, 0], weave[:, 1],
                                evasive_params(opt))
    return np.stack([ax, ay], -1)


def evasive_prey_cols(xp, ppx, ppy, pvx, pvy, cx, cy, time, w_freq, w_phase, dt, prm):
    """One step of eq. (1) for the evasive prey: new ``(px, py, vx, vy)``, speed-limited
    (``prm`` as in :func:`evasive_accel_cols`)."""
    ax, ay = evasive_accel_cols(xp, ppx, ppy, pvx, pvy, cx, cy, time, w_freq, w_phase, prm)
    nvx, nvy = pvx + dt * ax, pvy + dt * ay
    sp = xp.hypot(nvx, nvy)
    vmax = prm[4]
    k = xp.where(sp > vmax, vmax / xp.maximum(sp, 1e-12), 1.0)
    return ppx + dt * pvx, ppy + dt * pvy, nvx * k, nvy * k


# --------------------------------------------------------------------------- lazy evaluation
# An episode's route is fixed at reset by a few parameters per episode (`route_params`); its
# positions are then evaluated in blocks of samples as the episode reaches them
# (`route_block`), elementwise with the same expressions at the same times as the whole-track
# functions above, so a lazily evaluated track equals the whole one bit for bit
# (tests/test_core_scenarios_lazy.py). The piece active at sample k is the number of pieces
# started by then (t_start <= k dt, compared exactly, as the whole-track lookup does for one
# episode) minus one: each piece's first sample index is found once at reset, and a block
# counts them with one integer `searchsorted` over all its episodes.
LAZY = ("paper", "random", "stop_and_go")

#: Sample indices are counted up to this bound beyond the track (blocks may run past its end).
_SAMPLE_CAP_MARGIN = 4096


def _first_samples(t_start: np.ndarray, dt: float, cap: int) -> np.ndarray:
    """Smallest ``k`` with ``k * dt >= t_start`` (elementwise, exact), clipped to ``cap``."""
    lim = np.minimum(t_start / dt, cap)
    c = np.ceil(lim)
    # The division rounds: step once each way so that the float comparison decides, exactly
    # as `k * dt >= t_start` does for the samples.
    c = np.where((c - 1) * dt >= t_start, c - 1, c)
    c = np.where(c * dt < t_start, c + 1, c)
    return np.minimum(np.maximum(c, 0), cap).astype(np.int64)


def _block_pieces(first_k: np.ndarray, rows: np.ndarray, k: np.ndarray, cap: int) -> np.ndarray:
    """Active piece ``(M, B)`` at samples ``k`` of episodes ``rows``: pieces started, minus one."""
    fk = first_k[rows]  # (M, J), non-decreasing along J, values in [0, cap]
    m, j = fk.shape
    off = (np.arange(m, dtype=np.int64) * (cap + 1))[:, None]
    started = np.searchsorted((fk + off).ravel(), (np.minimum(k, cap) + off).ravel(), side="right")
    started = started.reshape(k.shape) - off // (cap + 1) * j
    return np.minimum(np.maximum(started - 1, 0), j - 1)


def _paper_params(keys, n_samples, dt, opt):
    m = keys.shape[0]
    v_t, v_max, acc = opt["v_turn"], opt["v_max"], opt["accel"]
    radius = v_t**2 / acc
    n_legs = int(math.ceil(n_samples * dt * v_max / opt["block"])) + 3
    u = rng.uniform(keys, Stream.ROUTE, (n_legs, 3))
    corner, direc = _paper_route(u, opt)
    seg_len = np.linalg.norm(corner[:, 1:] - corner[:, :-1], axis=-1)
    turns = direc[:, 1:, 0] * direc[:, :-1, 1] * -1 + direc[:, :-1, 0] * direc[:, 1:, 1]
    turning = np.abs(turns) > 0.5
    trim_start = np.concatenate([np.zeros((m, 1)), np.where(turning, radius, 0.0)], 1)
    trim_end = np.concatenate([np.where(turning, radius, 0.0), np.zeros((m, 1))], 1)
    straight = seg_len - trim_start - trim_end
    straight[:, -1] = 1e9
    v_pk = np.minimum(np.sqrt(v_t**2 + acc * straight), v_max)
    t_acc = (v_pk - v_t) / acc
    d_acc = (v_pk**2 - v_t**2) / (2 * acc)
    t_cr = np.maximum(straight - 2 * d_acc, 0.0) / v_pk
    t_arc = np.where(turning, 0.5 * math.pi * radius / v_t, 0.0)
    dur = np.zeros((m, 2 * n_legs - 1))
    dur[:, 0::2] = 2 * t_acc + t_cr
    dur[:, 1::2] = t_arc
    t_start = np.concatenate([np.zeros((m, 1)), np.cumsum(dur, 1)[:, :-1]], 1)
    start = corner[:, :-1] + direc * trim_start[..., None]
    d0, c = direc[:, :-1], corner[:, 1:-1]
    left = np.stack([-d0[..., 1], d0[..., 0]], -1)
    centre = c - radius * d0 + radius * turns[..., None] * left
    r0 = (c - radius * d0) - centre
    theta0 = np.arctan2(r0[..., 1], r0[..., 0])
    omega = turns * (v_t / radius)
    # Per leg: straight (v_pk, t_acc, t_cr, start x/y, dir x/y) and the arc after it (centre
    # x/y, theta0, omega; zeros after the last leg), one (M, 11, legs) table: a block gathers
    # each quantity with one flat `take` into a contiguous array.
    zero = np.zeros((m, 1))
    cap = n_samples + _SAMPLE_CAP_MARGIN
    leg = np.stack([v_pk, t_acc, t_cr, start[..., 0], start[..., 1], direc[..., 0], direc[..., 1],
                    np.concatenate([centre[..., 0], zero], 1), np.concatenate([centre[..., 1], zero], 1),
                    np.concatenate([theta0, zero], 1), np.concatenate([omega, zero], 1)], 1)
    return {"t_start": t_start, "first_k": _first_samples(t_start, dt, cap), "leg": leg}


def _paper_block(p, rows, k, dt, opt, cap):
    v_t, acc = opt["v_turn"], opt["accel"]
    radius = v_t**2 / acc
    times = k * dt
    piece = _block_pieces(p["first_k"], rows, k, cap)
    j = p["t_start"].shape[1]
    tau = times - p["t_start"].ravel().take(rows[:, None] * j + piece)
    table = p["leg"]
    nq, nl = table.shape[1:]
    base = rows[:, None] * (nq * nl) + piece // 2
    flat = table.ravel()

    def leg(q):
        return flat.take(base + q * nl)

    is_arc = (piece % 2) == 1
    s = _trapezoid_distance(tau, v_t, leg(0), acc, leg(1), leg(2))
    theta = leg(9) + leg(10) * tau
    out = np.empty((2,) + k.shape)
    out[0] = np.where(is_arc, leg(7) + radius * np.cos(theta), leg(3) + leg(5) * s)
    out[1] = np.where(is_arc, leg(8) + radius * np.sin(theta), leg(4) + leg(6) * s)
    return np.moveaxis(out, 0, -1)


def _random_params(keys, n_samples, dt, opt):
    nc = opt["n_components"]
    u = rng.uniform(keys, Stream.ROUTE, (2, nc, 3))
    w = 2 * math.pi * opt["bandwidth"] * (0.2 + 0.8 * u[..., 0])
    phase = 2 * math.pi * u[..., 1]
    rel = 0.2 + 0.8 * u[..., 2]
    head = rng.uniform(keys, Stream.ROUTE_B, (2,))
    v_mean = 0.5 * opt["v_max"] * head[:, 0]
    mean = v_mean[:, None] * np.stack([np.cos(2 * math.pi * head[:, 1]), np.sin(2 * math.pi * head[:, 1])], 1)
    s2 = math.sqrt(2.0)
    c_v = (opt["v_max"] - v_mean)[:, None] / s2 / rel.sum(-1)
    c_a = opt["accel_max"] / s2 / (rel * w).sum(-1)
    amp = np.minimum(c_v, c_a)[..., None] * rel
    return {"amp": amp, "w": w, "phase": phase, "mean": mean, "carry": np.zeros((keys.shape[0], 2))}


def _random_block(p, rows, k, dt, opt, cap):
    # Positions are the running sum of velocity * dt: block [k0, k0 + B] continues from the
    # carried position at k0 (the last sample of the block before), in the same order.
    t = k[:, :-1] * dt
    vel = p["mean"][rows][:, None, :] + np.einsum(
        "mac,mtac->mta", p["amp"][rows],
        np.cos(p["w"][rows][:, None] * t[:, :, None, None] + p["phase"][rows][:, None])
    )
    out = np.empty(k.shape + (2,))
    out[:, 0] = p["carry"][rows]
    out[:, 1:] = vel * dt
    np.cumsum(out, axis=1, out=out)
    return out


def _stop_and_go_params(keys, n_samples, dt, opt):
    m = keys.shape[0]
    acc = opt["accel"]
    (c_lo, c_hi), (s_lo, s_hi) = opt["cruise_time"], opt["stop_time"]
    min_cycle = max(s_lo, 0.0) + c_lo + 2 * opt["v_min"] / acc
    n_cyc = int(math.ceil(n_samples * dt / max(min_cycle, dt))) + 2
    u = rng.uniform(keys, Stream.ROUTE, (n_cyc, 3))
    v_c = opt["v_min"] + (opt["v_max"] - opt["v_min"]) * u[..., 0]
    t_cr = c_lo + (c_hi - c_lo) * u[..., 1]
    t_st = s_lo + (s_hi - s_lo) * u[..., 2]
    t_acc = v_c / acc
    dist = v_c * t_acc + v_c * t_cr
    dur = np.zeros((m, 2 * n_cyc))
    dur[:, 0::2] = 2 * t_acc + t_cr
    dur[:, 1::2] = t_st
    t_start = np.concatenate([np.zeros((m, 1)), np.cumsum(dur, 1)[:, :-1]], 1)
    s_start = np.concatenate([np.zeros((m, 1)), np.cumsum(dist, 1)[:, :-1]], 1)
    if opt["heading_random"]:
        h = 2 * math.pi * rng.uniform(keys, Stream.ROUTE_B, (1,))[:, 0]
    else:
        h = np.zeros(m)
    cap = n_samples + _SAMPLE_CAP_MARGIN
    return {"t_start": t_start, "first_k": _first_samples(t_start, dt, cap),
            "cyc": np.stack([v_c, t_acc, t_cr, dist, s_start], -1),
            "heading": np.stack([np.cos(h), np.sin(h)], -1)}


def _stop_and_go_block(p, rows, k, dt, opt, cap):
    times = k * dt
    piece = _block_pieces(p["first_k"], rows, k, cap)
    tau = times - p["t_start"][rows[:, None], piece]
    cyc = p["cyc"][rows[:, None], piece // 2]  # (M, B, 5)
    s_go = _trapezoid_distance(tau, 0.0, cyc[..., 0], opt["accel"], cyc[..., 1], cyc[..., 2])
    s = cyc[..., 4] + np.where(piece % 2 == 0, s_go, cyc[..., 3])
    return s[..., None] * p["heading"][rows][:, None, :]


_LAZY_FUNCS = {
    "paper": (_paper_params, _paper_block),
    "random": (_random_params, _random_block),
    "stop_and_go": (_stop_and_go_params, _stop_and_go_block),
}


def route_params(scenario: str, keys: np.ndarray, n_samples: int, dt: float, opt) -> dict[str, np.ndarray]:
    """Per-episode parameters ``{name: (M, ...)}`` of the routes that :func:`exogenous_tracks`
    would evaluate over ``n_samples`` samples (the random scenario's entry ``carry`` is the
    position at the first sample of the next block, updated by :func:`route_block`)."""
    return _LAZY_FUNCS[scenario][0](keys, n_samples, dt, opt)


def route_block(scenario: str, params: dict[str, np.ndarray], rows: np.ndarray, first: np.ndarray,
                n: int, n_samples: int, dt: float, opt) -> np.ndarray:
    """Positions ``(M, n, 2)`` at samples ``first .. first + n - 1`` of the routes ``rows``.

    ``params`` are :func:`route_params` of all episodes (``rows`` index them) for tracks of
    ``n_samples`` samples. Bit-identical to the same samples of :func:`exogenous_tracks`
    (samples up to ``n_samples + 4096``). Blocks of an episode are evaluated in order from
    sample 0, each starting at the previous one's last sample (``first`` = previous
    ``first + n - 1``): the random scenario continues its running sum from there and updates
    ``params["carry"][rows]``.
    """
    k = first[:, None] + np.arange(n)
    out = _LAZY_FUNCS[scenario][1](params, rows, k.astype(np.float64) if scenario == "random" else k,
                                   dt, opt, n_samples + _SAMPLE_CAP_MARGIN)
    if scenario == "random":
        params["carry"][rows] = out[:, -1]
    return out
