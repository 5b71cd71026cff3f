"""The native vector env reproduces SyncVectorEnv of the single env exactly, across autoresets."""

import importlib.util
import types

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from uav_chase_env import UAVChaseVectorEnv

from .conftest import FIXED, HOVER

CONFIGS = [
    (HOVER, {}),
    (FIXED, {}),
    (FIXED, {"scenario": "evasive", "dropout_prob": 0.2, "fov_gated": True, "delay_jitter": 0.2}),
    (HOVER, {"scenario": "random", "wind_speed": 3.0, "gust_std": 1.0, "lost_time": 1.0}),
    (HOVER, {"scenario": "stop_and_go", "init_offset": 20.0, "delay": 1.0, "episode_seconds": 8.0}),
]


def _pair(env_id, kwargs, mode, n):
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                       autoreset_mode=mode, **kwargs)
    sync = gym.vector.SyncVectorEnv([lambda: gym.make(env_id, **kwargs) for _ in range(n)],
                                    autoreset_mode=mode)
    return vec, sync


_NUMBA = pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba not installed")


@pytest.mark.parametrize("backend", ["numpy", pytest.param("numba", marks=_NUMBA)])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next", "same"])
@pytest.mark.parametrize(
    "env_id, kwargs", CONFIGS, ids=["hover", "fw", "fw-evasive-gated", "random-wind", "stopgo"]
)
def test_matches_sync_vector_env_across_autoresets(env_id, kwargs, mode, backend):
    n = 3
    vec, sync = _pair(env_id, dict(kwargs, backend=backend), mode, n)
    assert isinstance(vec.unwrapped, UAVChaseVectorEnv)
    assert vec.metadata["autoreset_mode"] == mode
    o1, i1 = vec.reset(seed=7)
    o2, i2 = sync.reset(seed=7)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(i1["prey_pos"], i2["prey_pos"])
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(500):
        a = (0.3 * rng.uniform(-1, 1, (n, 3))).astype(np.float32)
        r1, r2 = vec.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        for key in ("chaser_pos", "prey_pos", "in_fov", "distance", "measurement_valid"):
            np.testing.assert_array_equal(r1[4][key], r2[4][key])
        np.testing.assert_array_equal(r1[4]["reward_terms"]["fov_cost"], r2[4]["reward_terms"]["fov_cost"])
        done = r1[2] | r1[3]
        if mode == AutoresetMode.SAME_STEP and done.any():
            for i in np.flatnonzero(done):
                np.testing.assert_array_equal(r1[4]["final_obs"][i], r2[4]["final_obs"][i])
                assert r1[4]["final_info"]["distance"][i] == r2[4]["final_info"]["distance"][i]
            for key in ("_distance", "_in_fov"):  # the final info's keys where an episode ended
                np.testing.assert_array_equal(r1[4]["final_info"][key], r2[4]["final_info"][key])
            np.testing.assert_array_equal(r1[4]["final_info"]["reward_terms"]["_in_view"],
                                          r2[4]["final_info"]["reward_terms"]["_in_view"])
        ended += done.sum()
        assert vec.observation_space.contains(r1[0])
    assert ended >= 2  # the comparison crossed autoresets


def test_seed_list_and_replay_option():
    track = np.stack([np.linspace(0, 100, 200), np.linspace(0, 20, 200)], 1)
    vec = UAVChaseVectorEnv(num_envs=2, max_episode_steps=400)
    obs, info = vec.reset(seed=[5, 9], options={"prey_trajectory": track})
    single = gym.make(HOVER)
    so, _ = single.reset(seed=9, options={"prey_trajectory": track})
    np.testing.assert_array_equal(obs[1], so)
    np.testing.assert_allclose(info["prey_pos"], track[[0, 0]])
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=[1, 2, 3])
    # Any mapping of options is honoured, as the single env honours it.
    proxy = types.MappingProxyType({"prey_trajectory": track})
    np.testing.assert_array_equal(vec.reset(seed=[5, 9], options=proxy)[1]["prey_pos"], track[[0, 0]])


@pytest.mark.parametrize("seed", [1.5, True, "5", {1, 2}, -1, [1, 2.5], [1, True], [1, -2],
                                  np.zeros((2, 1), int)])
def test_bad_seeds_are_refused_and_change_nothing(seed):
    vec, twin = UAVChaseVectorEnv(num_envs=2), UAVChaseVectorEnv(num_envs=2)
    vec.reset(seed=3)
    twin.reset(seed=3)
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=seed)
    a = np.full((2, 3), 0.3)
    np.testing.assert_array_equal(vec.step(a)[0], twin.step(a)[0])


def test_seed_arrays_and_numpy_integers_seed_as_ints():
    vec = UAVChaseVectorEnv(num_envs=2)
    obs, _ = vec.reset(seed=np.array([5, 9]))
    np.testing.assert_array_equal(obs, vec.reset(seed=[5, 9])[0])
    np.testing.assert_array_equal(obs, vec.reset(seed=(np.int64(5), 9))[0])
    np.testing.assert_array_equal(vec.reset(seed=np.int32(5))[0], vec.reset(seed=5)[0])


def test_reset_mask_in_disabled_mode():
    vec = UAVChaseVectorEnv(num_envs=3, autoreset_mode="Disabled", episode_seconds=1.0)
    vec.reset(seed=0)
    for _ in range(10):
        *_, trunc, _ = vec.step(np.zeros((3, 3), np.float32))
    assert trunc.all()
    with pytest.raises(RuntimeError, match="reset them first"):
        vec.step(np.zeros((3, 3), np.float32))
    obs, _ = vec.reset(options={"reset_mask": np.array([True, False, True])})
    with pytest.raises(RuntimeError, match=r"\[1\]"):
        vec.step(np.zeros((3, 3), np.float32))
    # sub-env 0's second episode == a single env's second episode
    single = gym.make(HOVER, episode_seconds=1.0)
    single.reset(seed=0)
    so, _ = single.reset()
    np.testing.assert_array_equal(obs[0], so)


@pytest.mark.parametrize("backend", ["numpy", pytest.param("numba", marks=_NUMBA)])
def test_a_terminated_sub_env_waits_for_its_reset_in_disabled_mode(backend):
    """Not only a truncated one: stepping a sub-env whose prey was lost is refused too, as the
    single env refuses a step after its episode ended."""
    vec = UAVChaseVectorEnv(num_envs=2, autoreset_mode="Disabled", lost_time=0.5, backend=backend)
    vec.reset(seed=0)
    away = np.array([[1.0, 1.0, -1.0], [0.0, 0.0, 0.0]], np.float32)  # sub-env 0 flies off, low
    for _ in range(300):
        _, _, term, trunc, _ = vec.step(away)
        if term[0]:
            break
    assert term[0] and not trunc[0] and not term[1]
    with pytest.raises(RuntimeError, match=r"sub-envs \[0\] have ended.*reset them first"):
        vec.step(away)
    vec.reset(options={"reset_mask": np.array([True, False])})
    vec.step(away)


_LAST_INF = np.zeros((4, 3), dtype=np.float32)
_LAST_INF[3, 2] = np.inf


@pytest.mark.parametrize("backend", ["numpy", pytest.param("numba", marks=_NUMBA)])
@pytest.mark.parametrize(
    "actions, msg",
    [(np.zeros((2, 3)), "shape"), (np.full((4, 3), np.nan), "NaN"), (np.zeros(3), "shape"),
     (_LAST_INF, "NaN or inf"), ([["a", 0, 0]] * 4, "numeric")],
)
def test_bad_batched_actions(actions, msg, backend):
    vec = UAVChaseVectorEnv(num_envs=4, backend=backend)
    vec.reset(seed=0)
    before = vec.state.chaser_pos.copy()
    with pytest.raises(ValueError, match=msg):
        vec.step(actions)
    np.testing.assert_array_equal(before, vec.state.chaser_pos)


@pytest.mark.parametrize("kwargs, msg", [
    ({"num_envs": 0}, "num_envs"),
    ({"num_envs": 2, "autoreset_mode": "sometimes"}, "autoreset_mode"),
    ({"num_envs": 2, "max_episode_steps": 0}, "max_episode_steps"),
    ({"num_envs": 2, "delay": 0.33}, "delay"),
])
def test_bad_constructor_args(kwargs, msg):
    with pytest.raises(ValueError, match=msg):
        UAVChaseVectorEnv(**kwargs)


def test_waypoint_helpers_batched():
    vec = UAVChaseVectorEnv(num_envs=3)
    _, info = vec.reset(seed=1)
    wp = np.c_[info["chaser_pos"][:, :2] + [[5.0, 0.0]], np.full(3, 35.0)]
    a = vec.waypoint_to_action(wp)
    assert a.shape == (3, 3) and a.dtype == np.float32
    np.testing.assert_allclose(vec.action_to_waypoint(a), wp, atol=1e-4)
    rel = vec.waypoint_to_action(wp - np.c_[info["chaser_pos"][:, :2], np.zeros(3)], origin=(0.0, 0.0))
    np.testing.assert_allclose(rel, a, atol=1e-6)
    for bad, why in (((np.nan, 0.0), "NaN or inf"), ((1.0, 2.0, 3.0), r"shape \(3,\)"), ("xy", "origin")):
        with pytest.raises(ValueError, match=why):
            vec.waypoint_to_action(wp, origin=bad)


def test_state_memory_is_linear_in_n():
    a = UAVChaseVectorEnv(num_envs=10).state.nbytes()
    b = UAVChaseVectorEnv(num_envs=40).state.nbytes()
    assert b / a == pytest.approx(4.0, rel=0.02)


@pytest.mark.parametrize("backend", ["numpy", pytest.param("numba", marks=_NUMBA)])
@pytest.mark.parametrize("actions", [np.ones((4, 3), bool), np.zeros((4, 3), complex)])
def test_non_real_batched_actions_are_refused(actions, backend):
    vec = UAVChaseVectorEnv(num_envs=4, backend=backend)
    vec.reset(seed=0)
    before = vec.state.chaser_pos.copy()
    with pytest.raises(ValueError, match="numeric.*dtype"):
        vec.step(actions)
    np.testing.assert_array_equal(before, vec.state.chaser_pos)


def test_vector_reset_options_and_airframe_are_validated():
    from uav_chase_env import ChaseConfig

    vec = UAVChaseVectorEnv(num_envs=2)
    vec.reset(seed=0)
    for bad in ("garbage", 5):
        with pytest.raises(ValueError, match="options must be a dict"):
            vec.reset(options=bad)
    with pytest.raises(ValueError, match="unknown reset option.*'warp'"):
        vec.reset(options={"warp": 1})
    with pytest.raises(ValueError, match="contradicts"):
        gym.make_vec(FIXED, num_envs=2, vectorization_mode="vector_entry_point", config=ChaseConfig())
    with pytest.raises(ValueError, match="episode_seconds"):
        gym.make_vec(HOVER, num_envs=2, vectorization_mode="vector_entry_point", dt=1e-7)


@pytest.mark.parametrize("backend", ["numpy", pytest.param("numba", marks=_NUMBA)])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED],
                         ids=["next", "same", "disabled"])
def test_a_track_given_to_some_sub_envs_stays_theirs(mode, backend):
    """Replaying a track in the sub-envs of a masked reset leaves the others on their route,
    through their later resets and autoresets (as SyncVectorEnv's single envs do)."""
    track = np.c_[np.arange(15.0), np.zeros(15)]  # 14 steps
    vec, sync = _pair(HOVER, {"episode_seconds": 3.0, "backend": backend}, mode, 3)
    for env in (vec, sync):
        env.reset(seed=0)
        env.reset(options={"reset_mask": np.array([True, False, False]), "prey_trajectory": track})
    for k in range(70):
        a = np.full((3, 3), 0.1 * (k % 3), dtype=np.float32)
        r1, r2 = vec.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        done = r1[2] | r1[3]
        if mode == AutoresetMode.DISABLED and done.any():
            for env in (vec, sync):
                env.reset(options={"reset_mask": done})


def test_info_at_is_one_sub_envs_info_as_its_single_env_gives_it():
    from uav_chase_env.core.observation import info_at

    info = {"d": np.array([1.5, 2.5]), "_d": np.array([True, True]), "flag": np.array([True, False]),
            "pos": np.arange(6.0).reshape(2, 3), "terms": {"a": np.array([0.1, 0.2]), "_a": np.ones(2, bool)},
            "final_info": {"d": np.zeros(2)}, "final_obs": np.zeros((2, 4))}
    got = info_at(info, 1)
    assert got.keys() == {"d", "flag", "pos", "terms"} and got["terms"] == {"a": 0.2}
    assert type(got["d"]) is float and got["d"] == 2.5 and got["flag"] is False
    np.testing.assert_array_equal(got["pos"], [3.0, 4.0, 5.0])
    got["pos"][0] = -1.0  # a copy
    assert info["pos"][1, 0] == 3.0
