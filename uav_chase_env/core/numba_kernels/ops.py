"""The ``xp`` namespace of the column functions (``core.ops``) for compiled scalar code.

Numba types a module passed as an argument, so ``hover_cols(ops, p, ...)`` compiles with these
functions in place of NumPy's; each one is inlined. Same semantics as ``core.ops.SCALAR``; the
sensing noise's two transcendentals, :func:`log_one_minus` and :func:`cos_turns`, are
branch-free polynomials (so that the noise loop vectorises) within a few units in the last
place of NumPy's.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from uav_chase_env.core.numba_kernels import cache, trig
from uav_chase_env.core.numba_kernels.logarithm import log_positive
from uav_chase_env.core.numba_kernels.trig import cos_2pi

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache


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
    """NumPy's ``minimum(maximum(x, lo), hi)``, NaN and ``lo > hi`` included. Written as two
    selects (not nested branches) so that LLVM emits ``maxsd``/``minsd`` and no jumps."""
    y = lo if x < lo else x
    return hi if y > hi else y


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
def floor(x):
    """``np.floor``: a float, -0.0 kept (``math.floor`` gives an integer)."""
    return np.floor(x)


@numba.njit(inline="always", cache=True)
def ceil(x):
    """``np.ceil``: a float, -0.0 kept."""
    return np.ceil(x)


@numba.njit(inline="always", cache=True)
def mod(a, b):
    """Python's (and NumPy's) float ``a % b``: ``fmod``, plus ``b`` if the signs differ, and
    +0.0 for a zero result. For ``b > 0`` and ``-b <= a < 2 b`` (the angle wraps of the fixed
    wing) that is one exact comparison-and-add, without the C library call: ``a - b`` is exact
    there (Sterbenz), and ``a + b`` is the very addition the C code performs."""
    if b > 0.0:
        if 0.0 <= a < b:
            return a + 0.0  # -0.0 -> +0.0
        if b <= a < 2.0 * b:
            return a - b
        if -b <= a < 0.0:
            return a + b
    return a % b


@numba.njit(inline="always", cache=True)
def to_float(flag):
    return 1.0 if flag else 0.0


@numba.njit(inline="always", cache=True)
def sincos(x):
    """``(sin x, cos x)`` within 2 ulp of libm, without library calls (``trig.sincos``)."""
    return trig.sincos(x)


@numba.njit(inline="always", cache=True)
def floor_int(x):
    return np.int64(math.floor(x))


@numba.njit(inline="always", cache=True)
def log1p(x):
    return math.log1p(x)


@numba.njit(inline="always", cache=True)
def log_one_minus(u):
    """``log(1 - u)`` for a 53-bit uniform ``u`` in [0, 1): ``1 - u`` is exact, and
    :func:`.logarithm.log_positive` is within one unit in the last place of the C library."""
    return log_positive(1.0 - u)


@numba.njit(inline="always", cache=True)
def cos_turns(u):
    """``cos(2 pi u)`` for ``u`` in [0, 1), within a few 1e-16 (:func:`.trig.cos_2pi`)."""
    return cos_2pi(u)


@numba.njit(inline="always", cache=True)
def span(lo, hi):
    """``(floor(lo), floor(hi))`` as integers (one column: ``core.ops`` spans all columns)."""
    return int(math.floor(lo)), int(math.floor(hi))
