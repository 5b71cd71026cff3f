"""A branch-free ``log`` for the compiled namespace (:mod:`.ops`): the sensing noise's hot loop.

``math.log`` is a call into the C library; a loop that calls it does not vectorise. The noise's
Box-Muller transform needs ``log(1 - u)`` for every normal, the bulk of a step's arithmetic, so
:func:`log_positive` evaluates it with integer bit operations and a polynomial instead: no
branches, no calls, and LLVM vectorises the loop around it.
"""

from __future__ import annotations

import decimal
import math

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from uav_chase_env.core.numba_kernels import cache
from uav_chase_env.core.numba_kernels.trig import split_constant

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache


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
