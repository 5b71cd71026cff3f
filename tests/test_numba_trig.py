"""The compiled kernels' branch-free sine and cosine (``core.numba_kernels.trig``)."""

import math

import numba
import numpy as np
import pytest

pytest.importorskip("numba")

from uav_chase_env.core.numba_kernels import trig  # noqa: E402


@numba.njit
def _sincos(x, s, c):
    for i in range(x.shape[0]):
        s[i], c[i] = trig.sincos(x[i])


def test_sincos_is_within_one_ulp_of_the_c_library():
    g = np.random.default_rng(0)
    x = np.concatenate([
        np.linspace(-4.3, 4.3, 200_001),  # headings, with the initial heading spread
        g.uniform(-64.0, 64.0, 50_000),  # the documented domain
        np.arange(-40, 41) * (math.pi / 4),  # quadrant edges and zeros
        [0.0, -0.0, 5e-324, 1e-300, -1e-8],
    ])
    s, c = np.empty_like(x), np.empty_like(x)
    _sincos(x, s, c)
    for got, want in ((s, np.array([math.sin(v) for v in x])), (c, np.array([math.cos(v) for v in x]))):
        err = np.abs(got - want)
        away = np.abs(want) > 1e-3
        assert (err[away] / np.spacing(np.abs(want[away]))).max() <= 1.0
        # near the zeros at multiples of pi the error is that of pi/2 in two parts, not relative
        assert err[~away].max() <= 1e-18
    assert s[x.size - 4] == 0.0 and c[x.size - 4] == 1.0  # (sin(-0.0) comes out as +0.0)
    assert s[x.size - 3] == 5e-324  # tiny angles: sin x = x


def test_pi_over_two_is_split_exactly():
    hi, lo = trig._HALF_PI_HI, trig._HALF_PI_LO
    assert hi + lo == math.pi / 2
    assert float(np.float64(hi) * 2**33).is_integer()  # 33 significant bits: n * hi is exact
