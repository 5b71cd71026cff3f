"""The fast paths give bit-identical results to the general ones.

* ``core.ops``: the Python-float namespace (single env) equals the NumPy one (vector env),
  elementwise and through the dynamics, reward and evasive-prey kernels.
* Blocked sensing draws (``sensing.draw_rows``) equal a whole-episode draw, however split.
* ``rng.uniform_at`` equals ``rng.uniform`` at the same positions.
* The piece lookup's fast path equals its general (histogram) path.
"""

import math

import numpy as np
import pytest

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import chaser, params, reward, rng, scenarios, sensing
from uav_chase_env.core.ops import NUMPY, SCALAR

R = np.random.default_rng(1234)


def _same(a, b):
    """Bit-identical (up to the sign of zero)."""
    return np.array_equal(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))


def test_scalar_namespace_matches_numpy_elementwise():
    x = R.uniform(-40, 40, 3000)
    y = R.uniform(-40, 40, 3000)
    for name in ("minimum", "maximum", "hypot", "arctan2", "mod"):
        fa, fs = getattr(NUMPY, name), getattr(SCALAR, name)
        b = np.abs(y) + 0.5 if name == "mod" else y
        assert _same(fa(x, b), [fs(p, q) for p, q in zip(x.tolist(), b.tolist(), strict=True)]), name
    for name in ("cos", "sin", "floor", "ceil"):
        assert _same(getattr(NUMPY, name)(x), [getattr(SCALAR, name)(v) for v in x.tolist()]), name
    assert _same(NUMPY.sqrt(np.abs(x)), [SCALAR.sqrt(abs(v)) for v in x.tolist()])
    assert _same(NUMPY.clip(x, -3.0, 7.0), [SCALAR.clip(v, -3.0, 7.0) for v in x.tolist()])
    assert _same(NUMPY.where(x > 0, x, y), [SCALAR.where(p > 0, p, q) for p, q in zip(x, y, strict=True)])


def _cols(n, lo, hi):
    return R.uniform(lo, hi, n)


@pytest.mark.parametrize("airframe", ["hover", "fixed_wing"])
def test_dynamics_kernels_scalar_equals_array(airframe):
    cfg = ChaseConfig.from_kwargs(airframe)
    p = params.from_config(cfg)
    n = 400
    pos = [_cols(n, -200, 200), _cols(n, -200, 200), _cols(n, 20, 55)]  # some outside the band
    wp = [pos[0] + _cols(n, -300, 300), pos[1] + _cols(n, -300, 300), _cols(n, 0, 80)]
    wind = [_cols(n, -5, 5), _cols(n, -5, 5)]
    if airframe == "hover":
        state = [_cols(n, -30, 30), _cols(n, -30, 30), _cols(n, -8, 8)]
        kernel = chaser.hover_cols
    else:
        state = [_cols(n, 25, 40), _cols(n, -4, 4), _cols(n, -8, 8)]
        kernel = chaser.fixed_wing_cols
    arr = kernel(NUMPY, p, *pos, *state, *wp, *wind)
    for i in range(n):
        sc = kernel(SCALAR, p, *(c[i].item() for c in pos + state + wp + wind))
        assert all(_same(a[i], b) for a, b in zip(arr, sc, strict=True)), i


def test_reward_and_evasive_kernels_scalar_equal_array():
    n = 300
    c = [_cols(n, -50, 50), _cols(n, -50, 50), _cols(n, 25, 50)]
    prey = [_cols(n, -60, 60), _cols(n, -60, 60), _cols(n, -20, 20), _cols(n, -20, 20)]
    prey[2][:20] = 0.0  # a stopped prey takes the other branch
    prey[3][:20] = 0.0
    a = [_cols(n, -1, 1) for _ in range(3)]
    la = [_cols(n, -1, 1) for _ in range(3)]
    d, r, inside = reward.fov_cols(NUMPY, *c, prey[0], prey[1], math.tan(math.radians(60)))
    terms = reward.terms_cols(NUMPY, d, r, inside, c[2], a, la, 25.0, 25.0)
    opt = scenarios.evasive_params(scenarios.validate_options("evasive", {}))
    ev = scenarios.evasive_prey_cols(NUMPY, *prey, c[0], c[1], 3.7, 0.4, 1.1, 0.1, opt)
    for i in range(n):
        ds, rs, ins = reward.fov_cols(SCALAR, *(x[i].item() for x in c), prey[0][i].item(), prey[1][i].item(),
                                      math.tan(math.radians(60)))
        assert _same(ds, d[i]) and _same(rs, r[i]) and ins == inside[i]
        ts = reward.terms_cols(SCALAR, ds, rs, ins, c[2][i].item(), [x[i].item() for x in a],
                               [x[i].item() for x in la], 25.0, 25.0)
        assert all(_same(ts[k], terms[k][i]) for k in terms)
        es = scenarios.evasive_prey_cols(SCALAR, *(x[i].item() for x in prey), c[0][i].item(), c[1][i].item(),
                                         3.7, 0.4, 1.1, 0.1, opt)
        assert all(_same(x[i], y) for x, y in zip(ev, es, strict=True))


def test_smoothness_sum_order_matches_einsum():
    # The column form sums (x + z) + y, the order np.einsum("ij,ij->i") used before it.
    j = R.normal(0, 1, (5000, 3))
    zero = np.zeros((3, 5000))
    terms = reward.terms_cols(NUMPY, 1.0, 1.0, np.ones(5000, bool), 30.0, j.T, zero, 25.0, 25.0)
    assert _same(terms["smoothness"], -np.einsum("ij,ij->i", j, j) / 12.0)


def test_uniform_at_equals_uniform():
    keys = rng.episode_keys(np.arange(7, dtype=np.uint64), np.arange(7, dtype=np.uint64))
    full = rng.uniform(keys, 21, (50,))
    pos = np.array([[3, 0, 49], [7, 7, 1]]).repeat(4, axis=0)[:7]
    got = rng.uniform_at(keys[:, None], rng.stream_salt(21), pos)
    assert np.array_equal(got, np.take_along_axis(full, pos, 1))


@pytest.mark.parametrize("kw", [{}, {"dropout_prob": 0.3, "dropout_burst_mean": 0.6},
                                {"dropout_prob": 0.1, "delay_jitter": 0.3}, {"dropout_prob": 1.0}])
def test_blocked_sensing_draws_equal_whole_episode(kw):
    cfg = ChaseConfig(**kw)
    plan = sensing.SensingPlan(cfg)
    keys = rng.episode_keys(np.arange(5, dtype=np.uint64), np.zeros(5, dtype=np.uint64))
    whole = sensing.draw_sensing(keys, 120, cfg)
    r0, carry, parts = np.zeros(5, dtype=np.int64), np.full(5, -1, dtype=np.int64), []
    for b in (1, 7, 32, 80):
        blk, carry = sensing.draw_rows(plan, keys, r0, b, carry)
        parts.append(blk)
        r0 = r0 + b
    blk = np.concatenate(parts, axis=2)
    assert np.array_equal(np.moveaxis(blk[sensing.NOISE], 0, -1), whole["noise"])
    assert np.array_equal(blk[sensing.DROP] > 0, whole["drop"])
    assert np.array_equal(blk[sensing.JIT], whole["jit"])


def test_paper_block_shorter_than_two_turn_radii_is_rejected():
    with pytest.raises(ValueError, match="block"):
        scenarios.validate_options("paper", {"block": 20.0})


def test_scalar_namespace_matches_numpy_for_the_sensing_primitives():
    u = R.integers(0, 2**53, 3000) * 2.0**-53  # 53-bit uniforms, as the sensing draws them
    x = R.uniform(-50.0, 50.0, 3000)
    for name, arg in (("log_one_minus", u), ("cos_turns", u), ("log1p", u - 0.5), ("floor_int", x)):
        got = getattr(NUMPY, name)(arg)
        assert _same(got, [getattr(SCALAR, name)(v) for v in arg.tolist()]), name
    assert NUMPY.floor_int(np.array([-0.5, 2.0, 2.999])).tolist() == [-1, 2, 2]
