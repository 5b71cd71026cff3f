"""``core.sensing.draw_rows`` for one sub-env, compiled: noise, dropout bursts and jitter.

Integer draws (dropout starts, burst lengths, jitter) are bit-identical to the NumPy reference.
The Gaussian noise is the same Box-Muller transform of the same uniforms,
``sqrt(-2 log(1 - u1)) cos(2 pi u2)``, computed to within a few units in the last place of the
reference (which calls NumPy's ``log1p`` and ``cos``): ``1 - u1`` is exact for the 53-bit
uniforms, so ``log(1 - u1)`` is ``log1p(-u1)`` up to the rounding of either, and
:func:`cos_2pi` evaluates the cosine in turns, about twice as fast as the C library's ``cos``
(the noise is most of a step's arithmetic).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from uav_chase_env.core.numba_kernels.rng import uniform_at
from uav_chase_env.core.sensing import SensingPlan

# Taylor coefficients of sin and cos; on |x| <= pi/4 the first omitted terms are below 1e-17.
_S1, _S2, _S3, _S4 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0
_S5, _S6, _S7, _S8 = -1.0 / 39916800.0, 1.0 / 6227020800.0, -1.0 / 1307674368000.0, 1.0 / 355687428096000.0
_C1, _C2, _C3, _C4 = -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0
_C5, _C6, _C7, _C8 = -1.0 / 3628800.0, 1.0 / 479001600.0, -1.0 / 87178291200.0, 1.0 / 20922789888000.0
_TWO_PI = 2.0 * math.pi


@numba.njit(inline="always", cache=True)
def cos_2pi(u):
    """``cos(2 pi u)`` for ``u`` in [0, 1), within a few 1e-16 of ``math.cos(2 * pi * u)``.

    The quarter turn ``q`` nearest ``u`` is taken off exactly (``u - q / 4`` is exact by
    Sterbenz's lemma), leaving an angle of at most pi/4 whose sine or cosine is a short Taylor
    polynomial: cos(theta + q pi/2) is cos, -sin, -cos, sin of theta for q = 0, 1, 2, 3.
    """
    q = math.floor(4.0 * u + 0.5)
    x = (u - 0.25 * q) * _TWO_PI
    x2 = x * x
    quadrant = np.int64(q) & 3
    # Both polynomials, then a select: the quadrant is random, so a branch would mispredict.
    sin_x = x + x * x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * (_S4 + x2 * (_S5 + x2 * (
        _S6 + x2 * (_S7 + x2 * _S8)))))))
    cos_x = 1.0 + x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * (_C4 + x2 * (_C5 + x2 * (
        _C6 + x2 * (_C7 + x2 * _C8)))))))
    val = sin_x if quadrant & 1 else cos_x
    return -val if ((quadrant + 1) >> 1) & 1 else val


def plan_arrays(plan: SensingPlan) -> tuple:
    """The plan as the arguments :func:`draw_rows_one` takes after ``out``/``i``."""
    cfg = plan.cfg
    return (plan.salts, plan.mul, plan.add, plan.scale, plan.c_start, plan.c_len, plan.c_jit,
            float(cfg.dropout_prob), plan.log_stay, int(cfg.n_jitter))


@numba.njit(cache=True)
def draw_rows_one(key, first_row, n_rows, carry, out, i, salts, mul, add, scale, c_start, c_len,
                  c_jit, dropout_prob, log_stay, n_jitter):
    """Rows ``first_row .. first_row + n_rows - 1`` into ``out[i, :n_rows]``; the new carry.

    ``out`` is the ``(N, B, 6)`` block of ``ChaseState.sense`` (sub-env major here); ``carry``
    the running end of the dropout bursts (``-1`` at the start of an episode). Same values as
    ``draw_rows``.
    """
    run = carry
    for j in range(n_rows):
        row = first_row + j
        for c in range(4):
            u1 = uniform_at(key, salts[c], mul[c] * row + add[c])
            u2 = uniform_at(key, salts[c + 4], mul[c + 4] * row + add[c + 4])
            out[i, j, c] = scale[c] * (math.sqrt(-2.0 * math.log(1.0 - u1)) * cos_2pi(u2))
        if c_start >= 0:
            if uniform_at(key, salts[c_start], mul[c_start] * row + add[c_start]) < dropout_prob:
                length = 1
                if c_len >= 0:
                    u = uniform_at(key, salts[c_len], mul[c_len] * row + add[c_len])
                    length = 1 + np.int64(math.floor(math.log1p(-u) / log_stay))
                run = max(run, row + length)
            out[i, j, 4] = 1.0 if run > row else 0.0
        else:
            out[i, j, 4] = 0.0
        if c_jit >= 0:
            u = uniform_at(key, salts[c_jit], mul[c_jit] * row + add[c_jit])
            out[i, j, 5] = math.floor(u * (n_jitter + 1))
        else:
            out[i, j, 5] = 0.0
    return run
