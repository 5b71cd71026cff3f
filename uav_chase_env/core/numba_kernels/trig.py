"""Sine and cosine without library calls or branches, for the kernels' hot loops.

``math.sin`` and ``math.cos`` are two calls into the C library (about 20 ns each here); the
fixed wing needs both of its heading every step. :func:`sincos` reduces the angle by the
nearest multiple of pi/2 (Cody and Waite's two-part subtraction, as in fdlibm's medium-size
reduction) and evaluates both Taylor polynomials on at most pi/4, then selects by quadrant:
within two units in the last place of the C library on the headings it is used for
(``tests/test_numba_trig.py``), and the NumPy reference itself differs from the C library by
such amounts (NumPy calls SIMD versions on CPUs that have them). :func:`cos_2pi` is the cosine
in turns of the sensing noise's Box-Muller transform (``ops.cos_turns``), by the same polynomials.
"""

from __future__ import annotations

import decimal
import math

import numba
import numpy as np

from uav_chase_env.core.numba_kernels import cache

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache

# Taylor coefficients of sin and cos; on |x| <= pi/4 the first omitted terms are below 1e-17.
_S1, _S2, _S3, _S4 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0
_S5, _S6, _S7, _S8 = -1.0 / 39916800.0, 1.0 / 6227020800.0, -1.0 / 1307674368000.0, 1.0 / 355687428096000.0
_C1, _C2, _C3, _C4 = -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0
_C5, _C6, _C7, _C8 = -1.0 / 3628800.0, 1.0 / 479001600.0, -1.0 / 87178291200.0, 1.0 / 20922789888000.0


def split_constant(value: decimal.Decimal) -> tuple[float, float]:
    """``value`` (a 60-digit Decimal) as a double with 32 bits after the binary point and the
    double nearest the rest: for a constant below 2, a head of at most 33 significant bits, so
    that its product with a small integer is exact (Cody and Waite's two-part constants)."""
    with decimal.localcontext() as ctx:
        ctx.prec = 60
        head = int(value * (1 << 32)) / float(1 << 32)
        return head, float(value - decimal.Decimal(head))


def _half_pi() -> decimal.Decimal:
    """pi/2 to 60 digits, by Machin's formula: pi = 16 atan(1/5) - 4 atan(1/239)."""
    with decimal.localcontext() as ctx:
        ctx.prec = 60

        def atan_inv(k: int) -> decimal.Decimal:
            x, total, term, n = decimal.Decimal(1) / k, decimal.Decimal(0), decimal.Decimal(1) / k, 0
            while term > decimal.Decimal(10) ** -70:  # (a Decimal only reaches 0 at underflow)
                total += term if n % 2 == 0 else -term
                n += 1
                term = x ** (2 * n + 1) / (2 * n + 1)
            return total

        return (16 * atan_inv(5) - 4 * atan_inv(239)) / 2


_HALF_PI_HI, _HALF_PI_LO = split_constant(_half_pi())  # 33 significant bits: n * hi is exact
_INV_HALF_PI = 2.0 / math.pi


@numba.njit(inline="always", cache=True)
def sin_cos_small(x):
    """``(sin x, cos x)`` for ``|x| <= pi/4`` (Taylor polynomials, Horner's scheme)."""
    x2 = x * x
    sin_x = x + x * x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * (_S4 + x2 * (_S5 + x2 * (
        _S6 + x2 * (_S7 + x2 * _S8)))))))
    cos_x = 1.0 + x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * (_C4 + x2 * (_C5 + x2 * (
        _C6 + x2 * (_C7 + x2 * _C8)))))))
    return sin_x, cos_x


@numba.njit(inline="always", cache=True)
def sincos(x):
    """``(sin x, cos x)`` for finite ``|x| <= 64`` (the fixed wing's headings lie in
    [-pi - init_heading_range, pi + init_heading_range]).

    ``x = n pi/2 + r`` with ``n`` the nearest integer to ``x / (pi/2)``; ``x - n head`` is exact
    (Sterbenz: the two are within a factor of two of each other, or ``n = 0``), then the tail
    ``n lo`` is taken off; sin and cos of ``x`` are +-sin or +-cos of ``r`` by quadrant
    (``n mod 4``), chosen by selects: the quadrant is data, so a branch would mispredict.
    The sign of a zero is not kept: ``sin(-0.0)`` comes out as ``+0.0``.
    """
    n = math.floor(x * _INV_HALF_PI + 0.5)
    r = (x - n * _HALF_PI_HI) - n * _HALF_PI_LO
    s, c = sin_cos_small(r)
    q = np.int64(n) & 3
    sin_v = c if q & 1 else s
    cos_v = s if q & 1 else c
    sin_v = -sin_v if q & 2 else sin_v
    cos_v = -cos_v if (q + 1) & 2 else cos_v
    return sin_v, cos_v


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
