"""Prey motion: scenario options, batched track generation, replay loading, the evasive prey.

Every exogenous scenario produces a planar position track sampled at ``dt`` for a batch of
episodes at once (no Python loop over episodes), either whole (``exogenous_tracks``) or lazily:
per-episode parameters at reset (``route_start``) and blocks of samples on demand
(``route_block``), bit-identical to the whole track. The routes themselves are written once in
column form in ``core.routes`` (which both backends run). Velocities are forward differences,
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
from uav_chase_env.core.routes import LAZY, route_block, route_params, route_start

__all__ = ["LAZY", "route_block", "route_params", "route_start"]  # the routes' NumPy driver, re-exported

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


# --------------------------------------------------------------------------- exogenous routes
def paper_tracks(keys: np.ndarray, n_samples: int, dt: float, opt: Mapping[str, Any]) -> np.ndarray:
    """Routes over the road grid, ``(M, n_samples, 2)`` positions [m] (one block of the lazy route)."""
    return _whole("paper", keys, n_samples, dt, opt)


def random_tracks(keys: np.ndarray, n_samples: int, dt: float, opt: Mapping[str, Any]) -> np.ndarray:
    """Band-limited random velocity within speed and acceleration limits (one block)."""
    return _whole("random", keys, n_samples, dt, opt)


def stop_and_go_tracks(keys: np.ndarray, n_samples: int, dt: float, opt: Mapping[str, Any]) -> np.ndarray:
    """Straight road, go/stop cycles with trapezoidal speed profiles (one block)."""
    return _whole("stop_and_go", keys, n_samples, dt, opt)


def _whole(scenario: str, keys: np.ndarray, n_samples: int, dt: float, opt) -> np.ndarray:
    """A whole track: the lazy route evaluated as a single block from sample 0."""
    m = keys.shape[0]
    params = route_start(scenario, keys, n_samples, dt, opt)
    return route_block(scenario, params, np.arange(m), np.zeros(m, dtype=np.int64), n_samples,
                       n_samples, dt, opt, keys)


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
    # Flee to the side the chaser is not on. A stopped prey heads straight away from the chaser,
    # so the chaser is exactly behind it and the side a tie (the product is 0 up to rounding):
    # ties go left (+1), as exact arithmetic has it, so that rounding never picks the side.
    side = xp.where(lx * dx + ly * dy < -1e-9 * dsafe, -1.0, 1.0)
    # Cruise: hold cruise speed, weave gently.
    c_fwd = xp.clip(cruise_speed - speed, -1.0, 1.0) * 0.5 * a_max
    c_left = 0.4 * a_max * xp.sin(w_freq * time + w_phase)
    cruise_x, cruise_y = c_fwd * fx + c_left * lx, c_fwd * fy + c_left * ly
    flee_x = a_max * (0.8 * side * lx + 0.6 * fx)
    flee_y = a_max * (0.8 * side * ly + 0.6 * fy)
    # Brake: against the velocity, at most a_max, stopping within 0.1 s. Written along the
    # velocity itself (not its direction), so a prey that has (nearly) stopped comes to rest
    # instead of being pushed along the fallback heading by its leftover rounding.
    tb = xp.maximum(speed / a_max, 0.1)
    react = dist < react_radius
    brake = dist < brake_radius
    ax = xp.where(brake, -pvx / tb, xp.where(react, flee_x, cruise_x))
    ay = xp.where(brake, -pvy / tb, xp.where(react, flee_y, cruise_y))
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
