"""The compiled driver of the routes (``core.numba_kernels.routes``) against the NumPy one.

Both run ``core.routes``' column functions. Across backends the positions agree within
``routes.BACKEND_RTOL`` / ``BACKEND_ATOL`` over whole episodes (and past their end); within the
compiled backend everything is exact: the same key gives the same bits in any row, and blocks of
any sizes give the whole track.
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from uav_chase_env.core import rng, scenarios  # noqa: E402
from uav_chase_env.core import routes as cols  # noqa: E402
from uav_chase_env.core.numba_kernels import routes  # noqa: E402

# Defaults and non-default sets that take other branches: a block that is no whole number of
# metres, a single row (no vertical legs, no turns), many components, zero stop times (pieces
# starting at the same sample) and a fixed heading.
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
M = 48


def _keys(n, salt):
    return rng.episode_keys(np.arange(n, dtype=np.uint64) + np.uint64(salt), np.zeros(n, dtype=np.uint64))


def _close(got, want, what):
    np.testing.assert_allclose(got, want, rtol=cols.BACKEND_RTOL, atol=cols.BACKEND_ATOL, err_msg=what)


def _bits(got, want, what):
    assert got.shape == want.shape and got.dtype == want.dtype, what
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64), err_msg=what)


def _compiled(name, keys, n_samples, dt, opt, rows=None):
    """Route arrays shaped as ``route_params``' (garbage first, so that a value the kernel fails
    to write shows), filled by ``params_one``: key ``keys[j]`` into row ``rows[j]``."""
    ref = scenarios.route_params(name, keys, n_samples, dt, opt)
    got = {k: np.full_like(v, 7) for k, v in ref.items()}
    if name == "paper":
        got["resume"] = np.full((keys.shape[0], routes.RESUME_LEN), 7.0)
    tup, sopt, code = routes.route_tuple(got), routes.pack_options(name, opt), routes.SCENARIO_CODE[name]
    rows = np.arange(keys.shape[0]) if rows is None else rows
    for j in range(keys.shape[0]):
        routes.params_one(code, keys[j], rows[j], tup, sopt, n_samples, dt)
    return ref, got, (code, tup, sopt)


def _track(kernel, keys, rows, first, sizes, n_samples, dt):
    """Positions ``(len(rows), sum(sizes - 1) + 1, 2)`` from sample ``first`` of each episode,
    evaluated in blocks of ``sizes``, each starting at the previous one's last sample."""
    code, tup, sopt = kernel
    out = np.empty((max(sizes), 2))
    pieces = [[] for _ in rows]
    for j, i in enumerate(rows):
        at = first
        for size in sizes:
            routes.positions_one(code, keys[j], tup, i, at, size, sopt, n_samples, dt, out)
            pieces[j].append(out[: size - 1].copy())
            at += size - 1
        pieces[j].append(out[size - 1 : size].copy())
    return np.stack([np.concatenate(p) for p in pieces])


@pytest.mark.parametrize("dt", [0.1, 0.05])
@pytest.mark.parametrize("n_samples", [427, 40])
@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_positions_agree_with_numpy_over_whole_episodes(name, options, n_samples, dt):
    opt = scenarios.validate_options(name, options)
    keys = _keys(M, salt=3 * n_samples + int(dt * 100))
    ref, got, kernel = _compiled(name, keys, n_samples, dt, opt)
    first = np.zeros(M, dtype=np.int64)
    n = 34  # then 33: each block starts at the previous one's last sample
    while first[0] < n_samples + 40:  # past the end of the track too
        want = scenarios.route_block(name, ref, np.arange(M), first, n, n_samples, dt, opt)
        _close(_track(kernel, keys, range(M), int(first[0]), [n], n_samples, dt), want,
               f"{name} samples {first[0]}..")
        if name == "random":  # the carried position is the block's last one, in both
            _close(got["carry"], ref["carry"], "carry")
        first += n - 1
        n = 33
    whole = scenarios.exogenous_tracks(name, keys, n_samples, dt, opt)
    if name == "random":
        got["carry"][:] = 0.0
    _close(_track(kernel, keys, range(M), 0, [n_samples], n_samples, dt), whole, f"{name} whole")


@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_parameters_agree_with_numpy(name, options):
    opt = scenarios.validate_options(name, options)
    n_samples, dt = 427, 0.1
    keys = _keys(M, salt=21)
    ref, got, kernel = _compiled(name, keys, n_samples, dt, opt)
    if name == "paper":  # the legs are built as samples reach them: reach them all
        _track(kernel, keys, range(M), n_samples + cols.SAMPLE_CAP_MARGIN, [2], n_samples, dt)
    assert set(got) == set(ref)
    for field, want in ref.items():
        if field == "first_k":  # a start time an ulp off a sample time may round across it
            assert np.abs(got[field] - want).max() <= 1, field
        else:
            _close(got[field], want, f"{name} {field}")


@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_compiled_routes_reproduce_themselves(name, options):
    """The same key gives the same bits in any row, and any block sizes the whole track."""
    opt = scenarios.validate_options(name, options)
    n_samples, dt, m = 200, 0.1, 8
    keys = _keys(m, salt=11)
    _, _, a = _compiled(name, keys, n_samples, dt, opt)
    _, _, b = _compiled(name, keys[::-1], n_samples, dt, opt)  # the same keys in other rows
    total = n_samples + 60  # past the end of the track too
    whole = _track(a, keys, range(m), 0, [total], n_samples, dt)
    sizes = [1, 2, 5, 17, 64, 3, 33] * 2
    sizes.append(total - sum(s - 1 for s in sizes))
    blocks = _track(b, keys[::-1], range(m), 0, sizes, n_samples, dt)[::-1]
    _bits(blocks, whole, f"{name} blocks")


@pytest.mark.parametrize("name", ["paper", "stop_and_go"])
def test_samples_past_the_cap_agree_with_numpy(name):
    # Sample indices are clipped at n_samples + SAMPLE_CAP_MARGIN for the piece lookup; the
    # times are not.
    opt = scenarios.validate_options(name, {})
    n_samples, dt = 40, 0.1
    keys = _keys(M, salt=5)
    ref, _, kernel = _compiled(name, keys, n_samples, dt, opt)
    first = n_samples + cols.SAMPLE_CAP_MARGIN - 5
    want = scenarios.route_block(name, ref, np.arange(M), np.full(M, first), 12, n_samples, dt, opt)
    _close(_track(kernel, keys, range(M), first, [12], n_samples, dt), want, name)


def test_paper_legs_are_built_as_the_samples_reach_them():
    opt = scenarios.validate_options("paper", {})
    n_samples, dt = 427, 0.1
    keys = _keys(M, salt=17)
    ref, got, kernel = _compiled("paper", keys, n_samples, dt, opt)
    cap = n_samples + cols.SAMPLE_CAP_MARGIN
    assert (got["first_k"][:, 1:] == cap + 1).all() and (got["resume"][:, 0] == 0).all()
    _track(kernel, keys, range(M), 0, [60], n_samples, dt)
    built = got["resume"][:, 0]
    assert (built >= 1).all() and built.max() < ref["leg"].shape[1] / 2  # a few legs only
    np.testing.assert_array_equal(got["first_k"][:, 2 * int(built.max()) + 1:], cap + 1)


def test_route_tuple_shares_arrays_and_checks_them():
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
    assert all(a.size == 1 for a in routes.route_tuple({}))  # a scenario without a route
    bad = dict(params, first_k=params["first_k"].astype(np.float64))
    with pytest.raises(ValueError, match="first_k"):
        routes.route_tuple(bad)
    with pytest.raises(ValueError, match="t_start"):  # one piece fewer than the cycles need
        routes.route_tuple(dict(params, t_start=params["t_start"][:, 1:], first_k=params["first_k"][:, 1:]))
    with pytest.raises(ValueError, match="rows"):
        routes.route_tuple(dict(params, heading=params["heading"][:2]))
    with pytest.raises(ValueError, match="cyc"):
        routes.route_tuple(dict(params, cyc=params["cyc"][..., :4]))
    with pytest.raises(ValueError, match="fields"):
        routes.route_tuple(dict(params, amp=np.zeros((3, 2, 4))))
    paper = scenarios.route_params("paper", keys, 50, 0.1, scenarios.validate_options("paper", {}))
    with pytest.raises(ValueError, match="fields"):  # the paper route needs its resume rows
        routes.route_tuple({k: v for k, v in paper.items() if k != "resume"})


def test_kernels_reject_codes_rows_and_blocks_they_have_no_branch_or_room_for():
    opt = scenarios.validate_options("stop_and_go", {})
    keys = _keys(3, salt=4)
    _, _, (code, tup, sopt) = _compiled("stop_and_go", keys, 50, 0.1, opt)
    out = np.empty((8, 2))
    with pytest.raises(ValueError, match="unknown route code"):
        routes.params_one(7, keys[0], 0, tup, sopt, 50, 0.1)
    with pytest.raises(ValueError, match="unknown route code"):
        routes.positions_one(routes.NO_ROUTE, keys[0], tup, 0, 0, 4, sopt, 50, 0.1, out)
    with pytest.raises(ValueError, match="row out of range"):
        routes.params_one(code, keys[0], 3, tup, sopt, 50, 0.1)
    with pytest.raises(ValueError, match="does not fit"):
        routes.positions_one(code, keys[0], tup, 0, 0, 9, sopt, 50, 0.1, out)
    with pytest.raises(ValueError, match="options too short"):  # the random route's options
        routes.positions_one(code, keys[0], tup, 0, 0, 4, sopt[:3], 50, 0.1, out)
    paper_opt = scenarios.validate_options("paper", {})
    _, got, (p_code, p_tup, p_sopt) = _compiled("paper", keys, 50, 0.1, paper_opt)
    got["resume"][1, 0] = -3.0  # a corrupted row: its legs would be read before the table
    with pytest.raises(ValueError, match="resume row"):
        routes.positions_one(p_code, keys[1], p_tup, 1, 0, 4, p_sopt, 50, 0.1, out)
    routes.positions_one(code, keys[0], tup, 0, 0, 8, sopt, 50, 0.1, out)  # a block that fits


def test_scenario_codes_and_unsupported_scenarios(monkeypatch):
    assert [routes.scenario_code(s) for s in cols.LAZY] == [0, 1, 2]
    assert routes.scenario_code("evasive") == routes.scenario_code("replay") == routes.NO_ROUTE
    with pytest.raises(ValueError, match="teleport"):
        routes.scenario_code("teleport")
    with pytest.raises(ValueError, match="evasive"):
        routes.pack_options("evasive", {})
    with pytest.raises(ValueError, match="n_components"):
        routes.pack_options("random", {"n_components": 0})
    # A route without a compiled branch is refused when the env is built, before any kernel
    # runs (never evaluated by another scenario's branch), and "auto" runs it on NumPy.
    from uav_chase_env import UAVChaseEnv

    monkeypatch.delitem(routes.SCENARIO_CODE, "random")
    with pytest.raises(ValueError, match=r"invalid backend='numba': the compiled routes .*scenario='random'"):
        UAVChaseEnv(backend="numba", scenario="random")
    assert UAVChaseEnv(scenario="random").backend == "numpy"
    assert UAVChaseEnv(scenario="stop_and_go").backend == "numba"
    with pytest.raises(ValueError, match="scenario='random' for backend='numba'"):
        routes.scenario_code("random")  # the compiled model's own guard says the same
