"""Cameras and buildings through the envs: the nadir default unchanged, the tilted cameras,
line of sight, spaces, pickling, the vector env and bad input."""

import copy
import importlib.util
import math
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from uav_chase_env.core import camera, observation
from uav_chase_env.core.ops import NUMPY
from uav_chase_env.envs import UAVChaseEnv, UAVChaseVectorEnv

ROOT = Path(__file__).resolve().parents[1]


def _record_golden():
    spec = importlib.util.spec_from_file_location("record_golden", ROOT / "scripts" / "record_golden.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_nadir_default_reproduces_the_golden_episodes_bit_for_bit():
    """Both backends, each against its own recording (made before cameras existed)."""
    gold = np.load(ROOT / "tests" / "data" / "golden_nadir.npz")
    new = _record_golden().record()
    assert sorted(new) == sorted(gold.files)
    for k in gold.files:
        np.testing.assert_array_equal(new[k], gold[k], err_msg=k)


def test_default_info_has_the_camera_keys():
    env = UAVChaseEnv()
    _, info = env.reset(seed=0)
    for inf in (info, env.step(np.zeros(3))[4]):
        np.testing.assert_array_equal(inf["camera_dir"], [0.0, 0.0, -1.0])
        assert inf["line_of_sight_clear"] is True
        assert inf["visible"] is inf["in_fov"]
    assert env.unwrapped.buildings.shape == (0, 5)


def _pursue(obs, n_act, g=None):
    a = np.zeros(n_act)
    a[:2] = np.clip(obs[8:10] / 50.0, -1, 1)
    if g is not None:
        a += 0.3 * g.standard_normal(n_act)
    return np.clip(a, -1, 1)


# --------------------------------------------------------------------------- body camera
def test_body_camera_of_a_hover_accelerating_forward_looks_backward():
    env = UAVChaseEnv(camera="body", scenario="random")
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(info["camera_dir"], [0.0, 0.0, -1.0])
    v0 = info["chaser_vel"]
    obs, _, _, _, info = env.step(np.array([1.0, 0.0, 0.0]))  # waypoint 50 m east
    accel = (info["chaser_vel"] - v0) / env.config.dt
    assert accel[0] > 5.0
    b = info["camera_dir"]
    assert b[0] < 0  # looks backward (west)
    want = -np.array([accel[0], accel[1], camera.G + accel[2]])
    np.testing.assert_allclose(b, want / np.linalg.norm(want), rtol=1e-12)
    np.testing.assert_array_equal(obs[-3:], b.astype(np.float32))  # appended to the observation


def test_body_camera_tilt_of_a_loitering_fixed_wing_is_its_bank_angle():
    env = UAVChaseEnv(airframe="fixed_wing", camera="body", scenario="random", lost_time=math.inf)
    env.reset(seed=1)
    st = env.unwrapped.state
    tilts, banks, away = [], [], []
    for k in range(120):
        heading = float(st.fw_heading[0])
        # A waypoint beside the aircraft, inside its turn circle: a steady minimum-radius turn.
        left = np.array([-math.sin(heading), math.cos(heading)])
        pos = st.chaser_pos[0, :2].copy()
        wp = np.array([*(pos + 20.0 * left), 30.0])
        _, _, term, trunc, info = env.step(env.unwrapped.waypoint_to_action(wp))
        if k < 40:  # settle into the turn first
            continue
        v = float(st.fw_speed[0])
        rate = (float(st.fw_heading[0]) - heading + math.pi) % (2 * math.pi) - math.pi
        rate /= env.config.dt
        b = info["camera_dir"]
        tilts.append(math.acos(-b[2]))
        banks.append(math.atan(v * abs(rate) / camera.G))
        centre = info["chaser_pos"][:2] + (v / rate) * np.array([-math.sin(heading), math.cos(heading)])
        away.append(np.dot(b[:2], info["chaser_pos"][:2] - centre))
    assert np.mean(banks) > math.radians(30)  # a real bank
    np.testing.assert_allclose(tilts, banks, atol=2e-3)
    assert min(away) > 0  # looks away from the turn centre


# --------------------------------------------------------------------------- gimbal
def test_gimbal_action_space_observation_and_limits():
    env = UAVChaseEnv(camera="gimbal", gimbal_tilt_max=50.0, gimbal_rate_max=30.0, scenario="random")
    assert env.action_space.shape == (5,)
    names = observation.obs_names(env.config.history_len, "gimbal")
    assert env.observation_space.shape == (len(names),)
    assert names[-4:] == list(observation.CAMERA_NAMES["gimbal"])
    obs, _ = env.reset(seed=2)
    step = math.radians(30.0) * env.config.dt
    prev = obs[-4:].astype(np.float64)
    for k in range(40):
        a = np.array([0.0, 0.0, 0.0, 1.0, 1.0])  # 70 m off at 45 deg: beyond 50 deg of tilt at 30 m
        obs, _, _, _, info = env.step(a)
        pan, tilt, pan_rate, tilt_rate = obs[-4:].astype(np.float64)
        assert abs(tilt - prev[1]) <= step + 1e-6 and abs(pan - prev[0]) <= step + 1e-6
        assert 0 <= tilt <= math.radians(50.0) + 1e-6
        assert abs(pan_rate) <= math.radians(30.0) + 1e-5 and abs(tilt_rate) <= math.radians(30.0) + 1e-5
        np.testing.assert_allclose(info["camera_dir"],
                                   camera.gimbal_boresight_cols(NUMPY, pan, tilt),
                                   atol=1e-6)
        prev = obs[-4:].astype(np.float64)
        if k == 3:
            assert tilt == pytest.approx(4 * step, abs=1e-6)  # slewing at the rate limit
    assert tilt == pytest.approx(math.radians(50.0), abs=1e-6)
    assert pan == pytest.approx(math.radians(45.0), abs=1e-6)
    assert env.observation_space.contains(obs)


def test_gimbal_pointed_at_the_prey_keeps_it_in_a_narrow_cone():
    """The set point is a ground offset from the point beneath the chaser: pointing at the
    true prey with a 20 deg cone keeps it in view although the chaser hangs back 40 m."""
    env = UAVChaseEnv(camera="gimbal", fov_deg=20.0, scenario="random", lost_time=math.inf)
    env.reset(seed=3)
    st = env.unwrapped.state
    seen = []
    for _ in range(60):
        prey = st.prey[0, (env.unwrapped.model.P + st.t[0]) % st.W]
        off = prey[:2] + prey[2:] * env.config.dt - st.chaser_pos[0, :2]
        behind = off - 40.0 * prey[2:] / max(np.linalg.norm(prey[2:]), 1e-9)
        a = np.zeros(5)
        a[:2] = np.clip(behind / 50.0, -1, 1)
        a[3:] = np.clip((off - st.chaser_vel[0, :2] * env.config.dt) / 50.0, -1, 1)
        _, _, _, _, info = env.step(a)
        seen.append(info["in_fov"])
    assert np.mean(seen[20:]) > 0.9


@pytest.mark.parametrize("kw, good, bad", [
    ({"camera": "gimbal"}, 5, 3), ({}, 3, 5), ({"camera": "body"}, 3, 5),
])
def test_action_of_the_wrong_shape_for_the_camera_is_rejected(kw, good, bad):
    env = UAVChaseEnv(**kw)
    env.reset(seed=0)
    before = env.unwrapped.state.chaser_pos.copy()
    with pytest.raises(ValueError, match=rf"action has shape \({bad},\), expected \({good},\)"):
        env.step(np.zeros(bad))
    np.testing.assert_array_equal(env.unwrapped.state.chaser_pos, before)
    venv = UAVChaseVectorEnv(2, **kw)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=rf"expected \(2, {good}\)"):
        venv.step(np.zeros((2, bad)))
    env.step(np.zeros(good))


# --------------------------------------------------------------------------- occlusion
def _run(env, steps, seed, g):
    obs, info = env.reset(seed=seed)
    n_act = env.action_space.shape[0]
    rows = [info]
    rews = [None]
    for _ in range(steps):
        obs, rew, term, trunc, info = env.step(_pursue(obs, n_act, g))
        rows.append(info)
        rews.append(rew)
        if term or trunc:
            break
    return rows, rews


def test_hidden_prey_gives_no_measurement_and_no_in_view_reward():
    env = UAVChaseEnv(airframe="fixed_wing", occlusion=True, fov_gated=True, lost_time=math.inf,
                      building_height_range=(25.0, 40.0), reward_weights={"in_view": 1.0, "fov_cost": 0.0,
                                                                         "altitude": 0.0, "smoothness": 0.0})
    rows, rews = _run(env, 250, 4, np.random.default_rng(0))
    vis = np.array([r["visible"] for r in rows])
    in_fov = np.array([r["in_fov"] for r in rows])
    clear = np.array([r["line_of_sight_clear"] for r in rows])
    np.testing.assert_array_equal(vis, in_fov & clear)
    assert (in_fov & ~clear).sum() >= 5  # in the cone but behind a building
    n = env.unwrapped.model.n
    valid = np.array([r["measurement_valid"] for r in rows])
    np.testing.assert_array_equal(valid[n:], vis[:-n])  # captured n steps before delivery
    np.testing.assert_array_equal(rews[1:], vis[1:].astype(float))
    assert all(r["reward_terms"]["in_view"] == float(r["visible"]) for r in rows[1:])


def test_lost_time_counts_steps_without_visibility():
    env = UAVChaseEnv(airframe="fixed_wing", occlusion=True, building_height_range=(25.0, 40.0),
                      lost_time=0.5)
    k = env.unwrapped.model.n_lost
    hidden_in_cone = 0
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        run = 0 if info["visible"] else 1
        g = np.random.default_rng(seed)
        for _ in range(300):
            obs, _, term, trunc, info = env.step(_pursue(obs, 3, g))
            run = 0 if info["visible"] else run + 1
            hidden_in_cone += info["in_fov"] and not info["visible"]
            assert term == (run >= k)
            if term or trunc:
                break
    assert hidden_in_cone > 0


def test_buildings_are_per_episode_seeded_boxes():
    env = UAVChaseEnv(occlusion=True, building_height_range=(10.0, 20.0))
    env.reset(seed=5)
    b1 = env.unwrapped.buildings
    assert b1.ndim == 2 and b1.shape[1] == 5 and b1.shape[0] > 0
    assert (b1[:, 0] < b1[:, 2]).all() and (b1[:, 1] < b1[:, 3]).all()
    assert b1[:, 4].min() >= 10.0 and b1[:, 4].max() <= 20.0
    env.reset()
    b2 = env.unwrapped.buildings
    np.testing.assert_array_equal(b1[:, :4], b2[:, :4])  # footprints fixed by the config
    assert not np.array_equal(b1[:, 4], b2[:, 4])  # heights drawn per episode
    env.reset(seed=5)
    np.testing.assert_array_equal(env.unwrapped.buildings, b1)
    # Adding buildings shifts no other draw: the prey and the noise are the nadir env's.
    plain = UAVChaseEnv()
    o1, _ = plain.reset(seed=5)
    o2, _ = env.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    assert UAVChaseEnv(occlusion=True, scenario="random").unwrapped.buildings.shape == (0, 5)


# --------------------------------------------------------------------------- copies, vector env
CONFIGS = [
    {"camera": "body", "airframe": "fixed_wing"},
    {"camera": "gimbal", "occlusion": True, "fov_gated": True},
    {"camera": "gimbal", "airframe": "fixed_wing", "occlusion": True, "lost_time": 1.0},
    {"camera": "body", "airframe": "fixed_wing", "occlusion": True, "backend": "numpy"},
    {"camera": "gimbal", "occlusion": True, "max_range": 30.0, "lost_time": 1.0, "backend": "numpy"},
]


@pytest.mark.parametrize("kw", CONFIGS)
def test_pickled_and_copied_envs_continue_identically(kw):
    env = UAVChaseEnv(**kw)
    obs, _ = env.reset(seed=6)
    g = np.random.default_rng(1)
    for _ in range(15):
        obs, _, term, trunc, _ = env.step(_pursue(obs, env.action_space.shape[0], g))
        if term or trunc:
            obs, _ = env.reset()
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    actions = [_pursue(obs, env.action_space.shape[0], g) for _ in range(20)]
    ref = []
    for a in actions:
        ref.append(env.step(a))
        if ref[-1][2] or ref[-1][3]:
            break
    for twin in twins:
        np.testing.assert_array_equal(twin.unwrapped.buildings, env.unwrapped.buildings)
        for a, r in zip(actions, ref, strict=False):
            out = twin.step(a)
            np.testing.assert_array_equal(out[0], r[0])
            assert out[1:4] == r[1:4]
            for key in ("camera_dir", "visible", "line_of_sight_clear", "in_fov"):
                np.testing.assert_array_equal(out[4][key], r[4][key])
            if r[2] or r[3]:
                break


@pytest.mark.parametrize("kw", CONFIGS)
def test_vector_sub_env_i_is_the_single_env_seeded_seed_plus_i(kw):
    n, seed, steps = 3, 20, 90
    venv = UAVChaseVectorEnv(n, **kw)
    obs, info = venv.reset(seed=seed)
    singles = [UAVChaseEnv(**kw) for _ in range(n)]
    s_obs = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    for i in range(n):
        np.testing.assert_array_equal(obs[i], s_obs[i])
        np.testing.assert_array_equal(venv.buildings[i], singles[i].unwrapped.buildings)
    g = np.random.default_rng(2)
    pending = np.zeros(n, bool)
    resets = 0
    for _ in range(steps):
        a = np.stack([_pursue(o, venv.single_action_space.shape[0], g) for o in obs])
        obs, rew, term, trunc, info = venv.step(a)
        for i in range(n):
            if pending[i]:  # NEXT_STEP autoreset: this step is the reset
                o, _ = singles[i].reset()
                np.testing.assert_array_equal(obs[i], o)
                np.testing.assert_array_equal(venv.buildings[i], singles[i].unwrapped.buildings)
                resets += 1
                continue
            o, r, te, tr, inf = singles[i].step(a[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            for key in ("camera_dir", "visible", "line_of_sight_clear", "in_fov", "distance"):
                np.testing.assert_array_equal(info[key][i], inf[key])
        pending = term | trunc
    if kw.get("lost_time"):
        assert resets > 0  # autoresets were exercised


@pytest.mark.parametrize("kw", CONFIGS)
def test_passes_the_gymnasium_checker(kw):
    check_env(UAVChaseEnv(**kw), skip_render_check=True)


def test_envs_render_the_camera_and_buildings():
    env = UAVChaseEnv(render_mode="rgb_array", camera="gimbal", occlusion=True, airframe="fixed_wing")
    obs, _ = env.reset(seed=4)
    for _ in range(5):
        obs, *_ = env.step(np.array([0.0, 0.0, 0.0, 1.0, 0.0]))
    frame = env.unwrapped._frame()
    assert frame["buildings"].shape == env.unwrapped.buildings.shape
    np.testing.assert_array_equal(frame["camera_dir"], env.unwrapped.state.camera_dir[0])
    assert env.render().shape == (400, 640, 3)
    venv = UAVChaseVectorEnv(2, render_mode="rgb_array", camera="body", occlusion=True)
    venv.reset(seed=0)
    venv.step(np.ones((2, 3)))
    frames = venv.render()  # one per sub-env, each with its own buildings
    assert len(frames) == 2 and all(f.shape == (400, 640, 3) for f in frames)
    assert not np.array_equal(frames[0], frames[1])


def test_registered_ids_take_the_camera_fields():
    env = gym.make("uav_chase_env/HoverChase-v0", camera="gimbal", occlusion=True)
    assert env.action_space.shape == (5,)
    env.reset(seed=0)
    assert env.unwrapped.buildings.shape[0] > 0
    venv = gym.make_vec("uav_chase_env/HoverChase-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        camera="body")
    assert venv.single_observation_space.shape == (observation.obs_size(8, "body"),)


def test_evaluation_metrics_count_visible_steps():
    from baselines.evaluate import make_eval_env, run_episodes

    class Pursuit:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.stack([_pursue(o, 3) for o in obs]), state

    kw = {"occlusion": True, "building_height_range": (25.0, 40.0), "lost_time": math.inf,
          "episode_seconds": 20.0}
    seeds = [0, 1]
    episodes, _ = run_episodes(Pursuit(), make_eval_env("uav_chase_env/FixedWingChase-v0", 2, kw), seeds)
    hidden = 0
    for ep, seed in zip(episodes, seeds, strict=True):
        env = UAVChaseEnv(airframe="fixed_wing", **kw)
        obs, _ = env.reset(seed=seed)
        vis = []
        for _ in range(len(ep.in_fov)):
            obs, _, _, _, info = env.step(_pursue(obs, 3))
            vis.append(info["visible"])
            hidden += info["in_fov"] and not info["visible"]
        np.testing.assert_array_equal(ep.in_fov, vis)
    assert hidden > 0


# --------------------------------------------------------------------------- rendering
def test_footprint_polygon_is_the_ground_conic_of_the_cone():
    from uav_chase_env.rendering.geometry import footprint_polygon

    c = np.array([10.0, -5.0, 30.0])
    nadir = footprint_polygon(c, np.array([0.0, 0.0, -1.0]), 120.0, far=1e4)
    np.testing.assert_allclose(np.hypot(*(nadir - c[:2]).T), 30.0 * math.tan(math.radians(60.0)),
                               rtol=1e-12)
    for tilt, fov in ((20.0, 60.0), (50.0, 60.0), (70.0, 60.0)):  # ellipse, ellipse, open conic
        b = np.array([math.sin(math.radians(tilt)), 0.0, -math.cos(math.radians(tilt))])
        far = 400.0
        poly = footprint_polygon(c, b, fov, far)
        reach = np.hypot(*(poly - c[:2]).T)
        rim = reach < far - 1e-9
        v = np.column_stack([poly - c[:2], np.full(len(poly), -c[2])])
        angle = np.degrees(np.arccos(v @ b / np.linalg.norm(v, axis=1)))
        np.testing.assert_allclose(angle[rim], fov / 2, atol=1e-9)  # vertices on the cone's rim
        assert (tilt + fov / 2 < 90) == rim.all()  # clipped only where the rim passes the horizon
        centre = c[:2] + c[2] * math.tan(math.radians(tilt)) * np.array([1.0, 0.0])
        assert poly[:, 0].min() < centre[0] < poly[:, 0].max()  # around the boresight's ground point


def test_renderer_draws_buildings_by_height_and_the_blocked_line_of_sight():
    from uav_chase_env import ChaseConfig
    from uav_chase_env.rendering import ChaseRenderer
    from uav_chase_env.rendering import renderer as rmod

    cfg = ChaseConfig(occlusion=True)
    r = ChaseRenderer(cfg, "rgb_array", inset_m=0, supersample=1)
    boxes = np.array([[-50.0, -50.0, -20.0, -20.0, 30.0], [20.0, -50.0, 50.0, -20.0, 8.0],
                      [12.0, -5.0, 28.0, 5.0, 25.0]])
    base = {
        "t": 1.0, "step": 10, "chaser_pos": np.array([0.0, 0.0, 30.0]), "prey_pos": np.array([40.0, 0.0]),
        "fov_radius": 30.0 * math.tan(math.radians(60.0)), "in_fov": True, "buildings": boxes,
        "camera_dir": np.array([0.0, 0.0, -1.0]),
    }
    view_px = r.width / max(r.view_width_m, 2.5 * base["fov_radius"] * r.width / r.height)

    def px(x, y):
        return round(r.height / 2 - y * view_px), round(r.width / 2 + x * view_px)

    blocked = r.render(dict(base, line_of_sight_clear=False))
    clear = r.render(dict(base, line_of_sight_clear=True))
    tall, low = blocked[px(-35, -35)].astype(int), blocked[px(35, -35)].astype(int)
    assert tall.sum() < low.sum() - 60  # the taller building is darker
    on_ray = px(34, 0)  # on the chaser-prey line, past the box, short of the prey's icon
    near = lambda img: (np.abs(img[on_ray[0] - 1:on_ray[0] + 2, on_ray[1]].astype(int)  # noqa: E731
                               - rmod.BLOCKED_SIGHT).max(-1) < 40).any()
    assert near(blocked) and not near(clear)
    # A tilted camera draws its conic, not the nadir disc: the far side of the ellipse is green.
    tilted = r.render(dict(base, camera_dir=np.array([math.sin(0.5), 0.0, -math.cos(0.5)]),
                           line_of_sight_clear=True, buildings=boxes[:0]))
    nadir = r.render(dict(base, line_of_sight_clear=True, buildings=boxes[:0]))
    probe = px(-45, 0)  # inside the nadir disc (52 m), outside the tilted footprint
    assert not np.array_equal(tilted[probe], nadir[probe])


@pytest.mark.parametrize("name, env_id", [
    ("paper", "uav_chase_env/HoverChase-v0"), ("kalman", "uav_chase_env/HoverChase-v0"),
    ("naive", "uav_chase_env/HoverChase-v0"), ("orbit", "uav_chase_env/FixedWingChase-v0"),
    ("standoff", "uav_chase_env/FixedWingChase-v0"),
])
@pytest.mark.parametrize("cam", ["body", "gimbal"])
def test_classical_policies_run_with_the_real_camera(name, env_id, cam):
    """The observation grows by the camera's state; with the gimbal the policies' entries 3-4
    steer it (toward their predicted prey), with the body camera they emit 3 entries."""
    from baselines.registry import POLICIES

    env = gym.make(env_id, camera=cam, episode_seconds=4.0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (observation.obs_size(8) + len(observation.CAMERA_NAMES[cam]),)
    policy = POLICIES[name](env)
    tilts = []
    for _ in range(40):
        action, _ = policy.predict(obs)
        assert action.shape == env.action_space.shape
        obs, _, term, trunc, info = env.step(action)
        tilts.append(math.acos(-info["camera_dir"][2]))
        if term or trunc:
            break
    assert max(tilts) > 0.0  # the camera moved
