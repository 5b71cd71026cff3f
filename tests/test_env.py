"""The single env: API conformance, determinism, copying, bad input, episode end, tracking."""

import copy
import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uav_chase_env import UAVChaseEnv

from .conftest import FIXED, HOVER, IDS

VARIANTS = [
    {},
    {"delay": 1.0, "pos_noise_var": 20.0, "vel_noise_var": 20.0},
    {"dropout_prob": 0.1, "dropout_burst_mean": 0.5, "fov_gated": True, "delay_jitter": 0.2},
    {"scenario": "random", "wind_speed": 4.0, "gust_std": 1.0},
    {"scenario": "stop_and_go", "init_offset": 10.0, "init_heading_range": 30.0},
    {"scenario": "evasive", "history_len": 10, "delay": 0.0},
]
INFO_KEYS = {"chaser_pos", "chaser_vel", "prey_pos", "prey_vel", "in_fov", "fov_radius", "distance",
             "measurement_valid", "reward_terms"}


@pytest.mark.parametrize("kwargs", VARIANTS, ids=lambda k: ",".join(k) or "default")
@pytest.mark.parametrize("env_id", IDS, ids=["hover", "fixed_wing"])
def test_gymnasium_and_sb3_check_env(env_id, kwargs):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, **kwargs)
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(gym.make(env_id, **kwargs), warn=True)


def test_registration_is_idempotent_and_specs():
    import uav_chase_env

    uav_chase_env.register_envs()
    uav_chase_env.register_envs()
    for env_id in IDS:
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == 400
        assert spec.vector_entry_point.endswith("UAVChaseVectorEnv")
    assert gym.make(FIXED).unwrapped.config.airframe == "fixed_wing"


def test_info_keys_and_types(env_id):
    env = gym.make(env_id)
    _, info = env.reset(seed=0)
    assert INFO_KEYS <= set(info)
    _, r, _, _, info = env.step(env.action_space.sample())
    assert INFO_KEYS <= set(info)
    assert info["chaser_pos"].shape == (3,) and info["prey_pos"].shape == (2,)
    assert isinstance(info["in_fov"], bool) and isinstance(info["measurement_valid"], bool)
    assert info["fov_radius"] == pytest.approx(info["chaser_pos"][2] * math.tan(math.radians(60)))
    assert info["in_fov"] == (info["distance"] <= info["fov_radius"])
    assert info["distance"] == pytest.approx(np.hypot(*(info["chaser_pos"][:2] - info["prey_pos"])))
    w = env.unwrapped.config.reward_weights
    assert r == pytest.approx(sum(w[k] * v for k, v in info["reward_terms"].items()))


def _rollout(env, seed, steps, episodes=2):
    out = []
    rng = np.random.default_rng(123)
    obs, _ = env.reset(seed=seed)
    out.append(obs)
    for _ in range(episodes):
        for _ in range(steps):
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            out.append(np.r_[obs, r, info["prey_pos"]])
            if term or trunc:
                break
        obs, _ = env.reset()
        out.append(obs)
    return np.concatenate([np.ravel(o) for o in out])


@pytest.mark.parametrize(
    "kwargs", VARIANTS[:3] + VARIANTS[5:], ids=["default", "noisy", "dropouts", "evasive"]
)
def test_seeded_determinism_across_episodes(env_id, kwargs):
    a = _rollout(gym.make(env_id, **kwargs), 5, 120)
    b = _rollout(gym.make(env_id, **kwargs), 5, 120)
    c = _rollout(gym.make(env_id, **kwargs), 6, 120)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_reset_with_seed_restarts_the_sequence():
    env = gym.make(HOVER)
    o1, _ = env.reset(seed=3)
    env.reset()
    o2, _ = env.reset()
    o3, _ = env.reset(seed=3)
    np.testing.assert_array_equal(o1, o3)
    assert not np.array_equal(o1, o2)


@pytest.mark.parametrize("seed", [True, 1.5, "3", -1])
def test_bad_seeds_are_refused_and_change_nothing(seed):
    """The seed rule of the vector env and the game: an integer >= 0, never a bool."""
    env, twin = gym.make(HOVER), gym.make(HOVER)
    env.reset(seed=3)
    twin.reset(seed=3)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=seed)
    a = np.full(3, 0.3, dtype=np.float32)
    np.testing.assert_array_equal(env.step(a)[0], twin.step(a)[0])


def test_numpy_integer_seeds_seed_as_ints():
    env = gym.make(HOVER)
    np.testing.assert_array_equal(env.reset(seed=np.int64(3))[0], env.reset(seed=3)[0])
    np.testing.assert_array_equal(env.reset(seed=np.uint32(4))[0], env.reset(seed=4)[0])


def test_uses_no_global_random_state():
    np.random.seed(0)  # noqa: NPY002  (the global state must not matter)
    import random

    random.seed(0)
    a = _rollout(gym.make(HOVER, dropout_prob=0.1), 1, 50)
    np.random.seed(99)  # noqa: NPY002
    random.seed(99)
    b = _rollout(gym.make(HOVER, dropout_prob=0.1), 1, 50)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copy_mid_episode_continues_identically(env_id, how):
    env = gym.make(env_id, scenario="evasive", dropout_prob=0.1)
    env.reset(seed=11)
    acts = np.random.default_rng(0).uniform(-1, 1, (250, 3)).astype(np.float32)
    for a in acts[:40]:
        env.step(a)
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    for a in acts[40:]:
        r1 = env.step(a)
        r2 = twin.step(a)
        np.testing.assert_array_equal(r1[0], r2[0])
        assert r1[1:4] == r2[1:4]
        if r1[2] or r1[3]:
            break
    np.testing.assert_array_equal(env.reset()[0], twin.reset()[0])


@pytest.mark.parametrize(
    "action, msg",
    [
        (np.array([np.nan, 0, 0], np.float32), "NaN or inf"),
        (np.array([0, np.inf, 0], np.float32), "NaN or inf"),
        (np.zeros(2, np.float32), "shape"),
        (np.zeros((1, 3), np.float32), "shape"),
        ("left", "numeric"),
    ],
)
def test_bad_actions_raise_before_any_state_change(action, msg):
    env = gym.make(HOVER)
    env.reset(seed=0)
    env.step(np.zeros(3, np.float32))
    twin = copy.deepcopy(env)
    with pytest.raises(ValueError, match=msg):
        env.unwrapped.step(action)
    a = np.array([0.1, 0.2, 0.0], np.float32)
    np.testing.assert_array_equal(env.step(a)[0], twin.step(a)[0])


def test_out_of_range_actions_are_clipped():
    e1, e2 = gym.make(HOVER), gym.make(HOVER)
    e1.reset(seed=0)
    e2.reset(seed=0)
    o1 = e1.step(np.array([7.0, -3.0, 2.0], np.float32))[0]
    o2 = e2.step(np.array([1.0, -1.0, 1.0], np.float32))[0]
    np.testing.assert_array_equal(o1, o2)


def test_step_before_reset_and_after_end_raise():
    env = UAVChaseEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))
    env = UAVChaseEnv(episode_seconds=0.5)
    env.reset(seed=0)
    for _ in range(5):
        *_, trunc, _ = env.step(np.zeros(3))
    assert trunc
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))


def test_terminates_after_lost_time_out_of_view(env_id):
    env = gym.make(env_id, lost_time=2.0)
    env.reset(seed=0)
    away = np.array([-1.0, -1.0, -1.0], np.float32)  # fly away south-west, low
    out_steps = 0
    for _ in range(400):
        _, _, term, trunc, info = env.step(away)
        out_steps = 0 if info["in_fov"] else out_steps + 1
        if term:
            break
    assert term and not trunc and out_steps == 20


def test_waypoint_action_helpers(env_id):
    env = gym.make(env_id)
    _, info = env.reset(seed=0)
    u = env.unwrapped
    wp = np.r_[info["chaser_pos"][:2] + [12.0, -30.0], 40.0]
    a = u.waypoint_to_action(wp)
    assert a.dtype == np.float32 and a.shape == (3,)
    np.testing.assert_allclose(u.action_to_waypoint(a), wp, atol=1e-4)
    np.testing.assert_allclose(u.waypoint_to_action([12.0, -30.0, 40.0], origin=(0, 0)), a, atol=1e-6)
    with pytest.raises(ValueError, match="waypoint"):
        u.waypoint_to_action([1.0, np.nan, 30.0])
    for bad in ((np.nan, 0.0), (1.0, 2.0, 3.0), "xy"):
        with pytest.raises(ValueError, match="origin"):
            u.waypoint_to_action(wp, origin=bad)


def test_zero_delay_noise_free_tracking_converges_at_eigenvalue_rate():
    """Law (7) with the true state (zero delay, no noise): the planar error obeys the linear
    error system of docs/model.md ("Closed-loop error and its eigenvalues") exactly and decays
    at |lambda| = 0.938 per step."""
    T, tx, tv = 0.1, 0.25, 0.5
    t = np.arange(500) * T
    track = np.stack([12.0 * t, 4.0 * t], 1)  # constant velocity (12, 4) m/s
    env = gym.make(HOVER, delay=0.0, pos_noise_var=0.0, vel_noise_var=0.0, init_offset=1.5,
                   scenario="replay", prey_trajectory=track, episode_seconds=30.0, max_episode_steps=300)
    obs, info = env.reset(seed=2)
    dx = info["chaser_pos"][:2] - info["prey_pos"]
    dv = info["chaser_vel"][:2] - info["prey_vel"]
    errs = [np.linalg.norm(dx)]
    for _ in range(250):
        rel, vel = obs[8:10].astype(np.float64), obs[10:12].astype(np.float64)
        wp_rel = rel + tx * vel  # x_ref - x_c = (x_p - x_c) + tau_x v_p (a_p = 0)
        a = env.unwrapped.waypoint_to_action(np.r_[wp_rel, 30.0], origin=(0, 0))
        obs, _, _, _, info = env.step(a)
        # predicted error recursion
        dx, dv = dx + T * dv, -(T / (tx * tv)) * dx + (1 - T / tv) * dv
        np.testing.assert_allclose(info["chaser_pos"][:2] - info["prey_pos"], dx, atol=1e-3)
        errs.append(np.linalg.norm(info["chaser_pos"][:2] - info["prey_pos"]))
    errs = np.array(errs)
    # envelope decay: max error over successive 40-step windows shrinks by ~0.938^40
    w1, w2 = errs[20:60].max(), errs[60:100].max()
    assert w2 / w1 == pytest.approx(0.938**40, rel=0.35)
    assert errs[-1] < 1e-3


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    env_id=st.sampled_from(IDS),
    noise=st.sampled_from([0.0, 5.0, 1e4, 1e7]),
    dropout=st.floats(0.0, 1.0),
    gated=st.booleans(),
    scenario=st.sampled_from(["paper", "random", "stop_and_go", "evasive"]),
    delay_steps=st.integers(0, 20),
    seed=st.integers(0, 2**31 - 1),
    actions=st.lists(st.lists(st.floats(-1e6, 1e6), min_size=3, max_size=3), min_size=1, max_size=30),
)
def test_observation_stays_in_space(env_id, noise, dropout, gated, scenario, delay_steps, seed, actions):
    env = gym.make(env_id, pos_noise_var=noise, vel_noise_var=noise, dropout_prob=dropout,
                   fov_gated=gated, scenario=scenario, delay=0.1 * delay_steps, lost_time=1e9)
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    for a in actions:
        obs, r, *_ = env.step(np.array(a, np.float32))
        assert env.observation_space.contains(obs), obs
        assert np.isfinite(r)


def test_the_ids_airframe_holds_with_a_config():
    from uav_chase_env import ChaseConfig

    with pytest.raises(ValueError, match="airframe='hover' contradicts.*'fixed_wing'"):
        gym.make(FIXED, config=ChaseConfig(delay=1.0))
    fw = gym.make(FIXED, config=ChaseConfig.from_kwargs("fixed_wing", delay=1.0), fov_deg=100.0)
    assert fw.unwrapped.config.airframe == "fixed_wing" and fw.unwrapped.config.delay == 1.0
    assert fw.unwrapped.config.fov_deg == 100.0
    assert gym.make(HOVER, config=ChaseConfig(delay=1.0)).unwrapped.config.airframe == "hover"
    # Constructed directly, the config's own airframe is used.
    assert UAVChaseEnv(config=ChaseConfig.from_kwargs("fixed_wing")).config.airframe == "fixed_wing"
    with pytest.raises(ValueError, match="ChaseConfig"):
        gym.make(HOVER, config={"delay": 1.0})


@pytest.mark.parametrize("options, msg", [
    ("garbage", "options must be a dict"), (5, "options must be a dict"),
    ([("prey_trajectory", None)], "options must be a dict"), ({"warp": 9}, "unknown reset option.*'warp'"),
])
def test_reset_options_must_be_a_dict_of_known_keys(options, msg):
    env = gym.make(HOVER)
    env.reset(seed=0)
    env.step(np.zeros(3, np.float32))
    before = env.unwrapped.state.chaser_pos.copy()
    with pytest.raises(ValueError, match=msg):
        env.reset(options=options)
    np.testing.assert_array_equal(before, env.unwrapped.state.chaser_pos)


@pytest.mark.parametrize("action", [np.ones(3, bool), np.array([0.1 + 1j, 0, 0]), [True, False, True],
                                    np.array(["0.1", "0", "0"]), np.array([0.1, None, 0.0], dtype=object)])
def test_non_real_actions_are_refused(action):
    env = gym.make(HOVER)
    env.reset(seed=0)
    twin = copy.deepcopy(env)
    with pytest.raises(ValueError, match="numeric.*dtype"):
        env.step(action)
    with pytest.raises(ValueError, match="numeric.*dtype"):
        env.unwrapped.action_to_waypoint(action)
    a = np.array([0.5, -0.25, 1.0])
    for dtype in (np.float32, np.float64, np.int64, np.float16):  # real numbers still act
        np.testing.assert_array_equal(env.step(a.astype(dtype))[0], twin.step(a.astype(dtype))[0])
