"""The SB3 VecEnv adapter over the native vector env matches SB3's DummyVecEnv over single envs."""

from __future__ import annotations

import numpy as np
import pytest

from train.vec_adapter import ChaseVecEnv, make_vec_env, mix_groups

KW = {"episode_seconds": 5.0, "lost_time": 0.3}  # short episodes: truncations and terminations


def _rollout(venv, steps, seed=7):
    rng = np.random.default_rng(seed)
    venv.seed(3)
    out = [venv.reset()]
    for _ in range(steps):
        a = rng.uniform(-1, 1, size=(venv.num_envs, 3)).astype(np.float32)
        a[0] = (-1.0, -1.0, -1.0)  # flies off at low altitude: the prey is lost (termination)
        obs, rew, done, infos = venv.step(a)
        term = [(i, info["terminal_observation"], info["TimeLimit.truncated"]) for i, info in enumerate(infos)
                if "terminal_observation" in info]
        out.append((obs, rew, done, term))
    return out


@pytest.mark.parametrize("env_id", ["HoverChase-v0", "FixedWingChase-v0"])
def test_native_matches_dummy(env_id):
    native = make_vec_env(env_id, 3, env_kwargs=KW, kind="native")
    dummy = make_vec_env(env_id, 3, env_kwargs=KW, kind="dummy")
    a, b = _rollout(native, 110), _rollout(dummy, 110)
    np.testing.assert_allclose(a[0], b[0], rtol=1e-6, atol=1e-5)
    n_trunc = n_term = 0
    for (o1, r1, d1, t1), (o2, r2, d2, t2) in zip(a[1:], b[1:], strict=True):
        np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-4)
        np.testing.assert_allclose(r1, r2, rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(d1, d2)
        assert [(i, tr) for i, _, tr in t1] == [(i, tr) for i, _, tr in t2]
        for (_, f1, _), (_, f2, _) in zip(t1, t2, strict=True):
            np.testing.assert_allclose(f1, f2, rtol=1e-6, atol=1e-4)
        n_trunc += sum(tr for _, _, tr in t1)
        n_term += sum(not tr for _, _, tr in t1)
    assert n_trunc + n_term > 0
    if env_id == "HoverChase-v0":  # the hover chaser really flies off: terminations too
        assert n_term > 0 and n_trunc > 0
    assert r1.dtype == np.float32 and d1.dtype == bool
    assert native.step_calls == 110 and native.step_seconds > 0


def test_seeds_are_seed_plus_i():
    v = make_vec_env("HoverChase-v0", 3, seed=10, kind="native")
    single = make_vec_env("HoverChase-v0", 1, seed=12, kind="native")
    np.testing.assert_array_equal(v.reset()[2], single.reset()[0])


def test_mix_splits_sub_envs_over_settings():
    mix = [{}, {"delay": 1.0}, {"pos_noise_var": 0.0}]
    v = make_vec_env("HoverChase-v0", 5, seed=20, env_kwargs={"episode_seconds": 2.0}, mix=mix)
    assert [sl.stop - sl.start for sl in v.slices] == [2, 2, 1]
    obs = v.reset()
    a = np.full((5, 3), 0.1, np.float32)
    for _ in range(25):  # across the truncation at 20 steps
        obs, rew, done, infos = v.step(a)
    # Sub-env i is the single env of its setting seeded 20 + i.
    for i, kw in [(1, {}), (2, {"delay": 1.0}), (4, {"pos_noise_var": 0.0})]:
        single = make_vec_env("HoverChase-v0", 1, seed=20 + i, env_kwargs={"episode_seconds": 2.0, **kw})
        single.reset()
        for _ in range(25):
            o, *_ = single.step(a[:1])
        np.testing.assert_allclose(obs[i], o[0], rtol=1e-6, atol=1e-5)
    with pytest.raises(ValueError, match="at least as many"):
        make_vec_env("HoverChase-v0", 2, mix=mix)
    with pytest.raises(ValueError, match="native"):
        make_vec_env("HoverChase-v0", 3, mix=mix, kind="dummy")


def test_fixed_seeds_replay_the_same_episodes():
    v = ChaseVecEnv("HoverChase-v0", 2, KW, info_keys=("in_fov", "norm_distance"), fixed_seeds=[5, 6])
    first = v.reset()
    v.step(np.ones((2, 3), np.float32))
    obs, _, _, infos = v.step(np.ones((2, 3), np.float32))
    assert set(infos[0]) >= {"in_fov", "norm_distance"}
    assert isinstance(infos[0]["in_fov"], bool)
    np.testing.assert_array_equal(v.reset(), first)


def test_attribute_access():
    v = make_vec_env("HoverChase-v0", 2)
    assert v.get_attr("render_mode") == [None, None]
    assert v.env_is_wrapped(object) == [False, False]
    assert v.get_attr("num_envs", indices=[1]) == [2]


def test_attributes_and_methods_are_those_of_each_sub_envs_setting():
    v = make_vec_env("HoverChase-v0", 4, mix=[{"delay": 0.3}, {"delay": 1.0}])
    assert [c.delay for c in v.get_attr("config")] == [0.3, 0.3, 1.0, 1.0]
    assert [c.delay for c in v.get_attr("config", indices=[3])] == [1.0]
    v.set_attr("marker", 7, indices=[3])  # sub-envs 2 and 3 share one batched env
    assert v.get_attr("marker", indices=[2, 3]) == [7, 7] and not hasattr(v.venvs[0], "marker")
    assert v.env_method("waypoint_to_action", np.zeros((2, 3)), indices=[0, 2])[1].shape == (2, 3)


def test_set_options_reach_the_reset_as_in_dummy():
    track = np.stack([np.linspace(0, 100, 200), np.zeros(200)], 1)
    obs = {}
    for kind in ("native", "dummy"):
        v = make_vec_env("HoverChase-v0", 2, seed=0, kind=kind)
        v.set_options({"prey_trajectory": track})
        obs[kind] = v.reset()
    np.testing.assert_array_equal(obs["native"], obs["dummy"])
    v = make_vec_env("HoverChase-v0", 4, seed=0, mix=[{}, {"delay": 1.0}])
    v.set_options([{"prey_trajectory": track}, {}, {}, {}])  # sub-envs 0 and 1 are one batched env
    with pytest.raises(ValueError, match="same reset options"):
        v.reset()


def test_images_are_one_per_sub_env():
    v = make_vec_env("HoverChase-v0", 3, seed=0, render_mode="rgb_array", mix=[{}, {"delay": 1.0}])
    v.reset()
    frames = v.get_images()
    assert len(frames) == 3 and all(f.shape == frames[0].shape and f.dtype == np.uint8 for f in frames)
    assert v.render().ndim == 3  # SB3 tiles them


def test_bad_arguments():
    with pytest.raises(ValueError, match="vec env kind"):
        make_vec_env("HoverChase-v0", 2, kind="ray")
    with pytest.raises(ValueError, match="n_envs"):
        make_vec_env("HoverChase-v0", 0)
    with pytest.raises(ValueError, match="unknown env"):
        make_vec_env("Pong-v5", 1)
    with pytest.raises(ValueError, match="info key"):
        ChaseVecEnv("HoverChase-v0", 1, info_keys=("prey_pos",))


@pytest.mark.parametrize("env_id", ["HoverChase-v0", "FixedWingChase-v0"])
def test_compiled_blocks_path_matches_the_numpy_step(env_id):
    """On the compiled backend the adapter reads the same-step kernel's arrays, with no info
    dicts; on NumPy it reads the vector env's step. Same observations, rewards, dones and
    per-sub-env info entries across episode ends."""
    runs = {}
    for backend in ("numba", "numpy"):
        env = ChaseVecEnv(env_id, 6, env_kwargs={"backend": backend, "episode_seconds": 2.0},
                          info_keys=("in_fov", "norm_distance"))
        env.seed(5)
        out = [env.reset()]
        rng = np.random.default_rng(2)
        for _ in range(50):
            env.step_async(rng.uniform(-1, 1, (6, env.action_space.shape[0])).astype(np.float32))
            obs, rew, done, infos = env.step_wait()
            out.append((obs, rew, done, infos))
        runs[backend] = out
    np.testing.assert_array_equal(runs["numba"][0], runs["numpy"][0])
    ended = 0
    for (o1, r1, d1, i1), (o2, r2, d2, i2) in zip(runs["numba"][1:], runs["numpy"][1:], strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for a, b in zip(i1, i2, strict=True):
            assert a.keys() == b.keys()
            assert a["in_fov"] == b["in_fov"]
            assert a["norm_distance"] == pytest.approx(b["norm_distance"], rel=1e-9)
            if "terminal_observation" in a:
                np.testing.assert_array_equal(a["terminal_observation"], b["terminal_observation"])
                assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"]
        ended += int(d1.sum())
    assert ended >= 6  # the comparison crossed episode ends


@pytest.mark.parametrize("kind", ["native", "dummy"])
def test_a_time_limit_among_the_env_kwargs_truncates_as_in_gym_make(kind):
    v = make_vec_env("HoverChase-v0", 2, seed=0, env_kwargs={"max_episode_steps": 10}, kind=kind)
    v.reset()
    for t in range(1, 11):
        _, _, done, infos = v.step(np.zeros((2, 3), np.float32))
        assert done.all() == (t == 10)
    assert infos[0]["TimeLimit.truncated"] is True


def _same_info(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key, va in a.items():
        if isinstance(va, dict):
            assert va == pytest.approx(b[key], rel=1e-9, abs=1e-12)
        elif isinstance(va, np.ndarray):
            np.testing.assert_allclose(va, b[key], rtol=1e-9, atol=1e-9)
        else:
            assert type(va) is type(b[key]) and va == pytest.approx(b[key], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_reset_infos_are_each_sub_envs_last_reset_info_as_in_dummy(backend):
    """``reset_infos[i]`` is sub-env i's info from its last reset or autoreset, as DummyVecEnv
    keeps it (the single env's reset info)."""
    kw = {**KW, "backend": backend}
    runs = {}
    for kind in ("native", "dummy"):
        v = make_vec_env("HoverChase-v0", 3, seed=4, env_kwargs=kw, kind=kind)
        v.reset()
        history = [list(v.reset_infos)]
        rng = np.random.default_rng(1)
        for _ in range(60):
            a = rng.uniform(-1, 1, (3, 3)).astype(np.float32)
            a[0] = (-1.0, -1.0, -1.0)
            _, _, done, _ = v.step(a)
            history.append((done.copy(), [dict(d) for d in v.reset_infos]))
        runs[kind] = history
    for a, b in zip(runs["native"][0], runs["dummy"][0], strict=True):
        _same_info(a, b)
    ended = 0
    for (d1, r1), (d2, r2) in zip(runs["native"][1:], runs["dummy"][1:], strict=True):
        np.testing.assert_array_equal(d1, d2)
        for a, b in zip(r1, r2, strict=True):
            _same_info(a, b)
        ended += int(d1.sum())
    assert ended > 0
    assert runs["native"][-1][1][0]["time"] == 0.0  # a reset info, not a step's


def test_reset_infos_of_a_mix_are_those_of_each_setting():
    mix = [{}, {"delay": 1.0}]
    native = make_vec_env("HoverChase-v0", 4, seed=4, env_kwargs=KW, mix=mix)
    dummies = [make_vec_env("HoverChase-v0", 2, seed=4 + 2 * g, env_kwargs={**KW, **m}, kind="dummy")
               for g, m in enumerate(mix)]
    for v in (native, *dummies):
        v.reset()
    rng = np.random.default_rng(3)
    for _ in range(40):
        a = rng.uniform(-1, 1, (4, 3)).astype(np.float32)
        native.step(a)
        dummies[0].step(a[:2])
        dummies[1].step(a[2:])
        want = dummies[0].reset_infos + dummies[1].reset_infos
        for got, exp in zip(native.reset_infos, want, strict=True):
            _same_info(got, exp)


@pytest.mark.parametrize("mix", [5, 0, "abc", {"delay": 1.0}, [{}, 3]])
def test_an_env_mix_that_is_not_a_list_of_mappings_is_refused_by_name(mix):
    with pytest.raises(ValueError, match="env_mix must be a list of mappings"):
        mix_groups({}, mix)


def test_no_env_mix_is_one_setting():
    assert mix_groups({"delay": 1.0}, None) == mix_groups({"delay": 1.0}, []) == [{"delay": 1.0}]
    assert mix_groups({"delay": 1.0}, [{}, {"delay": 0.5}]) == [{"delay": 1.0}, {"delay": 0.5}]
