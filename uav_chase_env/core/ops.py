"""Elementwise operations for the column-form dynamics: NumPy arrays or plain Python floats.

The dynamics, the reward and the measurement arithmetic are written once, over *columns*
(one value per sub-env: a ``(N,)`` array, or a Python float when N = 1) and an ``xp`` argument
that is one of the two namespaces below. The vector env passes arrays and :data:`NUMPY`; the
single env passes floats and :data:`SCALAR`, which avoids NumPy's per-call overhead (about a
microsecond per call on a 3-element array) on the hot path.

Both give bit-identical results: ``+ - * /``, comparisons, ``sqrt``, ``cos``, ``sin`` and ``%``
are IEEE-754 / libm operations that Python floats and NumPy's float64 loops compute the same
way (``tests/test_core_ops.py`` checks this on random inputs). ``hypot``, ``arctan2`` and
``log1p`` are not: NumPy's SIMD kernels round differently from Python's ``math`` module, so the
scalar namespace calls NumPy's own ufuncs for those.
"""

from __future__ import annotations

import math

import numpy as np


class _NumpyOps:
    """Array namespace (any N)."""

    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)
    where = staticmethod(np.where)
    sqrt = staticmethod(np.sqrt)
    hypot = staticmethod(np.hypot)
    arctan2 = staticmethod(np.arctan2)
    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)
    mod = staticmethod(np.mod)
    log1p = staticmethod(np.log1p)
    floor = staticmethod(np.floor)
    ceil = staticmethod(np.ceil)

    @staticmethod
    def clip(x, lo, hi):
        return np.minimum(np.maximum(x, lo), hi)

    @staticmethod
    def floor_int(x):
        """``floor(x)`` as int64."""
        return np.floor(x).astype(np.int64)

    @staticmethod
    def log_one_minus(u):
        """``log(1 - u)`` for uniforms ``u`` in [0, 1)."""
        return np.log1p(-u)

    @staticmethod
    def cos_turns(u):
        """``cos(2 pi u)``: the cosine of ``u`` turns."""
        return np.cos(2.0 * np.pi * u)

    @staticmethod
    def to_float(flag):
        """A boolean column as 0.0 / 1.0."""
        return np.asarray(flag).astype(np.float64)

    @staticmethod
    def sincos(x):
        """``(sin x, cos x)``."""
        return np.sin(x), np.cos(x)

    @staticmethod
    def span(lo, hi):
        """``(floor(min lo), floor(max hi))`` as Python ints: an integer range covering every
        column's ``[lo, hi]`` (the loop bounds of a search over grid cells)."""
        return int(np.floor(np.min(lo))), int(np.floor(np.max(hi)))


def _minimum(a, b):
    return b if b < a else a


def _maximum(a, b):
    return b if b > a else a


def _where(cond, a, b):
    return a if cond else b


def _clip(x, lo, hi):
    y = lo if x < lo else x  # np.minimum(np.maximum(x, lo), hi), NaN and lo > hi included
    return hi if y > hi else y


def _sincos(x):
    return math.sin(x), math.cos(x)


def _span(lo, hi):
    return math.floor(lo), math.floor(hi)


def _hypot(a, b):
    return float(np.hypot(a, b))


def _arctan2(a, b):
    return float(np.arctan2(a, b))


def _log1p(x):
    return float(np.log1p(x))


class _ScalarOps:
    """Python-float namespace (N = 1, one value per column)."""

    minimum = staticmethod(_minimum)
    maximum = staticmethod(_maximum)
    where = staticmethod(_where)
    clip = staticmethod(_clip)
    sqrt = staticmethod(math.sqrt)
    hypot = staticmethod(_hypot)
    arctan2 = staticmethod(_arctan2)
    cos = staticmethod(math.cos)
    sin = staticmethod(math.sin)
    mod = staticmethod(lambda a, b: a % b)
    floor = staticmethod(lambda x: float(np.floor(x)))  # math.floor(-0.0) loses the sign
    ceil = staticmethod(lambda x: float(np.ceil(x)))
    to_float = staticmethod(float)
    sincos = staticmethod(_sincos)
    log1p = staticmethod(_log1p)
    floor_int = staticmethod(lambda x: int(math.floor(x)))
    log_one_minus = staticmethod(lambda u: _log1p(-u))
    cos_turns = staticmethod(lambda u: math.cos(2.0 * math.pi * u))
    span = staticmethod(_span)


NUMPY = _NumpyOps()
SCALAR = _ScalarOps()
