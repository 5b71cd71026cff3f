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

Slot ``i = 0 .. H-1`` is the measurement *delivered* ``i`` steps ago (newest first). A missing
measurement has ``meas_valid = 0`` and zeros in its four values (never NaN); its age is still
the age it would have had. Without jitter, ``meas_age[i] = delay + i dt``.
"""

from __future__ import annotations

import numpy as np

N_OWN = 8
SLOT = 6
OWN_NAMES = ("chaser_vx", "chaser_vy", "chaser_vz", "altitude", "last_ax", "last_ay", "last_az",
             "time_since_valid")
SLOT_NAMES = ("meas_rel_x", "meas_rel_y", "meas_vx", "meas_vy", "meas_valid", "meas_age")


def obs_size(history_len: int) -> int:
    return N_OWN + SLOT * history_len


def obs_names(history_len: int) -> list[str]:
    """Names of the observation entries, in order."""
    return list(OWN_NAMES) + [f"{n}[{i}]" for i in range(history_len) for n in SLOT_NAMES]


def obs_bounds(cfg) -> tuple[np.ndarray, np.ndarray]:
    """Finite float32 (low, high) of the observation space."""
    h = cfg.history_len
    vb, pb, ab = cfg.obs_vel_bound, cfg.obs_pos_bound, cfg.obs_age_cap
    low = np.empty(obs_size(h), dtype=np.float32)
    high = np.empty_like(low)
    low[:3], high[:3] = -vb, vb
    low[3], high[3] = cfg.alt_min, cfg.alt_max
    low[4:7], high[4:7] = -1.0, 1.0
    low[7], high[7] = 0.0, ab
    slot_lo = np.array([-pb, -pb, -vb, -vb, 0.0, 0.0], dtype=np.float32)
    slot_hi = np.array([pb, pb, vb, vb, 1.0, ab], dtype=np.float32)
    low[N_OWN:] = np.tile(slot_lo, h)
    high[N_OWN:] = np.tile(slot_hi, h)
    return low, high


def slot_view(obs: np.ndarray, history_len: int) -> np.ndarray:
    """``(..., H, 6)`` view of the measurement slots of observations ``(..., D)``."""
    return obs[..., N_OWN:].reshape(*obs.shape[:-1], history_len, SLOT)
