"""The four-lane observation slot (``core.numba_kernels.simd``) equals the scalar code bit for bit."""

import numba
import numpy as np
import pytest

pytest.importorskip("numba")

from numba.core.errors import TypingError  # noqa: E402

from uav_chase_env.core.numba_kernels import ops, simd  # noqa: E402


@numba.njit
def _vector(src, dst, cx, cy, valid, lo, hi):
    for j in range(src.shape[0]):
        simd.clip_slot4(src, j * src.shape[1] + 1, dst, j * dst.shape[1] + 2, cx[j], cy[j], valid[j],
                        lo[j, 0], hi[j, 0], lo[j, 1], hi[j, 1])


@numba.njit
def _scalar(src, dst, cx, cy, valid, lo, hi):
    for j in range(src.shape[0]):
        c = (cx[j], cy[j], 0.0, 0.0)
        for q in range(4):
            k = 0 if q < 2 else 1
            dst[j, 2 + q] = ops.clip((src[j, 1 + q] - c[q]) * valid[j], lo[j, k], hi[j, k])


def test_clip_slot4_equals_the_scalar_clip_bit_for_bit():
    g = np.random.default_rng(0)
    n = 20_000
    src = g.normal(0.0, 300.0, (n, 7))
    special = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 1e308, -1e308, 5e-324])
    mask = g.random((n, 7)) < 0.05
    src[mask] = g.choice(special, mask.sum())
    cx, cy = g.normal(0.0, 300.0, n), g.normal(0.0, 300.0, n)
    cx[:50] = src[:50, 1]  # exact zeros of r - c, whose sign the multiply by 0 keeps
    valid = (g.random(n) < 0.7).astype(np.float64)
    lo = -np.abs(g.normal(200.0, 100.0, (n, 2)))
    hi = np.abs(g.normal(200.0, 100.0, (n, 2)))
    lo[:100] = hi[:100] + 1.0  # lo > hi: NumPy's minimum(maximum(x, lo), hi) gives hi
    got = np.full((n, 8), 7.0, dtype=np.float32)
    want = got.copy()
    _vector(src, got, cx, cy, valid, lo, hi)
    _scalar(src, want, cx, cy, valid, lo, hi)
    np.testing.assert_array_equal(got.view(np.uint32), want.view(np.uint32))  # NaN and -0.0 too
    assert np.all(got[:, [0, 1, 6, 7]] == 7.0)  # nothing written outside the four lanes
    assert np.isnan(got).any() and np.signbit(got[got == 0.0]).any()  # the edge cases occurred


def test_clip_slot4_rejects_arrays_it_cannot_address_flat():
    src = np.zeros((4, 8))
    dst = np.zeros((4, 8), dtype=np.float32)
    with pytest.raises(TypingError, match="src must be a C-contiguous float64"):
        _vector(src[:, ::2], dst, np.zeros(4), np.zeros(4), np.ones(4), np.zeros((4, 2)), np.ones((4, 2)))
    with pytest.raises(TypingError, match="dst must be a C-contiguous float32"):
        _vector(src, dst.astype(np.float64), np.zeros(4), np.zeros(4), np.ones(4), np.zeros((4, 2)),
                np.ones((4, 2)))
