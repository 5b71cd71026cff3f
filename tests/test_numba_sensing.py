"""The compiled sensing rows (``numba_kernels.sensing``: ``core.sensing``'s column functions
compiled) against the NumPy backend's ``core.sensing.draw_rows``.

Dropout flags, the burst carry and the jitter are integer draws and must match exactly; the
Gaussian noise goes through the compiled namespace's branch-free ``log(1 - u)`` and cosine in
turns, so it agrees within 1e-12 relative (of the value, or of the noise's standard deviation
for values smaller than that).
"""

import math

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("numba")

from uav_chase_env.config import ChaseConfig  # noqa: E402
from uav_chase_env.core import observation, rng, sensing  # noqa: E402
from uav_chase_env.core.numba_kernels import ops  # noqa: E402
from uav_chase_env.core.numba_kernels import sensing as compiled  # noqa: E402
from uav_chase_env.core.numba_kernels.logarithm import log_positive  # noqa: E402

from .conftest import HOVER  # noqa: E402

NOISE_RTOL = 1e-12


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
    got = np.array([log_positive(v) for v in x[:20_000]])
    want = np.array([math.log(v) for v in x[:20_000]])
    nonzero = want != 0.0
    assert np.all(got[~nonzero] == 0.0)
    assert _ulps(got[nonzero], want[nonzero]).max() <= 1.0
    # the rest through a compiled loop, as the kernels call it (inlined, vectorised)
    rest = x[20_000:]
    want = np.array([math.log(v) for v in rest])
    assert _ulps(_apply(log_positive, rest), want).max() <= 1.0


def test_noise_primitives_agree_with_numpys():
    u = np.random.default_rng(1).integers(0, 2**53, 100_000) * 2.0**-53
    u[:4] = [0.0, 0.25, 0.5, 1.0 - 2.0**-53]
    log_ref, cos_ref = np.log1p(-u), np.cos(2.0 * np.pi * u)
    assert _ulps(_apply(ops.log_one_minus, u)[1:], log_ref[1:]).max() <= 2.0
    assert _apply(ops.log_one_minus, u[:1])[0] == 0.0
    assert np.abs(_apply(ops.cos_turns, u) - cos_ref).max() <= 1e-15


def _apply(func, x):
    import numba

    @numba.njit(error_model="numpy")
    def run(v, out):
        for k in range(v.shape[0]):
            out[k] = func(v[k])

    out = np.empty_like(x)
    run(x, out)
    return out


# Every sensing option the rows depend on (FOV gating is applied by the drivers, below).
CONFIGS = {
    "default": {},
    "noise-variances": {"pos_noise_var": 4.0, "vel_noise_var": 0.25},
    "noise-free": {"pos_noise_var": 0.0, "vel_noise_var": 0.0},
    "dropout-one-step": {"dropout_prob": 0.3, "dropout_burst_mean": 0.1},
    "dropout-bursts": {"dropout_prob": 0.2, "dropout_burst_mean": 1.5},
    "long-bursts": {"dropout_prob": 0.02, "dropout_burst_mean": 50.0},
    "jitter": {"delay_jitter": 0.7},
    "all": {"dropout_prob": 0.1, "dropout_burst_mean": 0.4, "delay_jitter": 0.3, "pos_noise_var": 9.0},
}


def _compiled_rows(plan, keys, first, n_rows, carry):
    out = np.full((keys.shape[0], n_rows, 6), np.nan)
    got_carry = compiled.draw_blocks(keys, first, carry, out, compiled.plan_arrays(plan))
    return np.moveaxis(out, -1, 0), got_carry  # (6, M, B) as draw_rows returns it


def _blocks(n=64):
    keys = rng.episode_keys(np.arange(n, dtype=np.uint64), np.full(n, 3, dtype=np.uint64))
    first = np.arange(n, dtype=np.int64) * 5
    carry = np.full(n, -1, dtype=np.int64)
    carry[::3] = first[::3] + 2  # a burst that started before the block
    return keys, first, carry


def _assert_agree(got, got_carry, want, want_carry, plan):
    np.testing.assert_array_equal(got_carry, want_carry)
    np.testing.assert_array_equal(got[sensing.DROP], want[sensing.DROP])
    np.testing.assert_array_equal(got[sensing.JIT], want[sensing.JIT])
    err = np.abs(got[sensing.NOISE] - want[sensing.NOISE])
    bound = NOISE_RTOL * np.maximum(np.abs(want[sensing.NOISE]), plan.scale[:, None, None])
    assert np.all(err <= bound), (err / np.maximum(bound, 1e-300)).max()


@pytest.mark.parametrize("kwargs", CONFIGS.values(), ids=CONFIGS.keys())
def test_rows_agree_with_draw_rows(kwargs):
    plan = sensing.SensingPlan(ChaseConfig.from_kwargs(airframe="hover", **kwargs))
    keys, first, carry = _blocks()
    want, want_carry = sensing.draw_rows(plan, keys, first, 40, carry)
    got, got_carry = _compiled_rows(plan, keys, first, 40, carry)
    _assert_agree(got, got_carry, want, want_carry, plan)
    if plan.dropout:  # the options do what they say, in both
        assert 0 < want[sensing.DROP].sum() < want[sensing.DROP].size
    if plan.jitter:
        assert set(np.unique(want[sensing.JIT])) == set(range(plan.n_jitter + 1))


def test_compiled_rows_reproduce_themselves_and_blocks_equal_a_whole_draw():
    plan = sensing.SensingPlan(ChaseConfig.from_kwargs(airframe="hover", **CONFIGS["all"]))
    keys, first, carry = _blocks(16)
    whole, whole_carry = _compiled_rows(plan, keys, first, 48, carry)
    again, again_carry = _compiled_rows(plan, keys, first, 48, carry)
    np.testing.assert_array_equal(again, whole)
    np.testing.assert_array_equal(again_carry, whole_carry)
    head, mid = _compiled_rows(plan, keys, first, 17, carry)
    tail, end = _compiled_rows(plan, keys, first + 17, 31, mid)
    np.testing.assert_array_equal(np.concatenate([head, tail], axis=2), whole)
    np.testing.assert_array_equal(end, whole_carry)


def _episode(backend, **kwargs):
    env = gym.make(HOVER, backend=backend, lost_time=1e9, **kwargs)
    obs, info = env.reset(seed=7)
    hold = env.unwrapped.waypoint_to_action(np.r_[info["chaser_pos"][:2], 30.0])
    valid, slots = [], [observation.slot_view(obs, env.unwrapped.model.H)]
    for _ in range(120):
        obs, _, _, _, info = env.step(hold)
        valid.append(info["measurement_valid"])
        slots.append(observation.slot_view(obs, env.unwrapped.model.H))
    return np.array(valid), np.array(slots)


@pytest.mark.parametrize("gated", [True, False], ids=["fov-gated", "not-gated"])
def test_drivers_deliver_the_same_measurements(gated):
    # Hovering in place while the prey drives off: the gating and the dropout bursts decide
    # validity, the jitter the ages; both backends deliver the same, the noise to rounding.
    kwargs = {"fov_gated": gated, "dropout_prob": 0.1, "dropout_burst_mean": 0.5, "delay_jitter": 0.3}
    v_ref, s_ref = _episode("numpy", **kwargs)
    v_fast, s_fast = _episode("numba", **kwargs)
    assert 0 < v_ref.sum() < v_ref.size
    np.testing.assert_array_equal(v_fast, v_ref)
    np.testing.assert_array_equal(s_fast[..., 4], s_ref[..., 4])  # validity of every slot
    np.testing.assert_allclose(s_fast[..., 5], s_ref[..., 5], rtol=0, atol=1e-6)  # ages (float32)
    np.testing.assert_allclose(s_fast[..., :4], s_ref[..., :4], rtol=1e-5, atol=1e-4)


def test_compiled_draws_are_bit_identical_to_numpys():
    import numba

    from uav_chase_env.core.numba_kernels import rng as compiled_rng

    @numba.njit
    def draws(keys, salt, index, base, episode, out, out_keys):
        for k in range(keys.shape[0]):
            out[k] = compiled_rng.uniform_at(keys[k], salt, index[k])
            out_keys[k] = compiled_rng.episode_key(base[k], episode[k])

    gen = np.random.default_rng(5)
    base = gen.integers(0, 2**63, 5000, dtype=np.int64).astype(np.uint64)
    episode = gen.integers(0, 2**40, 5000, dtype=np.int64).astype(np.uint64)
    keys = rng.episode_keys(base, episode)
    index = gen.integers(0, 2**40, 5000)
    salt = rng.stream_salt(rng.Stream.DROPOUT_LEN)
    out, out_keys = np.empty(5000), np.empty(5000, dtype=np.uint64)
    draws(keys, salt, index, base, episode, out, out_keys)
    np.testing.assert_array_equal(out_keys, keys)
    np.testing.assert_array_equal(out, rng.uniform_at(keys, salt, index))
