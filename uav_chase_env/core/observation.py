"""Observation layout, bounds and construction (batch-first).

The observation is a flat float32 vector, translation invariant (prey measurements are relative
to the chaser's current planar position), bounded (every entry clipped to finite bounds):

=======  ==========================  ==========================================  =========
index    name                        meaning                                     unit
=======  ==========================  ==========================================  =========
0..2     chaser_vel                  chaser velocity (x, y, z)                   m/s
3        altitude                    chaser altitude z                           m
4..6     last_action                 previous action                             [-1, 1]
7        time_since_valid            age of the newest valid measurement         s
8+6i     meas_rel_x[i]               measured prey x minus chaser x, slot i      m
9+6i     meas_rel_y[i]               measured prey y minus chaser y, slot i      m
10+6i    meas_vx[i]                  measured prey velocity x, slot i            m/s
11+6i    meas_vy[i]                  measured prey velocity y, slot i            m/s
12+6i    meas_valid[i]               1 if slot i holds a measurement, else 0     {0, 1}
13+6i    meas_age[i]                 now minus the capture time of slot i        s
=======  ==========================  ==========================================  =========

After the slots (``E = 8 + 6 H``), the camera's state, for the cameras that have one
(``core.camera``; the default ``"nadir"`` camera adds nothing):

=======  ==========================  ==========================================  =========
index    name                        meaning                                     unit
=======  ==========================  ==========================================  =========
``camera="body"``
E..E+2   camera_dir_x/y/z            world-frame unit boresight                  [-1, 1]
``camera="gimbal"``
E        gimbal_pan                  pan: boresight azimuth from +x (CCW)        rad
E+1      gimbal_tilt                 tilt: boresight angle from nadir            rad
E+2      gimbal_pan_rate             pan rate over the last step                 rad/s
E+3      gimbal_tilt_rate            tilt rate over the last step                rad/s
=======  ==========================  ==========================================  =========

Slot ``i = 0 .. H-1`` is the measurement *delivered* ``i`` steps ago (newest first). A missing
measurement has ``meas_valid = 0`` and zeros in its four values (never NaN); its age is still
the age it would have had. Without jitter, ``meas_age[i] = delay + i dt``.
"""

from __future__ import annotations

import math

import numpy as np

from uav_chase_env.core.reward import TERMS

N_OWN = 8
SLOT = 6
OWN_NAMES = ("chaser_vx", "chaser_vy", "chaser_vz", "altitude", "last_ax", "last_ay", "last_az",
             "time_since_valid")
SLOT_NAMES = ("meas_rel_x", "meas_rel_y", "meas_vx", "meas_vy", "meas_valid", "meas_age")


#: The camera-state entries appended after the slots, per camera (``ChaseConfig.camera``).
CAMERA_NAMES = {
    "nadir": (),
    "body": ("camera_dir_x", "camera_dir_y", "camera_dir_z"),
    "gimbal": ("gimbal_pan", "gimbal_tilt", "gimbal_pan_rate", "gimbal_tilt_rate"),
}


def camera_names(camera: str) -> tuple[str, ...]:
    """The observation entries of ``camera``'s state (after the slots)."""
    return CAMERA_NAMES[camera]


def obs_size(history_len: int, camera: str = "nadir") -> int:
    """Length of the observation with ``history_len`` slots and ``camera``'s state."""
    return N_OWN + SLOT * history_len + len(camera_names(camera))


def obs_names(history_len: int, camera: str = "nadir") -> list[str]:
    """Names of the observation entries, in order."""
    return (list(OWN_NAMES) + [f"{n}[{i}]" for i in range(history_len) for n in SLOT_NAMES]
            + list(camera_names(camera)))


def obs_bounds(cfg) -> tuple[np.ndarray, np.ndarray]:
    """Finite float32 (low, high) of the observation space."""
    h = cfg.history_len
    vb, pb, ab = cfg.obs_vel_bound, cfg.obs_pos_bound, cfg.obs_age_cap
    low = np.empty(obs_size(h, cfg.camera), dtype=np.float32)
    high = np.empty_like(low)
    low[:3], high[:3] = -vb, vb
    low[3], high[3] = cfg.alt_min, cfg.alt_max
    low[4:7], high[4:7] = -1.0, 1.0
    low[7], high[7] = 0.0, ab
    slot_lo = np.array([-pb, -pb, -vb, -vb, 0.0, 0.0], dtype=np.float32)
    slot_hi = np.array([pb, pb, vb, vb, 1.0, ab], dtype=np.float32)
    end = N_OWN + SLOT * h
    low[N_OWN:end] = np.tile(slot_lo, h)
    high[N_OWN:end] = np.tile(slot_hi, h)
    if cfg.camera == "body":
        low[end:], high[end:] = -1.0, 1.0
    elif cfg.camera == "gimbal":
        rate = math.radians(cfg.gimbal_rate_max)
        low[end:] = (-math.pi, 0.0, -rate, -rate)
        high[end:] = (math.pi, math.radians(cfg.gimbal_tilt_max), rate, rate)
    return low, high


def slot_view(obs: np.ndarray, history_len: int) -> np.ndarray:
    """``(..., H, 6)`` view of the measurement slots of observations ``(..., D)``."""
    return obs[..., N_OWN:N_OWN + SLOT * history_len].reshape(*obs.shape[:-1], history_len, SLOT)


# --------------------------------------------------------------------------- layout
#: Entries of the own block, by name: offsets into the observation.
VEL, ALT, LAST_ACTION, TIME_SINCE_VALID = 0, 3, 4, 7
#: Entries of a measurement slot, by name: offsets into a slot (and into the ring's slots,
#: which hold the measured x, y, vx, vy, the validity flag and the age at delivery).
REL_X, REL_Y, MEAS_VX, MEAS_VY, MEAS_VALID, MEAS_AGE = range(SLOT)


def own_cols(xp, p, vx, vy, vz, z, a0, a1, a2, t, last_valid_c, lo, hi) -> tuple:
    """The own block (entries ``0 .. N_OWN - 1``) in column form, clipped to ``lo``/``hi``
    (the observation bounds, float64): chaser velocity, altitude, previous action and the age
    of the newest valid measurement (``last_valid_c`` is its capture sample)."""
    age = (p.P + t - last_valid_c) * p.dt
    return (xp.clip(vx, lo[VEL], hi[VEL]), xp.clip(vy, lo[VEL + 1], hi[VEL + 1]),
            xp.clip(vz, lo[VEL + 2], hi[VEL + 2]), xp.clip(z, lo[ALT], hi[ALT]),
            xp.clip(a0, lo[LAST_ACTION], hi[LAST_ACTION]),
            xp.clip(a1, lo[LAST_ACTION + 1], hi[LAST_ACTION + 1]),
            xp.clip(a2, lo[LAST_ACTION + 2], hi[LAST_ACTION + 2]),
            xp.clip(age, lo[TIME_SINCE_VALID], hi[TIME_SINCE_VALID]))


def slot_cols(xp, p, mx, my, mvx, mvy, valid, age, cx, cy, i, lo, hi) -> tuple:
    """Slot ``i`` (delivered ``i`` steps ago) in column form, clipped: the measured position
    relative to the chaser ``(cx, cy)`` and velocity, both zero where ``valid`` is 0, the flag
    itself, and the age now. Every slot has the bounds of slot 0 (:func:`obs_bounds`)."""
    e = N_OWN
    return (xp.clip((mx - cx) * valid, lo[e + REL_X], hi[e + REL_X]),
            xp.clip((my - cy) * valid, lo[e + REL_Y], hi[e + REL_Y]),
            xp.clip(mvx * valid, lo[e + MEAS_VX], hi[e + MEAS_VX]),
            xp.clip(mvy * valid, lo[e + MEAS_VY], hi[e + MEAS_VY]),
            valid,
            xp.clip(age + i * p.dt, lo[e + MEAS_AGE], hi[e + MEAS_AGE]))


def camera_cols(xp, p, bore, gim, lo, hi) -> tuple:
    """The camera's entries (from ``p.cam_obs`` on) in column form, clipped: the gimbal's
    ``(pan, tilt, pan rate, tilt rate)``, or the body camera's boresight and a 0.0 (not an
    entry: the body camera has three)."""
    e = p.cam_obs
    if p.cam_gimbal:
        return (xp.clip(gim[0], lo[e], hi[e]), xp.clip(gim[1], lo[e + 1], hi[e + 1]),
                xp.clip(gim[2], lo[e + 2], hi[e + 2]), xp.clip(gim[3], lo[e + 3], hi[e + 3]))
    return (xp.clip(bore[0], lo[e], hi[e]), xp.clip(bore[1], lo[e + 1], hi[e + 1]),
            xp.clip(bore[2], lo[e + 2], hi[e + 2]), 0.0)


# --------------------------------------------------------------------------- info
#: The float info entries, ``(key, width)``: width 0 is a scalar; ``reward_terms`` is a dict
#: of the terms in ``reward.TERMS`` order, ``reward`` is not a key of the info dict.
INFO_FLOAT = (("chaser_pos", 3), ("chaser_vel", 3), ("prey_pos", 2), ("prey_vel", 2), ("waypoint", 3),
              ("fov_radius", 0), ("distance", 0), ("time", 0), ("reward_terms", len(TERMS)), ("reward", 0),
              ("camera_dir", 3))
#: The bool info entries (``terminated`` and ``truncated`` are returned, not info keys).
INFO_BOOL = ("in_fov", "measurement_valid", "line_of_sight_clear", "visible", "terminated", "truncated")
#: The bool entries that are info keys.
INFO_BOOL_KEYS = INFO_BOOL[:-2]


def column_layout(entries) -> tuple[dict[str, int], int]:
    """The first column of each ``(name, width)`` entry of a packed row (width 0: a scalar, one
    column) and the row's length."""
    out, k = {}, 0
    for name, width in entries:
        out[name] = k
        k += max(width, 1)
    return out, k


#: Column of each float entry in an info block ``(N, N_INFO_FLOAT)``.
F, N_INFO_FLOAT = column_layout(INFO_FLOAT)
#: Column of each bool entry in an info block ``(N, N_INFO_BOOL)``.
B = {name: q for q, name in enumerate(INFO_BOOL)}
N_INFO_BOOL = len(INFO_BOOL)


def _column_index(k: int, width: int) -> tuple:
    return (slice(None), k) if width == 0 else (slice(None), slice(k, k + width))


#: ``(key, index)`` of the float entries of a block that are info keys (not the reward terms).
_FLOAT_VIEWS = tuple((name, _column_index(F[name], width)) for name, width in INFO_FLOAT
                     if name not in ("reward", "reward_terms"))
#: ``(key, column)`` of the bool entries that are info keys.
_BOOL_AT = tuple((name, B[name]) for name in INFO_BOOL_KEYS)


def info_dict(fout, bout, terms: tuple[str, ...]) -> dict:
    """The info dict of a step's (or reset's) blocks, as views of their columns."""
    info = {name: fout[ix] for name, ix in _FLOAT_VIEWS}
    k = F["reward_terms"]
    info["reward_terms"] = {term: fout[:, k + q] for q, term in enumerate(terms)}
    for name, q in _BOOL_AT:
        info[name] = bout[:, q]
    return info


#: ``(key, column, width)`` of the float entries that are info keys.
_INFO_SINGLE = tuple((name, F[name], width) for name, width in INFO_FLOAT if name != "reward")


def info_single(f: list, b: list, terms: tuple[str, ...], row: np.ndarray | None = None) -> dict:
    """The single env's info dict of one row of the blocks (``f``, ``b`` as lists): Python
    scalars, and small arrays for the vectors (views of ``row``, the float row as an array,
    made from ``f`` if not given: one array, not one per vector)."""
    if row is None:
        row = np.array(f)
    info: dict = {}
    for name, k, width in _INFO_SINGLE:
        if width == 0:
            info[name] = f[k]
        elif name == "reward_terms":
            info[name] = dict(zip(terms, f[k:k + width], strict=True))
        else:
            info[name] = row[k:k + width]
    for name, q in _BOOL_AT:
        info[name] = b[q]
    return info


def info_at(info: dict, i: int) -> dict:
    """Sub-env ``i``'s entries of a vector env's batched ``info``, as its single env gives them:
    Python scalars, copies of the vectors, nested dicts (``reward_terms``) alike; Gymnasium's
    ``_key`` masks and the ending step's ``final_info`` / ``final_obs`` are left out."""
    out: dict = {}
    for key, value in info.items():
        if key.startswith("_") or key in ("final_info", "final_obs"):
            continue
        if isinstance(value, dict):
            out[key] = info_at(value, i)
        else:
            v = np.asarray(value)[i]
            out[key] = v.item() if v.ndim == 0 else v.copy()
    return out
