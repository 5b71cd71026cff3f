"""The compiled sensing rows (``core.numba_kernels.sensing``) against ``core.sensing.draw_rows``.

Dropout flags and jitter are integer draws and must match exactly; the Gaussian noise uses a
branch-free ``log`` and a cosine in turns, so it agrees to rounding.
"""

import math

import numpy as np
import pytest

pytest.importorskip("numba")

from uav_chase_env.config import ChaseConfig  # noqa: E402
from uav_chase_env.core import rng, sensing  # noqa: E402
from uav_chase_env.core.numba_kernels import sensing as compiled  # noqa: E402


def _ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    return np.abs(got - want) / np.spacing(np.abs(want))


def test_log_positive_is_within_one_ulp_of_the_c_library():
    gen = np.random.default_rng(0)
    u = gen.integers(0, 2**53, 200_000) * 2.0**-53  # the 53-bit uniforms the noise uses
    x = np.concatenate([
        1.0 - u,
        1.0 - np.arange(1, 3000) * 2.0**-53,  # just below 1: log ~ -k 2^-53
        2.0 ** -np.arange(0, 1022, dtype=np.float64),  # powers of two down to the smallest normal
        np.nextafter(np.sqrt(0.5), 0.0) * (1 + np.arange(-50, 50) * 2.0**-52),  # reduction edges
        np.sqrt(2.0) * (1 + np.arange(-50, 50) * 2.0**-52),
        gen.uniform(1.0, 1e300, 2000),
    ])
    got = np.array([compiled.log_positive(v) for v in x[:20_000]])
    want = np.array([math.log(v) for v in x[:20_000]])
    nonzero = want != 0.0
    assert np.all(got[~nonzero] == 0.0)
    assert _ulps(got[nonzero], want[nonzero]).max() <= 1.0
    # the rest through a compiled loop, as the kernels call it (inlined, vectorised)
    rest = x[20_000:]
    want = np.array([math.log(v) for v in rest])
    assert _ulps(_log_all(rest), want).max() <= 1.0


def _log_all(x):
    import numba

    @numba.njit(error_model="numpy")
    def run(v, out):
        for k in range(v.shape[0]):
            out[k] = compiled.log_positive(v[k])

    out = np.empty_like(x)
    run(x, out)
    return out


CONFIGS = [
    {},
    {"dropout_prob": 0.2, "dropout_burst_mean": 1.5, "delay_jitter": 0.3},
    {"dropout_prob": 0.1, "pos_noise_var": 4.0, "vel_noise_var": 0.25},
]


@pytest.mark.parametrize("kwargs", CONFIGS, ids=["default", "bursts-jitter", "dropout-variances"])
def test_rows_equal_draw_rows(kwargs):
    cfg = ChaseConfig.from_kwargs(airframe="hover", **kwargs)
    plan = sensing.SensingPlan(cfg)
    m, n_rows = 64, 8
    keys = rng.episode_keys(np.arange(m, dtype=np.uint64), np.full(m, 3, dtype=np.uint64))
    first = np.arange(m, dtype=np.int64) * 5
    carry = np.full(m, -1, dtype=np.int64)
    carry[::3] = first[::3] + 2  # a burst that started before the block
    want, want_carry = sensing.draw_rows(plan, keys, first, n_rows, carry)
    out = np.full((m, n_rows, 6), np.nan)
    noise = np.empty(4 * n_rows)
    args = compiled.plan_arrays(plan)
    got_carry = np.array([
        compiled.draw_rows_one(keys[i], first[i], n_rows, carry[i], out, i, noise, *args)
        for i in range(m)
    ])
    got = np.moveaxis(out, -1, 0)  # (6, M, B) as draw_rows returns it
    np.testing.assert_array_equal(got_carry, want_carry)
    np.testing.assert_array_equal(got[sensing.DROP], want[sensing.DROP])
    np.testing.assert_array_equal(got[sensing.JIT], want[sensing.JIT])
    noise_got, noise_want = got[sensing.NOISE], want[sensing.NOISE]
    scale = plan.scale[:, None, None]
    np.testing.assert_allclose(noise_got, noise_want, rtol=1e-14, atol=1e-15 * scale.max())
