"""Delayed, noisy, possibly missing measurements of the prey, eq. (8) of the paper.

    x_meas(k) = x_p(k - n) + nu_1,    v_meas(k) = v_p(k - n) + nu_2,

with ``nu_1 ~ N(0, pos_noise_var I)``, ``nu_2 ~ N(0, vel_noise_var I)``. Beyond the paper,
behind configuration: an extra random delay (jitter) per measurement, dropout bursts (a burst
starts with probability ``dropout_prob`` per step and lasts a geometric number of steps with
mean ``dropout_burst_mean``; overlapping bursts merge), and FOV-gated detection (a measurement
exists only if the prey was inside the camera footprint at capture time).

The episode's sensing randomness is drawn at reset for all delivery steps at once (counter-based,
see ``rng``), so a step only indexes it. Row ``r`` of the per-episode arrays is the delivery at
step ``s = r - (H - 1)``, for ``s`` in ``[-(H-1), K]``: the first ``H`` rows are the pre-roll
that fills the observation's history at reset.
"""

from __future__ import annotations

import numpy as np

from uav_chase_env.core import rng
from uav_chase_env.core.rng import Stream


def draw_sensing(keys: np.ndarray, n_rows: int, cfg) -> dict[str, np.ndarray]:
    """Per-episode sensing draws for ``M = len(keys)`` episodes.

    Returns:
        ``noise`` ``(M, R, 4)`` (position then velocity noise), ``drop`` ``(M, R)`` bool,
        ``jit`` ``(M, R)`` int extra delay in steps.
    """
    m = keys.shape[0]
    noise = np.empty((m, n_rows, 4))
    noise[..., :2] = np.sqrt(cfg.pos_noise_var) * rng.normal(keys, Stream.POS_NOISE, (n_rows, 2))
    noise[..., 2:] = np.sqrt(cfg.vel_noise_var) * rng.normal(keys, Stream.VEL_NOISE, (n_rows, 2))
    if cfg.dropout_prob > 0.0:
        starts = rng.uniform(keys, Stream.DROPOUT_START, (n_rows,)) < cfg.dropout_prob
        q = cfg.burst_leave_prob
        if q >= 1.0:
            length = np.ones((m, n_rows), dtype=np.int64)
        else:
            u = rng.uniform(keys, Stream.DROPOUT_LEN, (n_rows,))
            length = 1 + np.floor(np.log1p(-u) / np.log1p(-q)).astype(np.int64)
        r = np.arange(n_rows)
        end = np.where(starts, r + length, -1)
        drop = np.maximum.accumulate(end, axis=1) > r
    else:
        drop = np.zeros((m, n_rows), dtype=bool)
    if cfg.n_jitter > 0:
        jit = np.floor(rng.uniform(keys, Stream.JITTER, (n_rows,)) * (cfg.n_jitter + 1)).astype(np.int64)
    else:
        jit = np.zeros((m, n_rows), dtype=np.int64)
    return {"noise": noise, "drop": drop, "jit": jit}
