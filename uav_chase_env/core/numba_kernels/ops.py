"""The ``xp`` namespace of the column functions (``core.ops``) for compiled scalar code.

Numba types a module passed as an argument, so ``hover_cols(ops, p, ...)`` compiles with these
functions in place of NumPy's; each one is inlined. Same semantics as ``core.ops.SCALAR``.
"""

from __future__ import annotations

import math

import numba


@numba.njit(inline="always", cache=True)
def minimum(a, b):
    return b if b < a else a


@numba.njit(inline="always", cache=True)
def maximum(a, b):
    return b if b > a else a


@numba.njit(inline="always", cache=True)
def where(cond, a, b):
    return a if cond else b


@numba.njit(inline="always", cache=True)
def clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@numba.njit(inline="always", cache=True)
def sqrt(x):
    return math.sqrt(x)


@numba.njit(inline="always", cache=True)
def hypot(a, b):
    return math.hypot(a, b)


@numba.njit(inline="always", cache=True)
def arctan2(a, b):
    return math.atan2(a, b)


@numba.njit(inline="always", cache=True)
def cos(x):
    return math.cos(x)


@numba.njit(inline="always", cache=True)
def sin(x):
    return math.sin(x)


@numba.njit(inline="always", cache=True)
def mod(a, b):
    return a % b


@numba.njit(inline="always", cache=True)
def to_float(flag):
    return 1.0 if flag else 0.0
