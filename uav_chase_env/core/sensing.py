"""Delayed, noisy, possibly missing measurements of the prey, eq. (8) of the paper.

    x_meas(k) = x_p(k - n) + nu_1,    v_meas(k) = v_p(k - n) + nu_2,

with ``nu_1 ~ N(0, pos_noise_var I)``, ``nu_2 ~ N(0, vel_noise_var I)``. Beyond the paper,
behind configuration: an extra random delay (jitter) per measurement, dropout bursts (a burst
starts with probability ``dropout_prob`` per step and lasts a geometric number of steps with
mean ``dropout_burst_mean``; overlapping bursts merge), and FOV-gated detection (a measurement
exists only if the prey was inside the camera footprint at capture time).

Row ``r`` of an episode's sensing randomness is the delivery at step ``s = r - (H - 1)``, for
``s`` in ``[-(H-1), K]``: the first ``H`` rows are the pre-roll that fills the observation's
history at reset. Every row is a counter-based function of (episode key, stream, row) (see
``rng``), so rows can be drawn in blocks as the episode reaches them (:func:`draw_rows`) with
exactly the values a whole-episode draw (:func:`draw_sensing`) gives: an episode that ends
early never pays for the rows it did not reach. The only state carried between blocks is the
running end of the dropout bursts.
"""

from __future__ import annotations

import math

import numpy as np

from uav_chase_env.core import rng
from uav_chase_env.core.rng import Stream

#: Columns of a drawn block: measurement noise (x, y, vx, vy), dropout flag, jitter steps.
NOISE, DROP, JIT = slice(0, 4), 4, 5
BLOCK_COLS = 6


class SensingPlan:
    """Which uniform streams one row of sensing draws needs, and where in each stream."""

    def __init__(self, cfg) -> None:
        self.cfg = cfg
        self.dropout = cfg.dropout_prob > 0.0
        self.geometric = self.dropout and cfg.burst_leave_prob < 1.0
        self.jitter = cfg.n_jitter > 0
        # Box-Muller pairs (u1, u2) per noise value: position noise from stream POS_NOISE,
        # velocity noise from VEL_NOISE, each (row, axis) at flat position 2 row + axis.
        streams = [Stream.POS_NOISE, Stream.POS_NOISE, Stream.VEL_NOISE, Stream.VEL_NOISE]
        streams = streams + [s + 10_000 for s in streams]
        mul, add = [2] * 8, [0, 1, 0, 1] * 2
        self.c_start = self.c_len = self.c_jit = -1
        if self.dropout:
            self.c_start = len(streams)
            streams.append(Stream.DROPOUT_START)
            mul.append(1)
            add.append(0)
            if self.geometric:
                self.c_len = len(streams)
                streams.append(Stream.DROPOUT_LEN)
                mul.append(1)
                add.append(0)
        if self.jitter:
            self.c_jit = len(streams)
            streams.append(Stream.JITTER)
            mul.append(1)
            add.append(0)
        self.salts = np.array([rng.stream_salt(s) for s in streams], dtype=np.uint64)
        self.mul = np.array(mul, dtype=np.int64)
        self.add = np.array(add, dtype=np.int64)
        self.scale = np.array([math.sqrt(cfg.pos_noise_var)] * 2 + [math.sqrt(cfg.vel_noise_var)] * 2)
        self.log_stay = float(np.log1p(-cfg.burst_leave_prob)) if self.geometric else 0.0


def draw_rows(
    plan: SensingPlan, keys: np.ndarray, first_row: np.ndarray, n_rows: int, carry: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Sensing draws of rows ``first_row .. first_row + n_rows - 1`` of ``M`` episodes.

    Args:
        plan: the config's :class:`SensingPlan`.
        keys: ``(M,)`` episode keys.
        first_row: ``(M,)`` first row of each block.
        n_rows: block length.
        carry: ``(M,)`` running end of the dropout bursts that started before ``first_row``
            (``-1`` at the start of an episode).

    Returns:
        The block ``(6, M, n_rows)`` float64, column-major (noise x, y, vx, vy; dropout flag
        0/1; jitter in steps: long contiguous rows for NumPy), and the new carry ``(M,)``.
    """
    cfg = plan.cfg
    rows = first_row[:, None] + np.arange(n_rows)
    index = plan.mul[:, None, None] * rows + plan.add[:, None, None]  # (C, M, B)
    u = rng.uniform_at(keys[None, :, None], plan.salts[:, None, None], index)
    out = np.empty((BLOCK_COLS,) + rows.shape)
    np.multiply(plan.scale[:, None, None],
                np.sqrt(-2.0 * np.log1p(-u[0:4])) * np.cos(2.0 * np.pi * u[4:8]), out=out[NOISE])
    if plan.dropout:
        starts = u[plan.c_start] < cfg.dropout_prob
        if plan.geometric:
            length = 1 + np.floor(np.log1p(-u[plan.c_len]) / plan.log_stay).astype(np.int64)
        else:
            length = 1
        end = np.where(starts, rows + length, -1)
        run = np.maximum.accumulate(np.concatenate([carry[:, None], end], 1), axis=1)[:, 1:]
        out[DROP] = run > rows
        carry = run[:, -1]
    else:
        out[DROP] = 0.0
    if plan.jitter:
        out[JIT] = np.floor(u[plan.c_jit] * (cfg.n_jitter + 1))
    else:
        out[JIT] = 0.0
    return out, carry


def draw_sensing(keys: np.ndarray, n_rows: int, cfg) -> dict[str, np.ndarray]:
    """Whole-episode sensing draws for ``M = len(keys)`` episodes (rows ``0 .. n_rows-1``).

    Returns:
        ``noise`` ``(M, R, 4)`` (position then velocity noise), ``drop`` ``(M, R)`` bool,
        ``jit`` ``(M, R)`` int extra delay in steps.
    """
    m = keys.shape[0]
    block, _ = draw_rows(SensingPlan(cfg), keys, np.zeros(m, dtype=np.int64), n_rows,
                         np.full(m, -1, dtype=np.int64))
    return {
        "noise": np.moveaxis(block[NOISE], 0, -1),
        "drop": block[DROP] > 0,
        "jit": block[JIT].astype(np.int64),
    }
