"""``core.sensing``'s rows for one sub-env at a time: its column functions, compiled.

Not a re-implementation: the column functions of ``core.sensing`` (noise, burst ends, jitter,
the burst carry) compiled as they are written (see :mod:`.columns`), with :mod:`.ops` as their
namespace, and a driver that fills one sub-env's block row by row. Dropout flags, the carry
and the jitter are identical to the NumPy backend's; the noise agrees within 1e-12 relative
(``ops.log_one_minus`` and ``ops.cos_turns`` are polynomials within a few units in the last
place of the C library: ``tests/test_numba_sensing.py``).
"""

from __future__ import annotations

import numba
import numpy as np

from uav_chase_env.core import sensing as _sensing
from uav_chase_env.core.numba_kernels import ops
from uav_chase_env.core.numba_kernels.columns import jit_columns
from uav_chase_env.core.numba_kernels.rng import uniform_at

# Inlined into the driver's loops (the noise loop must vectorise through them). The driver
# compiles with error_model="numpy": Python's zero-division checks (on log_stay < 0 and inside
# the logarithm's reduction, never zero) would keep the loops from vectorising.
_INLINE = {"inline": "always"}
noise_cols = jit_columns(_sensing.noise_cols, _INLINE, uniform_at=uniform_at,
                        normal_cols=jit_columns(_sensing.normal_cols, _INLINE))
burst_end_cols = jit_columns(_sensing.burst_end_cols, _INLINE, uniform_at=uniform_at)
jitter_cols = jit_columns(_sensing.jitter_cols, _INLINE, uniform_at=uniform_at)
carry_bursts = jit_columns(_sensing.carry_bursts, _INLINE)
dropped_cols = jit_columns(_sensing.dropped_cols, _INLINE)


def plan_arrays(plan: _sensing.SensingPlan) -> tuple:
    """The plan as the one argument :func:`draw_rows_one` takes (``SensingPlan.columns``)."""
    return plan.columns()


@numba.njit(cache=True, error_model="numpy")
def draw_rows_one(key, first_row, n_rows, carry, out, i, scratch, plan):
    """Rows ``first_row .. first_row + n_rows - 1`` of episode ``key`` into ``out[i, :n_rows]``;
    returns the new carry (``core.sensing.draw_rows`` for one sub-env).

    ``out`` is the ``(N, B, 6)`` block of ``ChaseState.sense`` (sub-env major here) with
    ``n_rows <= B``; ``carry`` the running end of the dropout bursts (``-1`` at the start of an
    episode); ``scratch`` at least ``4 n_rows`` floats. Every index is ``j < n_rows`` into a row
    of ``out`` or ``c n_rows + j < 4 n_rows`` into ``scratch``.

    The noise is computed column by column into ``scratch`` (a loop over rows with contiguous
    stores, which LLVM vectorises), then copied into the rows.
    """
    (salt_r, salt_t, axis, scale, salt_start, salt_len, salt_jit, dropout, geometric, jitter,
     dropout_prob, log_stay, n_jitter) = plan
    for c in range(4):
        a, s1, s2, sc = axis[c], salt_r[c], salt_t[c], scale[c]
        base = c * n_rows
        for j in range(n_rows):
            scratch[base + j] = noise_cols(ops, key, first_row + j, a, s1, s2, sc)
    for j in range(n_rows):
        for c in range(4):
            out[i, j, c] = scratch[c * n_rows + j]
        out[i, j, 5] = jitter_cols(ops, key, first_row + j, salt_jit, n_jitter) if jitter else 0.0
    run = carry
    if dropout:
        for j in range(n_rows):
            scratch[j] = burst_end_cols(ops, key, first_row + j, salt_start, salt_len, dropout_prob,
                                        geometric, log_stay)
        run = np.int64(carry_bursts(ops, scratch, n_rows, carry))
        for j in range(n_rows):
            out[i, j, 4] = dropped_cols(ops, scratch[j], first_row + j)
    else:
        for j in range(n_rows):
            out[i, j, 4] = 0.0
    return run


@numba.njit(cache=True)
def draw_blocks(keys, first_row, carry, out, plan):
    """:func:`draw_rows_one` for every sub-env: blocks of ``out.shape[1]`` rows from
    ``first_row[i]`` with carries ``carry[i]`` into ``out`` ``(len(keys), B, 6)``; returns the
    new carries. What the tests and the benchmarks call."""
    n_rows = out.shape[1]
    scratch = np.empty(4 * n_rows)
    new = np.empty_like(carry)
    for i in range(min(keys.shape[0], out.shape[0])):
        new[i] = draw_rows_one(keys[i], first_row[i], n_rows, carry[i], out, i, scratch, plan)
    return new
