"""The model's constants as one flat, named record, built once from a config.

Every model function (``core.chaser``, ``core.reward``, ``core.step``, ``core.observation``)
reads its constants by name from a :class:`Params`: the NumPy path passes the NamedTuple itself
(attribute reads of Python floats), the compiled path the same fields as a one-element NumPy
record array (:func:`as_record`; Numba reads a record's fields by name as well, and a record
crosses into compiled code as cheaply as a plain array). One definition, two carriers.
"""

from __future__ import annotations

import functools
import math
import typing
from typing import NamedTuple

import numpy as np

from uav_chase_env.core.buildings import grid_of
from uav_chase_env.core.observation import N_OWN, SLOT
from uav_chase_env.core.reward import TERMS


class Params(NamedTuple):
    """Constants of one configuration (SI units; derived in :func:`from_config`)."""

    # Chaser: eq. (2), the fixed-wing autopilot and the envelope (core.chaser).
    dt: float  # step T [s]
    k_pos: float  # 1 / (tau_x tau_v) [1/s^2]
    inv_tau_v: float  # [1/s]
    inv_tau_x: float  # [1/s]
    inv_tau_psi: float  # [1/s]
    a_max: float  # [m/s^2]
    v_min: float  # [m/s]
    v_max: float  # [m/s]
    climb_max: float  # [m/s]
    z_lo: float  # altitude band [m]
    z_hi: float
    max_offset: float  # planar waypoint offset at |action| = 1 [m]
    half_band: float  # half the altitude band [m]
    mid_band: float  # middle of the altitude band [m]
    # Timeline (core.step): history slots, delay and pre-roll in steps, loss rule.
    H: int
    n: int
    P: int
    n_lost: float  # out-of-view steps that end an episode (inf: never)
    # Features.
    fixed_wing: bool
    evasive: bool
    controlled: bool  # the prey is an agent (core.prey)
    integrated: bool  # the prey is integrated step by step (evasive or controlled)
    wind_on: bool
    gated: bool
    # Camera footprint and reward (core.reward).
    tan: float  # tan(fov / 2)
    alt_min: float  # [m]
    alt_band: float  # alt_max - alt_min [m]
    weights: tuple[(float,) * len(TERMS)]  # the reward's weights, in core.reward.TERMS order
    # Camera (core.camera): kind, cone, range, gimbal limits; observation entries it adds.
    cam_body: bool
    cam_gimbal: bool
    cos_half: float  # cos(fov / 2)
    limited_range: bool
    range_sq: float  # max_range^2 [m^2]
    tilt_max: float  # [rad]
    gimbal_step: float  # largest slew per axis in one step [rad]
    cam_obs: int  # index of the camera's first observation entry
    # Buildings (core.buildings): the road grid's blocks, heights per episode.
    occlusion: bool
    bld_block: float  # block pitch [m]
    bld_setback: float  # building setback from the street centre lines [m]
    bld_rows: int  # rows of blocks (north)
    bld_cols: int  # columns of blocks (east)
    bld_h_lo: float  # height range [m]
    bld_h_hi: float
    # Start state (core.step.start_chaser).
    alt_start: float  # [m]
    init_offset: float  # [m]
    init_heading: float  # [rad]
    init_speed: float  # [m/s]
    # Evasive prey (core.scenarios.evasive_*_cols; zeros for other scenarios).
    ev_heading_random: bool
    ev_accel_max: float  # [m/s^2]
    ev_cruise_speed: float  # [m/s]
    ev_react_radius: float  # [m]
    ev_brake_radius: float  # [m]
    ev_v_max: float  # [m/s]
    # Controlled prey (core.prey; zeros for other scenarios; its start reads ev_cruise_speed).
    pc_accel_max: float  # [m/s^2]
    pc_v_max: float  # [m/s]
    pc_bound: float  # half-width of the square map [m]
    pc_road: bool  # on the road grid (core.prey.road_prey_cols)
    pc_block: float  # road spacing [m]
    pc_v_turn: float  # highest speed through a turn [m/s]
    pc_edge: float  # the outermost streets, the largest multiple of pc_block <= pc_bound [m]


_NUMPY_TYPES = {float: np.float64, int: np.int64, bool: np.bool_}



def from_config(cfg) -> Params:
    """The constants of ``cfg`` (a :class:`uav_chase_env.config.ChaseConfig`)."""
    w = cfg.reward_weights
    grid = grid_of(cfg)
    ev = cfg.scenario_options if cfg.scenario in ("evasive", "controlled") else {}
    pc = cfg.scenario_options if cfg.scenario == "controlled" else {}
    return Params(
        dt=cfg.dt,
        k_pos=1.0 / (cfg.tau_x * cfg.tau_v),
        inv_tau_v=1.0 / cfg.tau_v,
        inv_tau_x=1.0 / cfg.tau_x,
        inv_tau_psi=1.0 / cfg.tau_psi,
        a_max=cfg.accel_max,
        v_min=cfg.speed_min,
        v_max=cfg.speed_max,
        climb_max=cfg.climb_rate_max,
        z_lo=cfg.alt_min,
        z_hi=cfg.alt_max,
        max_offset=cfg.max_offset,
        half_band=0.5 * (cfg.alt_max - cfg.alt_min),
        mid_band=0.5 * (cfg.alt_max + cfg.alt_min),
        H=cfg.history_len,
        n=cfg.n_delay,
        P=cfg.n_preroll,
        n_lost=float(cfg.n_lost),
        fixed_wing=cfg.airframe == "fixed_wing",
        evasive=cfg.scenario == "evasive",
        controlled=cfg.scenario == "controlled",
        integrated=cfg.scenario in ("evasive", "controlled"),
        wind_on=cfg.wind_speed > 0 or cfg.gust_std > 0,
        gated=cfg.fov_gated,
        tan=cfg.tan_half_fov,
        alt_min=cfg.alt_min,
        alt_band=cfg.alt_max - cfg.alt_min,
        weights=tuple(float(w[name]) for name in TERMS),
        cam_body=cfg.camera == "body",
        cam_gimbal=cfg.camera == "gimbal",
        cos_half=math.cos(math.radians(cfg.fov_deg) / 2.0),
        limited_range=math.isfinite(cfg.max_range),
        range_sq=cfg.max_range * cfg.max_range if math.isfinite(cfg.max_range) else math.inf,
        tilt_max=math.radians(cfg.gimbal_tilt_max),
        gimbal_step=math.radians(cfg.gimbal_rate_max) * cfg.dt,
        cam_obs=N_OWN + SLOT * cfg.history_len,
        occlusion=grid.rows * grid.cols > 0,
        bld_block=grid.block,
        bld_setback=grid.setback,
        bld_rows=grid.rows,
        bld_cols=grid.cols,
        bld_h_lo=cfg.building_height_range[0],
        bld_h_hi=cfg.building_height_range[1],
        alt_start=cfg.alt_start,
        init_offset=cfg.init_offset,
        init_heading=math.radians(cfg.init_heading_range),
        init_speed=cfg.init_speed_range,
        ev_heading_random=bool(ev.get("heading_random", False)),
        ev_accel_max=float(ev.get("accel_max", 0.0)) if cfg.scenario == "evasive" else 0.0,
        ev_cruise_speed=float(ev.get("cruise_speed", 0.0)),
        ev_react_radius=float(ev.get("react_radius", 0.0)),
        ev_brake_radius=float(ev.get("brake_radius", 0.0)),
        ev_v_max=float(ev.get("v_max", 0.0)) if cfg.scenario == "evasive" else 0.0,
        pc_accel_max=float(pc.get("accel_max", 0.0)),
        pc_v_max=float(pc.get("v_max", 0.0)),
        pc_bound=float(pc.get("bound", 0.0)),
        pc_road=bool(pc.get("road", False)),
        pc_block=float(pc.get("block", 1.0)),
        pc_v_turn=float(pc.get("v_turn", 0.0)),
        pc_edge=math.floor(pc.get("bound", 0.0) / pc.get("block", 1.0)) * float(pc.get("block", 1.0)),
    )


def as_record(values: tuple) -> np.ndarray:
    """A NamedTuple of numbers (a :class:`Params`) as a one-element record array with the same
    field names (what compiled code reads)."""
    rec = np.zeros(1, dtype=record_dtype(type(values)))
    rec[0] = tuple(values)
    return rec


@functools.cache
def record_dtype(cls: type) -> np.dtype:
    """The record dtype of a NamedTuple class of ``float`` / ``int`` / ``bool`` fields (and
    tuples of one of them, as subarrays).

    One dtype object per class: Numba's dispatcher types an array of a dtype object it has seen
    in about 0.3 us, but one of an equal, new dtype object in about 3 us, at every call (a
    second env in a process would pay that on each step)."""
    return np.dtype([_field(name, t) for name, t in typing.get_type_hints(cls).items()])


def _field(name: str, hint) -> tuple:
    """A record field for a ``float`` / ``int`` / ``bool`` hint, or a subarray for a tuple of
    one of them (``tuple[float, float]``: two float64)."""
    if typing.get_origin(hint) is tuple:
        (kind,) = set(typing.get_args(hint))
        return name, _NUMPY_TYPES[kind], (len(typing.get_args(hint)),)
    return name, _NUMPY_TYPES[hint]
