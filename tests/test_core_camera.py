"""Camera models and buildings in column form (core.camera, core.buildings), against
independent formulas."""

import math

import numpy as np
import pytest

from uav_chase_env import backends
from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import buildings, camera, params, rng, scenarios
from uav_chase_env.core.ops import NUMPY, SCALAR


def _params(**kw):
    return params.from_config(ChaseConfig(**kw))


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _camera_frame_test(b, c, p, fov_deg, max_range):
    """Independent in-view test: project the camera-to-prey vector onto a camera frame
    (e1, e2, b) and compare its image-plane radius with tan(fov/2) at its depth."""
    helper = np.where(np.abs(b[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = _unit(np.cross(b, helper))
    e2 = np.cross(b, e1)
    v = np.concatenate([p - c[:, :2], -c[:, 2:3]], 1)
    depth = (v * b).sum(1)
    radius = np.hypot((v * e1).sum(1), (v * e2).sum(1))
    tan = math.tan(math.radians(fov_deg) / 2)
    inside = (depth > 0) & (radius <= depth * tan) & (np.linalg.norm(v, axis=1) <= max_range)
    margin = np.abs(radius - depth * tan)  # distance from the cone's rim, in the image plane
    return inside, radius, depth * tan, margin


@pytest.mark.parametrize("fov_deg, max_range", [(120.0, math.inf), (60.0, 80.0), (170.0, 50.0)])
def test_cone_test_matches_the_camera_frame_projection(fov_deg, max_range):
    g = np.random.default_rng(1)
    n = 4000
    b = _unit(g.normal(size=(n, 3)) + [0, 0, -1.0])
    c = np.column_stack([g.uniform(-50, 50, (n, 2)), g.uniform(10, 60, n)])
    p = g.uniform(-120, 120, (n, 2))
    cp = _params(fov_deg=fov_deg, max_range=max_range)
    want, d_want, r_want, margin = _camera_frame_test(b, c, p, fov_deg, max_range)
    d, r, inside = camera.cone_cols(NUMPY, cp, *b.T, *c.T, *p.T)
    slant = np.linalg.norm(np.concatenate([p - c[:, :2], -c[:, 2:3]], 1), axis=1)
    clear = (margin > 1e-6) & (np.abs(slant - max_range) > 1e-6)  # off the rims
    assert want[clear].any() and (~want[clear]).any()
    np.testing.assert_array_equal(inside[clear], want[clear])
    v = np.concatenate([p - c[:, :2], -c[:, 2:3]], 1)
    off_axis = np.degrees(np.arccos((v * b).sum(1) / np.linalg.norm(v, axis=1)))
    front = off_axis < camera.MAX_OFF_AXIS_DEG - 1e-6
    assert (~front).any()
    np.testing.assert_allclose(d[front], d_want[front], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(r[front], r_want[front], rtol=1e-9)
    # Beside or behind the camera the ratio is that of the capped angle.
    cap = math.tan(math.radians(camera.MAX_OFF_AXIS_DEG)) / math.tan(math.radians(fov_deg) / 2)
    np.testing.assert_allclose((d / r)[~front], cap, rtol=1e-6)
    assert (d / r)[front].max() <= cap * (1 + 1e-9)
    for i in range(0, n, 397):  # the scalar namespace gives the same bits
        assert camera.cone_cols(SCALAR, cp, *b[i], *c[i], *p[i]) == (d[i], r[i], inside[i])


def test_a_nadir_boresight_in_the_cone_test_is_the_paper_footprint():
    g = np.random.default_rng(2)
    n = 3000
    c = np.column_stack([g.uniform(-50, 50, (n, 2)), g.uniform(25, 50, n)])
    p = g.uniform(-100, 100, (n, 2))
    cp = _params()
    d0, r0, nadir = camera.nadir_cols(NUMPY, cp, *c.T, *p.T)
    d, r, cone = camera.cone_cols(NUMPY, cp, 0.0, 0.0, -1.0, *c.T, *p.T)
    off_rim = np.abs(d0 - r0) > 1e-9
    np.testing.assert_array_equal(cone[off_rim], nadir[off_rim])
    np.testing.assert_allclose(d, d0, rtol=1e-12)  # planar distance and footprint radius
    np.testing.assert_allclose(r, r0, rtol=1e-12)


def test_max_range_limits_the_nadir_camera_by_slant_range():
    cp = _params(max_range=40.0)
    # 30 m up, 20 m off: in the 120 deg cone; slant 36.06 m in range, then 26 m off: 39.7 m.
    assert camera.nadir_cols(SCALAR, cp, 0.0, 0.0, 30.0, 20.0, 0.0)[2]
    assert camera.nadir_cols(SCALAR, cp, 0.0, 0.0, 30.0, 26.0, 0.0)[2]
    assert not camera.nadir_cols(SCALAR, cp, 0.0, 0.0, 30.0, 27.0, 0.0)[2]  # 40.4 m


def test_body_camera_of_a_hover_accelerating_forward_looks_backward():
    dt = 0.1
    bx, by, bz = camera.body_boresight_cols(SCALAR, 0.5, 0.0, 0.0, dt)  # 5 m/s^2 east
    assert bx < 0 and by == 0 and bz < 0
    assert math.isclose(math.atan2(-bx, -bz), math.atan2(5.0, camera.G))  # nose-down pitch
    assert math.isclose(bx * bx + by * by + bz * bz, 1.0)
    # At rest (or in steady flight) it looks straight down.
    assert camera.body_boresight_cols(SCALAR, 0.0, 0.0, 0.0, dt) == (-0.0, -0.0, -1.0)


def test_body_camera_never_looks_up_when_the_climb_is_stopped():
    # The altitude band stops a 5 m/s climb in one step: -50 m/s^2 would flip the camera.
    bx, by, bz = camera.body_boresight_cols(SCALAR, 0.2, 0.0, -5.0, 0.1)
    assert bz < 0


@pytest.mark.parametrize("speed, rate", [(25.0, 0.4), (40.0, 0.1), (30.0, -0.25)])
def test_body_camera_tilt_in_a_coordinated_turn_is_the_bank_angle(speed, rate):
    dt, psi = 0.1, 0.7
    v0 = (speed * math.cos(psi), speed * math.sin(psi), 0.0)
    v1 = (speed * math.cos(psi + rate * dt), speed * math.sin(psi + rate * dt), 0.0)
    b = camera.body_boresight_cols(SCALAR, *(a - o for a, o in zip(v1, v0, strict=True)), dt)
    tilt = math.acos(-b[2])
    bank = math.atan(speed * abs(rate) / camera.G)
    assert tilt == pytest.approx(bank, abs=1e-4)  # the step's chord: (rate dt)^2 / 24 relative
    # ... and looks away from the turn centre (on the left of the path for a left turn).
    mid = psi + 0.5 * rate * dt
    to_centre = np.sign(rate) * np.array([-math.sin(mid), math.cos(mid)])
    assert np.dot(b[:2], to_centre) < 0


def test_gimbal_slews_within_its_rate_and_tilt_limits():
    cfg = ChaseConfig(camera="gimbal", gimbal_tilt_max=60.0, gimbal_rate_max=45.0)
    cp = params.from_config(cfg)
    step = math.radians(45.0) * cfg.dt
    pan, tilt = 0.0, 0.0
    target_pan = math.radians(100.0)
    ox, oy = 500.0 * math.cos(target_pan), 500.0 * math.sin(target_pan)  # far: beyond the limit
    tilts, pans = [], []
    for _ in range(40):
        new_pan, new_tilt, pan_rate, tilt_rate = camera.gimbal_step_cols(SCALAR, cp, pan, tilt, ox, oy, 30.0)
        assert abs(new_pan - pan) <= step + 1e-15 and abs(new_tilt - tilt) <= step + 1e-15
        assert pan_rate == pytest.approx((new_pan - pan) / cfg.dt)
        assert tilt_rate == pytest.approx((new_tilt - tilt) / cfg.dt)
        assert 0.0 <= new_tilt <= math.radians(60.0) + 1e-15
        pan, tilt = new_pan, new_tilt
        pans.append(pan)
        tilts.append(tilt)
    assert tilts[-1] == pytest.approx(math.radians(60.0))  # held at the limit
    assert pans[-1] == pytest.approx(target_pan)
    assert tilts[5] == pytest.approx(6 * step)  # slewing at the rate limit


def test_gimbal_pans_the_short_way_round_and_holds_pan_at_nadir():
    cp = _params(camera="gimbal")
    start = math.radians(170.0)
    ox, oy = 20.0 * math.cos(math.radians(-170.0)), 20.0 * math.sin(math.radians(-170.0))
    pan, *_ = camera.gimbal_step_cols(SCALAR, cp, start, 0.3, ox, oy, 30.0)
    assert pan == pytest.approx(math.radians(179.0))  # 9 deg a step (90 deg/s), toward +180
    pan, *_ = camera.gimbal_step_cols(SCALAR, cp, pan, 0.3, ox, oy, 30.0)
    assert pan == pytest.approx(math.radians(-172.0))  # across +-180, not back through 0
    pan2, tilt2, rate, _ = camera.gimbal_step_cols(SCALAR, cp, 1.0, 0.3, 0.0, 0.0, 30.0)
    assert pan2 == 1.0 and rate == 0.0 and tilt2 < 0.3  # nadir set point: tilt back, pan held


def test_gimbal_boresight_is_a_unit_vector_at_pan_and_tilt():
    b = camera.gimbal_boresight_cols(SCALAR, math.radians(90.0), math.radians(30.0))
    np.testing.assert_allclose(b, (0.0, 0.5, -math.sqrt(3) / 2), atol=1e-12)


# --------------------------------------------------------------------------- buildings
def _brute_force_hits(c, p, box, shrink, n=4001):
    """Whether any of n points sampled densely along the segment lies inside the box grown
    by ``-shrink`` on every side (strictly inside)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = np.concatenate([c[:2] + t * (p - c[:2]), c[2] * (1 - t)], 1)
    x0, y0, x1, y1, h = box
    s = shrink
    inside = ((pts[:, 0] > x0 + s) & (pts[:, 0] < x1 - s) & (pts[:, 1] > y0 + s) & (pts[:, 1] < y1 - s)
              & (pts[:, 2] < h - s))
    return bool(inside.any())


def test_line_of_sight_matches_a_brute_force_segment_box_check():
    g = np.random.default_rng(3)
    agree = hidden = 0
    for _ in range(600):
        lo = g.uniform(-30, 30, 2)
        box = np.array([*lo, *(lo + g.uniform(5, 30, 2)), g.uniform(5, 40)])
        c = np.array([*g.uniform(-60, 60, 2), g.uniform(15, 50)])
        p = g.uniform(-60, 60, 2)
        inner = _brute_force_hits(c, p, box, 0.05)
        outer = _brute_force_hits(c, p, box, -0.05)
        if inner != outer:  # grazes the box: the sampling cannot decide
            continue
        got = buildings.segment_hits_box_cols(SCALAR, *c, *p, *box)
        assert got == inner, (c, p, box)
        assert bool(buildings.segment_hits_box_cols(NUMPY, *c, *p, *box)) == got
        agree += 1
        hidden += got
    assert agree > 500 and 50 < hidden < agree - 50  # both outcomes well represented


def _brute_force_clear(p, c, q, heights):
    """No box of the grid hit: the slab test against every footprint, one by one."""
    fp = buildings.footprints(buildings.Grid(p.bld_block, p.bld_setback, p.bld_rows, p.bld_cols))
    return not any(buildings.segment_hits_box_cols(SCALAR, *c, *q, *fp[k], heights[k])
                   for k in range(fp.shape[0]))


def test_line_of_sight_over_the_grid_cells_equals_every_box():
    """The search over the cells the segment's low part crosses misses no building: the same
    answer as testing all of them, for floats and for NumPy columns."""
    p = _params(occlusion=True)
    assert p.occlusion and p.bld_rows == 4 and p.bld_cols > 10
    g = np.random.default_rng(4)
    n = 400
    k = p.bld_rows * p.bld_cols
    heights = g.uniform(8, 30, (n, k))
    c = np.column_stack([g.uniform(-20, 50 * p.bld_cols, n), g.uniform(-20, 220, n), g.uniform(25, 50, n)])
    q = c[:, :2] + g.normal(0, 40, (n, 2))
    cols = buildings.line_of_sight_cols(NUMPY, p, *c.T, *q.T, heights.T)
    blocked = 0
    for i in range(n):
        want = _brute_force_clear(p, c[i], q[i], heights[i])
        assert buildings.line_of_sight_cols(SCALAR, p, *c[i], *q[i], heights[i].tolist()) == want
        assert cols[i] == want
        blocked += not want
    assert 40 < blocked < n - 40  # both outcomes well represented


def test_a_segment_parallel_to_an_axis_is_tested_without_division_by_zero():
    box = (0.0, 0.0, 10.0, 10.0, 20.0)
    with np.errstate(all="raise"):
        assert buildings.segment_hits_box_cols(SCALAR, 5.0, -5.0, 30.0, 5.0, 15.0, *box)  # through it
        assert not buildings.segment_hits_box_cols(SCALAR, 12.0, -5.0, 30.0, 12.0, 15.0, *box)  # beside
        assert buildings.segment_hits_box_cols(SCALAR, 5.0, 5.0, 30.0, 5.0, 5.0, *box)  # straight down
        assert not buildings.segment_hits_box_cols(SCALAR, 5.0, 5.0, 30.0, 5.0, 5.0, 0, 0, 10, 10, 0.0)


def test_buildings_leave_the_prey_route_open():
    """Every sample of many road-grid routes lies outside every building (the setback clears
    the streets and the prey's corner-cutting turns)."""
    cfg = ChaseConfig(occlusion=True)
    fp = buildings.footprints(buildings.grid_of(cfg))
    samples = cfg.n_preroll + cfg.n_steps + 3
    assert fp.shape == (4 * (math.ceil(samples * cfg.dt * 25.0 / 50.0) + 1), 4)
    keys = np.arange(1, 65, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15)
    tracks = scenarios.exogenous_tracks("paper", keys, samples, cfg.dt, cfg.scenario_options)
    x, y = tracks[..., 0:1], tracks[..., 1:2]
    inside = (x > fp[:, 0]) & (x < fp[:, 2]) & (y > fp[:, 1]) & (y < fp[:, 3])
    assert not inside.any()
    assert tracks[..., 0].max() < fp[:, 2].max()  # the buildings reach as far as the prey
    # A turn radius wider than the default setback widens it.
    wide = {"v_turn": 10.0, "accel": 1.5, "block": 150.0}
    s = buildings.grid_setback(scenarios.validate_options("paper", wide))
    radius = 10.0**2 / 1.5
    assert s == pytest.approx(radius * (1 - 1 / math.sqrt(2)) + buildings.TURN_CLEARANCE)


def test_no_buildings_without_occlusion_or_road_grid():
    assert buildings.footprints(buildings.grid_of(ChaseConfig())).shape == (0, 4)
    off_grid = buildings.grid_of(ChaseConfig(occlusion=True, scenario="random"))
    assert buildings.footprints(off_grid).shape == (0, 4)
    assert not _params(occlusion=True, scenario="random").occlusion


def test_building_heights_are_seeded_uniform_draws_in_range():
    keys = np.array([1, 2, 3], dtype=np.uint64)
    u = rng.uniform(keys, rng.Stream.BUILDINGS, (88,))
    h = buildings.height_cols(_params(occlusion=True), u)
    assert h.shape == (3, 88) and h.min() >= 8.0 and h.max() <= 30.0
    assert not np.array_equal(h[0], h[1])
    flat = buildings.height_cols(_params(occlusion=True, building_height_range=(12.0, 12.0)), u)
    assert (flat == 12.0).all()


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("field, value", [
    ("camera", "fisheye"), ("camera", None),
    ("gimbal_tilt_max", 0.0), ("gimbal_tilt_max", 90.0), ("gimbal_tilt_max", -5.0),
    ("gimbal_rate_max", 0.0), ("gimbal_rate_max", -10.0),
    ("max_range", 0.0), ("max_range", -1.0), ("max_range", float("nan")),
    ("building_height_range", (30.0, 8.0)), ("building_height_range", (0.0, 8.0)),
    ("building_height_range", "tall"), ("building_height_range", (1.0, float("inf"))),
    ("occlusion", "yes"),
])
def test_bad_camera_fields_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        ChaseConfig(**{field: value})


@pytest.mark.parametrize("kw", [{"camera": "gimbal"}, {"camera": "body"}, {"occlusion": True},
                                {"max_range": 100.0}])
def test_the_compiled_backend_runs_every_camera_and_occlusion(kw):
    assert backends.compiled_unsupported(ChaseConfig(**kw)) is None


def test_height_range_is_stored_as_floats_and_round_trips_through_to_dict():
    cfg = ChaseConfig(occlusion=True, building_height_range=[10, 20])
    assert cfg.building_height_range == (10.0, 20.0)
    d = cfg.to_dict()
    assert d["building_height_range"] == [10.0, 20.0] and d["max_range"] == math.inf
    assert ChaseConfig(**d).building_height_range == (10.0, 20.0)


def test_the_column_functions_compile_with_numba_as_written():
    """The compiled backend compiles these very functions (``jit_model``): with Numba's scalar
    namespace and the constants as a record they give the NumPy path's values."""
    numba = pytest.importorskip("numba")
    from uav_chase_env.core.numba_kernels import ops
    from uav_chase_env.core.numba_kernels.columns import jit_model

    cp = _params(camera="gimbal", max_range=80.0, occlusion=True)
    rec = params.as_record(cp)
    cone, nadir = jit_model(camera.cone_cols), jit_model(camera.nadir_cols)
    gimbal, los = jit_model(camera.gimbal_step_cols), jit_model(buildings.line_of_sight_cols)

    @numba.njit
    def run(rec, x, heights):
        p = rec[0]
        return (cone(ops, p, x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]),
                nadir(ops, p, x[3], x[4], x[5], x[6], x[7]), gimbal(ops, p, x[0], x[1], x[6], x[7], x[5]),
                los(ops, p, x[3], x[4], x[5], x[6], x[7], heights))

    g = np.random.default_rng(5)
    heights = g.uniform(8, 30, cp.bld_rows * cp.bld_cols)
    blocked = 0
    for _ in range(200):
        b = _unit(g.normal(size=3) + [0, 0, -1.0])
        x = np.array([*b, *g.uniform(0, 300, 2), g.uniform(20, 50), *g.uniform(0, 300, 2)])
        x[6:] = x[3:5] + g.normal(0, 30, 2)
        got = run(rec, x, heights)
        assert got[0] == camera.cone_cols(SCALAR, cp, *x)
        assert got[1] == camera.nadir_cols(SCALAR, cp, *x[3:])
        np.testing.assert_allclose(got[2], camera.gimbal_step_cols(SCALAR, cp, x[0], x[1], x[6], x[7], x[5]),
                                   rtol=1e-12, atol=1e-12)
        assert got[3] == buildings.line_of_sight_cols(SCALAR, cp, *x[3:], heights)
        blocked += not got[3]
    assert blocked > 10
