"""``core.sensing.draw_rows`` for one sub-env, compiled: noise, dropout bursts and jitter.

Integer draws (dropout starts, burst lengths, jitter) are bit-identical to the NumPy reference.
The Gaussian noise is the same Box-Muller transform of the same uniforms,
``sqrt(-2 log(1 - u1)) cos(2 pi u2)``, computed to within a few units in the last place of the
reference (which calls NumPy's ``log1p`` and ``cos``): ``1 - u1`` is exact for the 53-bit
uniforms, so ``log(1 - u1)`` is ``log1p(-u1)`` up to the rounding of either. Both
transcendentals are evaluated here without library calls or branches, :func:`log_positive`
(within one unit in the last place of the C library's ``log``) and :func:`cos_2pi` (the
cosine in turns), so that LLVM vectorises the loop over a block's noise values: the noise is
most of a step's arithmetic.
"""

from __future__ import annotations

import decimal
import math

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from uav_chase_env.core.numba_kernels.rng import uniform_at
from uav_chase_env.core.numba_kernels.trig import sin_cos_small, split_constant
from uav_chase_env.core.sensing import SensingPlan


@intrinsic
def _f64_bits(typingctx, x):
    """The bits of a float64 as an int64 (a bitcast, free)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _bits_f64(typingctx, b):
    """The float64 whose bits are the int64 ``b``."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


# ln 2 with a 32-bit head (``e * head`` is exact for any exponent ``e`` of a double).
_LN2_HI, _LN2_LO = split_constant(decimal.Context(prec=60).ln(decimal.Decimal(2)))
_SQRT2 = math.sqrt(2.0)
_MANTISSA = np.int64((1 << 52) - 1)
_EXP_ONE = np.int64(1023 << 52)
# 2 / (2k + 1), k = 1..10: the series of log((1 + s) / (1 - s)) = 2 atanh(s) = 2s + s R(s^2)
# for |s| <= 3 - 2 sqrt(2) < 0.172, where the first omitted term is below 3e-17 relative.
_L1, _L2, _L3, _L4, _L5 = 2.0 / 3.0, 2.0 / 5.0, 2.0 / 7.0, 2.0 / 9.0, 2.0 / 11.0
_L6, _L7, _L8, _L9, _L10 = 2.0 / 13.0, 2.0 / 15.0, 2.0 / 17.0, 2.0 / 19.0, 2.0 / 21.0


@numba.njit(inline="always", cache=True)
def log_positive(x):
    """``log(x)`` for a normal positive float64 ``x``, without branches or library calls.

    The classical reduction (as in fdlibm's ``log``, here with Taylor rather than minimax
    coefficients): ``x = 2^e m`` with ``m`` in [sqrt(2)/2, sqrt(2)), ``f = m - 1`` (exact),
    ``s = f / (2 + f)`` so that ``log(m) = log((1 + s) / (1 - s)) = 2s + s R(s^2)``, and
    ``log(1 + f) = f - (f^2/2 - s (f^2/2 + R))``, which keeps the rounding of the large terms
    exact; then ``e ln 2`` is added in two parts. Within one unit in the last place of the C
    library's ``log`` (``tests/test_numba_sensing.py``). The caller compiles with
    ``error_model="numpy"``: Python's zero-division check on ``f / (2 + f)`` (never zero
    here) would keep the loop from vectorising.
    """
    b = _f64_bits(x)
    e = (b >> 52) - 1023
    m = _bits_f64((b & _MANTISSA) | _EXP_ONE)  # [1, 2)
    big = m > _SQRT2
    m = m * 0.5 if big else m
    e = e + 1 if big else e
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    r = z * (_L1 + z * (_L2 + z * (_L3 + z * (_L4 + z * (_L5 + z * (_L6 + z * (_L7 + z * (
        _L8 + z * (_L9 + z * _L10)))))))))
    hfsq = 0.5 * f * f
    k = np.float64(e)
    return k * _LN2_HI - ((hfsq - (s * (hfsq + r) + k * _LN2_LO)) - f)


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
    quadrant = np.int64(q) & 3
    # Both polynomials, then a select: the quadrant is random, so a branch would mispredict.
    sin_x, cos_x = sin_cos_small(x)
    val = sin_x if quadrant & 1 else cos_x
    return -val if ((quadrant + 1) >> 1) & 1 else val


def plan_arrays(plan: SensingPlan) -> tuple:
    """The plan as the arguments :func:`draw_rows_one` takes after ``out``/``i``."""
    cfg = plan.cfg
    return (plan.salts, plan.mul, plan.add, plan.scale, plan.c_start, plan.c_len, plan.c_jit,
            float(cfg.dropout_prob), plan.log_stay, int(cfg.n_jitter))


@numba.njit(cache=True, error_model="numpy")
def draw_rows_one(key, first_row, n_rows, carry, out, i, noise, salts, mul, add, scale, c_start,
                  c_len, c_jit, dropout_prob, log_stay, n_jitter):
    """Rows ``first_row .. first_row + n_rows - 1`` into ``out[i, :n_rows]``; the new carry.

    ``out`` is the ``(N, B, 6)`` block of ``ChaseState.sense`` (sub-env major here); ``carry``
    the running end of the dropout bursts (``-1`` at the start of an episode); ``noise`` a
    scratch of at least ``4 n_rows`` floats. Same values as ``draw_rows``.

    The noise is computed column by column into ``noise`` (a loop over rows with contiguous
    stores, which LLVM vectorises), then copied into the rows. ``error_model="numpy"``: the
    one division, by ``log_stay < 0``, cannot be by zero.
    """
    for c in range(4):
        s1, m1, a1 = salts[c], mul[c], add[c]
        s2, m2, a2 = salts[c + 4], mul[c + 4], add[c + 4]
        sc = scale[c]
        base = c * n_rows
        for j in range(n_rows):
            row = first_row + j
            u1 = uniform_at(key, s1, m1 * row + a1)
            u2 = uniform_at(key, s2, m2 * row + a2)
            noise[base + j] = sc * (math.sqrt(-2.0 * log_positive(1.0 - u1)) * cos_2pi(u2))
    run = carry
    for j in range(n_rows):
        row = first_row + j
        for c in range(4):
            out[i, j, c] = noise[c * n_rows + j]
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
