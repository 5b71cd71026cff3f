"""The compiled routes (``core.numba_kernels.routes``) equal ``core.scenarios``' lazy routes.

Bit for bit (compared as integers, so even the sign of zero counts): every parameter of every
scenario, and the paper and stop-and-go positions. The random route's positions too wherever
NumPy's einsum adds the components in the order the kernel models
(``routes.einsum_order_matches``, true for the x86-64 wheels); elsewhere they are bounded.
"""

import math

import numpy as np
import pytest

pytest.importorskip("numba")

import numba  # noqa: E402

from uav_chase_env.core import rng, scenarios  # noqa: E402
from uav_chase_env.core.numba_kernels import routes  # noqa: E402

# Defaults and non-default sets that take other branches: a block that is no whole number of
# metres (corner sums round), a single row (no vertical legs), component counts that use the
# pairwise sum's and the einsum kernel's 8-term blocks, zero stop times (pieces starting at the
# same sample) and a fixed heading.
OPTIONS = {
    "paper": [
        {},
        {"block": 37.3, "n_rows": 3, "max_east_blocks": 2, "max_vertical_blocks": 3, "v_turn": 6.0,
         "v_max": 18.0, "accel": 2.5},
        {"n_rows": 1, "max_east_blocks": 1},
    ],
    "random": [
        {},
        {"v_max": 15.0, "accel_max": 2.0, "bandwidth": 0.35, "n_components": 9},
        {"n_components": 20},
    ],
    "stop_and_go": [
        {},
        {"accel": 2.0, "v_min": 3.0, "v_max": 12.0, "cruise_time": (0.5, 2.5), "stop_time": (0.0, 0.0),
         "heading_random": False},
    ],
}
CASES = [(name, opt) for name, opts in OPTIONS.items() for opt in opts]
CASE_IDS = [f"{name}-{j}" for name, opts in OPTIONS.items() for j in range(len(opts))]
M = 64


def _keys(n, salt):
    return rng.episode_keys(np.arange(n, dtype=np.uint64) + np.uint64(salt), np.zeros(n, dtype=np.uint64))


def _assert_bits(got, want, what):
    assert got.shape == want.shape and got.dtype == want.dtype, what
    if got.dtype == np.float64:
        got, want = got.view(np.int64), want.view(np.int64)
    np.testing.assert_array_equal(got, want, err_msg=what)


def _compiled_params(name, keys, n_samples, dt, opt):
    """``route_params``-shaped arrays filled row by row by ``params_one``, plus its arguments."""
    ref = scenarios.route_params(name, keys, n_samples, dt, opt)
    # Garbage first, so a value the kernel fails to write shows.
    got = routes.to_kernel_layout({k: np.full_like(v, 7) for k, v in ref.items()})
    tup, sopt, code = routes.route_tuple(got), routes.pack_options(name, opt), routes.SCENARIO_CODE[name]
    for i in range(keys.shape[0]):
        routes.params_one(code, keys[i], i, tup, sopt, n_samples, dt)
    return ref, got, tup, sopt, code


def _two_lane_dot(a, b):
    """A model of NumPy's einsum dot product kernel for two-lane vectors (SSE2), written
    independently of the compiled one: lanes take alternate terms, 8-term blocks are added
    last pair first, then the remaining pairs, then the two lanes."""
    lanes, c, n = [0.0, 0.0], 0, len(a)
    while n - c >= 8:
        acc = list(lanes)
        for blk in (3, 2, 1, 0):
            acc = [a[c + 2 * blk + j] * b[c + 2 * blk + j] + acc[j] for j in range(2)]
        lanes, c = acc, c + 8
    while c < n:
        lanes = [(a[c + j] * b[c + j] if c + j < n else 0.0) + lanes[j] for j in range(2)]
        c += 2
    return lanes[0] + lanes[1]


def _numpy_einsum_is_two_lane(nc):
    gen = np.random.default_rng(100 + nc)
    a, b = gen.random((32, 1, 2, nc)), np.cos(10.0 * gen.random((32, 1, 2, nc)))
    got = np.einsum("mac,mtac->mta", a[:, 0], b)
    return all(got[m, 0, x] == _two_lane_dot(a[m, 0, x].tolist(), b[m, 0, x].tolist())
               for m in range(32) for x in range(2))


def _positions_check(name, opt):
    """Assertion for positions: bitwise, or bounded where NumPy's einsum adds the random
    route's components in an order the kernel does not model."""
    if name == "random" and not _numpy_einsum_is_two_lane(opt["n_components"]):
        return lambda got, want, what: np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9,
                                                                  err_msg=what)
    return _assert_bits


@pytest.mark.parametrize("nc", [1, 3, 4, 9, 20, 131])
def test_einsum_probe_agrees_with_an_independent_model(nc):
    assert routes.einsum_order_matches(nc) == _numpy_einsum_is_two_lane(nc)


def test_first_sample_steps_past_rounded_divisions():
    # Piece starts at (or an ulp off) sample times, where t / dt may round across an integer;
    # random routes almost never land there.
    dt, cap = 0.1, 500
    k = np.arange(0, 520, dtype=np.float64)
    t = np.concatenate([k * dt, np.nextafter(k * dt, np.inf), np.nextafter(k * dt, -np.inf)])[None]
    t = np.abs(t)
    want = scenarios._first_samples(t, dt, cap)
    got = np.full_like(want, -1)
    routes._fill_first_k(t, got, 0, dt, cap)
    np.testing.assert_array_equal(got, want)
    # The cases the down-step and the up-step exist for both occur here.
    c = np.ceil(np.minimum(t / dt, cap))
    assert ((c - 1) * dt >= t).any() and (c * dt < t).any()


@pytest.mark.parametrize("dt", [0.1, 0.05])
@pytest.mark.parametrize("n_samples", [427, 40])
@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_params_equal_route_params(name, options, n_samples, dt):
    opt = scenarios.validate_options(name, options)
    keys = _keys(M, salt=n_samples + int(dt * 100))
    ref, got, _, _, _ = _compiled_params(name, keys, n_samples, dt, opt)
    assert set(got) <= set(routes.ROUTE_FIELDS)
    for field in ref:
        _assert_bits(got[field], ref[field], f"{name} {field}")


@pytest.mark.parametrize("dt", [0.1, 0.05])
@pytest.mark.parametrize("n_samples", [427, 40])
@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_blocks_equal_route_block(name, options, n_samples, dt):
    opt = scenarios.validate_options(name, options)
    keys = _keys(M, salt=3 * n_samples + int(dt * 100))
    ref, _, tup, sopt, code = _compiled_params(name, keys, n_samples, dt, opt)
    check = _positions_check(name, opt)
    rows = np.arange(M)
    first = np.zeros(M, dtype=np.int64)
    out = np.full((40, 2), np.nan)
    track = np.full((M, n_samples + 80, 2), np.nan)
    n = 34  # then 33: each block starts at the previous one's last sample
    while first[0] < n_samples + 40:  # past the end of the track too
        want = scenarios.route_block(name, ref, rows, first, n, n_samples, dt, opt)
        for i in range(M):
            routes.positions_one(code, keys[i], tup, i, int(first[i]), n, sopt, n_samples, dt, out)
            check(out[:n], want[i], f"{name} episode {i} samples {first[i]}..")
            track[i, first[i] : first[i] + n] = out[:n]
        if name == "random":  # the carried position is the block's last one, in both
            check(tup[routes.ROUTE_FIELDS.index("carry")], ref["carry"], "carry")
        first += n - 1
        n = 33
    whole = scenarios.exogenous_tracks(name, keys, n_samples, dt, opt)
    check(track[:, :n_samples], whole, f"{name} whole track")


@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_block_sizes_do_not_change_positions(name, options):
    opt = scenarios.validate_options(name, options)
    n_samples, dt, m = 200, 0.1, 8
    keys = _keys(m, salt=11)
    _, got, tup, sopt, code = _compiled_params(name, keys, n_samples, dt, opt)
    one = np.empty((n_samples + 60, 2))
    out = np.empty((64, 2))
    for i in range(m):
        routes.positions_one(code, keys[i], tup, i, 0, one.shape[0], sopt, n_samples, dt, one)
        if "carry" in got:
            got["carry"][i] = 0.0  # start the episode over
        first, pieces = 0, []
        for size in [1, 2, 5, 17, 64, 3, 33] * 10:
            routes.positions_one(code, keys[i], tup, i, first, size, sopt, n_samples, dt, out)
            pieces.append(out[: size - 1].copy())
            first += size - 1
            if first >= one.shape[0]:
                break
        _assert_bits(np.concatenate(pieces)[: one.shape[0]], one, f"{name} episode {i}")


@pytest.mark.parametrize("name", ["paper", "stop_and_go"])
def test_samples_past_the_cap_follow_route_block(name):
    # Sample indices are clipped at n_samples + 4096 for the piece lookup; the times are not.
    opt = scenarios.validate_options(name, {})
    n_samples, dt = 40, 0.1
    keys = _keys(M, salt=5)
    ref, _, tup, sopt, code = _compiled_params(name, keys, n_samples, dt, opt)
    first = np.full(M, n_samples + 4096 - 5, dtype=np.int64)
    want = scenarios.route_block(name, ref, np.arange(M), first, 12, n_samples, dt, opt)
    out = np.empty((12, 2))
    for i in range(M):
        routes.positions_one(code, keys[i], tup, i, int(first[i]), 12, sopt, n_samples, dt, out)
        _assert_bits(out, want[i], f"{name} episode {i}")


def test_route_tuple_shares_arrays_and_fills_missing_fields():
    keys = _keys(3, salt=1)
    opt = scenarios.validate_options("stop_and_go", {})
    params = scenarios.route_params("stop_and_go", keys, 50, 0.1, opt)
    tup = routes.route_tuple(params)
    assert len(tup) == len(routes.ROUTE_FIELDS)
    for field, arr in zip(routes.ROUTE_FIELDS, tup, strict=True):
        if field in params:
            assert arr is params[field]
        else:
            assert arr.size == 1 and arr.flags.writeable
    params["first_k"] = params["first_k"].astype(np.float64)
    with pytest.raises(ValueError, match="first_k"):
        routes.route_tuple(params)


def test_leg_table_goes_in_leg_by_leg():
    keys = _keys(3, salt=2)
    opt = scenarios.validate_options("paper", {})
    params = scenarios.route_params("paper", keys, 400, 0.1, opt)
    leg = params["leg"]
    with pytest.raises(ValueError, match="leg by leg"):
        routes.route_tuple(params)  # route_params' own layout: 24 doubles between a leg's numbers
    routes.to_kernel_layout(params)
    assert params["leg"].shape == leg.shape and np.array_equal(params["leg"], leg)
    kernel_leg = routes.route_tuple(params)[routes.ROUTE_FIELDS.index("leg")]
    assert kernel_leg.flags.c_contiguous and kernel_leg.shape == (3, leg.shape[2], leg.shape[1])
    assert np.shares_memory(kernel_leg, params["leg"])
    assert routes.leg_major(params["leg"]) is params["leg"]  # already leg by leg: no copy


def test_pack_options_rejects_other_scenarios_and_bad_options():
    with pytest.raises(ValueError, match="evasive"):
        routes.pack_options("evasive", {})
    with pytest.raises(ValueError, match="n_components"):
        routes.pack_options("random", {"n_components": 0})
    sopt = routes.pack_options("stop_and_go", {"heading_random": False, "stop_time": (0.5, 2.0)})
    assert sopt.dtype == np.float64 and 0.0 in sopt and 0.5 in sopt and 2.0 in sopt


def test_axis_atan2_answers_the_special_cases_as_the_c_library():
    f = numba.njit(lambda y, x: routes._axis_atan2(y, x))
    values = [0.0, -0.0, 1.0, -1.0, 3.5e-300, -7.25, 1e300, math.inf, -math.inf, math.nan]
    for y in values:
        for x in values:
            got, want = f(y, x), math.atan2(y, x)
            assert (math.isnan(got) and math.isnan(want)) or (
                got == want and math.copysign(1.0, got) == math.copysign(1.0, want)), (y, x)


@pytest.mark.parametrize("options", OPTIONS["paper"], ids=[f"paper-{j}" for j in range(3)])
def test_paper_legs_built_on_demand_equal_the_whole_route(options):
    """With a ``resume`` array (the compiled backend's states) a reset only starts the road
    route; blocks build the legs they reach: the same positions, and once the samples pass the
    cap the same whole-route arrays as route_params."""
    opt = scenarios.validate_options("paper", options)
    n_samples, dt = 427, 0.1
    keys = _keys(M, salt=17)
    ref = scenarios.route_params("paper", keys, n_samples, dt, opt)
    got = routes.to_kernel_layout({k: np.full_like(v, 7) for k, v in ref.items()})
    got["resume"] = np.zeros((M, routes.RESUME_LEN))
    tup, sopt = routes.route_tuple(got), routes.pack_options("paper", opt)
    cap = n_samples + scenarios._SAMPLE_CAP_MARGIN
    for i in range(M):
        routes.params_one(0, keys[i], i, tup, sopt, n_samples, dt)
    assert (got["first_k"][:, 1:] == cap + 1).all() and (got["resume"][:, 0] == 0).all()
    out = np.empty((40, 2))
    first, n = np.zeros(M, dtype=np.int64), 20
    built_early = []
    while first[0] <= cap:
        want = scenarios.route_block("paper", ref, np.arange(M), first, n, n_samples, dt, opt)
        for i in range(M):
            routes.positions_one(0, keys[i], tup, i, int(first[i]), n, sopt, n_samples, dt, out)
            _assert_bits(out[:n], want[i], f"episode {i} samples {first[i]}..")
        if not built_early and first[0] >= 50:
            built_early.append(got["resume"][:, 0].copy())
        first += n - 1
        n = 40
    assert built_early and built_early[0].max() < ref["leg"].shape[2] / 2  # few legs built early
    for field in ("t_start", "first_k", "leg"):
        _assert_bits(got[field], ref[field], f"paper {field} after the cap")
