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

One source for both backends. A row's values are the column functions below, elementwise in
(episode key, row): :func:`noise_cols`, :func:`burst_end_cols`, :func:`jitter_cols`; the burst
carry, a scan, is :func:`carry_bursts`, a loop over rows, and :func:`dropped_cols` reads the
flags off it. NumPy evaluates them over whole blocks (:func:`draw_rows`: every sub-env and row
at once, the loop over rows with ``(M,)`` columns); the compiled backend compiles the same
functions for scalars and drives them sub-env by sub-env (``numba_kernels.sensing``).

Agreement between the backends: the dropout flags, the carry and the jitter are identical
(integer draws from bit-identical uniforms; a burst length could only differ where
``log1p(-u) / log_stay`` lies within a rounding of an integer, as NumPy's SIMD ``log1p`` may
round differently from the C library's); the noise agrees within 1e-12 relative (of the value,
or of the noise's standard deviation for smaller values), as the compiled namespace evaluates
``log(1 - u)`` and ``cos(2 pi u)`` by branch-free polynomials within a few units in the last
place (``tests/test_numba_sensing.py``). Each backend is bit-for-bit reproducible with itself.
"""

from __future__ import annotations

import math

import numpy as np

from uav_chase_env.core import rng
from uav_chase_env.core.ops import NUMPY
from uav_chase_env.core.rng import Stream, uniform_at

#: Columns of a drawn block: measurement noise (x, y, vx, vy), dropout flag, jitter steps.
NOISE, DROP, JIT = slice(0, 4), 4, 5
BLOCK_COLS = 6
#: Box-Muller's angle uniforms come from the noise stream's id plus this (its own stream).
ANGLE_STREAM_OFFSET = 10_000


class SensingPlan:
    """The streams one row of sensing draws needs, and the config's sensing constants.

    Noise column ``c`` (x, y, vx, vy) is ``scale[c]`` times the Box-Muller normal of the pair
    at flat position ``2 row + axis[c]`` of the streams with salts ``salt_r[c]`` (radius) and
    ``salt_t[c]`` (angle): position noise from stream POS_NOISE, velocity noise from VEL_NOISE.
    """

    def __init__(self, cfg) -> None:
        self.cfg = cfg
        self.dropout = cfg.dropout_prob > 0.0
        self.geometric = self.dropout and cfg.burst_leave_prob < 1.0
        self.jitter = cfg.n_jitter > 0
        streams = [Stream.POS_NOISE, Stream.POS_NOISE, Stream.VEL_NOISE, Stream.VEL_NOISE]
        self.salt_r = np.array([rng.stream_salt(s) for s in streams], dtype=np.uint64)
        self.salt_t = np.array([rng.stream_salt(s + ANGLE_STREAM_OFFSET) for s in streams], dtype=np.uint64)
        self.axis = np.array([0, 1, 0, 1], dtype=np.int64)
        self.scale = np.array([math.sqrt(cfg.pos_noise_var)] * 2 + [math.sqrt(cfg.vel_noise_var)] * 2)
        self.salt_start = rng.stream_salt(Stream.DROPOUT_START)
        self.salt_len = rng.stream_salt(Stream.DROPOUT_LEN)
        self.salt_jit = rng.stream_salt(Stream.JITTER)
        self.dropout_prob = float(cfg.dropout_prob)
        # log of the per-step probability that a burst goes on (< 0 when geometric).
        self.log_stay = float(np.log1p(-cfg.burst_leave_prob)) if self.geometric else 0.0
        self.n_jitter = int(cfg.n_jitter)

    def columns(self) -> tuple:
        """The plan as one tuple of arrays and scalars (what compiled code takes)."""
        return (self.salt_r, self.salt_t, self.axis, self.scale, self.salt_start, self.salt_len,
                self.salt_jit, self.dropout, self.geometric, self.jitter, self.dropout_prob,
                self.log_stay, self.n_jitter)


# ----------------------------------------------------------------- column functions
def normal_cols(xp, u1, u2):
    """A standard normal from the uniform pair ``(u1, u2)`` in [0, 1): the cosine half of the
    Box-Muller transform, ``sqrt(-2 log(1 - u1)) cos(2 pi u2)``."""
    return xp.sqrt(-2.0 * xp.log_one_minus(u1)) * xp.cos_turns(u2)


def noise_cols(xp, key, row, axis, salt_r, salt_t, scale):
    """Measurement noise of ``row`` on ``axis``: ``scale`` times a standard normal
    (:func:`normal_cols`) of the uniform pair at ``2 row + axis``.
    """
    index = 2 * row + axis
    u1 = uniform_at(key, salt_r, index)
    u2 = uniform_at(key, salt_t, index)
    return scale * normal_cols(xp, u1, u2)


#: Longest dropout burst drawn [steps]: longer than any episode, and far from int64's limit.
LONGEST_BURST = 2.0**53


def burst_end_cols(xp, key, row, salt_start, salt_len, dropout_prob, geometric, log_stay):
    """End (first row after) of the dropout burst that starts at ``row``, or -1 if none does.

    A burst starts with probability ``dropout_prob``; its length is 1, or with ``geometric``
    ``1 + floor(log(1 - u) / log_stay)`` steps (geometric with stay probability
    ``exp(log_stay) < 1``: ``log_stay < 0``, never a division by zero).
    """
    start = uniform_at(key, salt_start, row) < dropout_prob
    if geometric:  # (capped: a stay probability within 1e-19 of 1 would overflow int64)
        length = 1 + xp.floor_int(xp.minimum(xp.log1p(-uniform_at(key, salt_len, row)) / log_stay,
                                             LONGEST_BURST))
    else:
        length = 1
    return xp.where(start, row + length, -1)


def jitter_cols(xp, key, row, salt_jit, n_jitter):
    """Extra delay of ``row``'s measurement in steps, uniform on ``0 .. n_jitter`` (``u < 1``, so
    ``floor(u (n_jitter + 1)) <= n_jitter``)."""
    return xp.floor_int(uniform_at(key, salt_jit, row) * (n_jitter + 1))


def carry_bursts(xp, ends, n_rows, run):
    """The running end of the dropout bursts through a block of rows, in place of ``ends``.

    Overlapping bursts merge: row ``r`` is dropped while the running end of the bursts started
    at or before it is after it (:func:`dropped_cols`). ``ends[j]`` is :func:`burst_end_cols` of
    the block's row ``j``, replaced by the running end through that row; ``run`` is the running
    end before the block (-1 at the start of an episode). Returns the running end after it.
    """
    for j in range(n_rows):
        run = xp.maximum(run, ends[j])
        ends[j] = run
    return run


def dropped_cols(xp, run_end, row):
    """Dropout flag (0.0 / 1.0) of ``row`` from the running end of the bursts through it."""
    return xp.to_float(run_end > row)


# ----------------------------------------------------------------- NumPy driver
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
    xp = NUMPY
    key = keys[:, None]
    rows = first_row[:, None] + np.arange(n_rows)  # (M, B)
    out = np.empty((BLOCK_COLS,) + rows.shape)
    # The four noise columns at once: (4, 1, 1) stream constants against (M, B) rows.
    out[NOISE] = noise_cols(xp, key, rows, plan.axis[:, None, None], plan.salt_r[:, None, None],
                            plan.salt_t[:, None, None], plan.scale[:, None, None])
    if plan.dropout:
        ends = burst_end_cols(xp, key, rows, plan.salt_start, plan.salt_len, plan.dropout_prob,
                              plan.geometric, plan.log_stay)
        # Row by row along the block: the (M,) columns of the transposed view.
        carry = carry_bursts(xp, ends.T, n_rows, carry)
        out[DROP] = dropped_cols(xp, ends, rows)
    else:
        out[DROP] = 0.0
    out[JIT] = jitter_cols(xp, key, rows, plan.salt_jit, plan.n_jitter) if plan.jitter else 0.0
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
