"""The controllers' shared interface: construction from any env, SB3's predict, batching, resets."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import uav_chase_env  # noqa: F401
from baselines import POLICIES, KalmanController, NaiveController, OrbitController, PaperController
from baselines.policies.base import config_of
from baselines.registry import make_policy

HOVER = "uav_chase_env/HoverChase-v0"
FW = "uav_chase_env/FixedWingChase-v0"
CLASSES = [PaperController, NaiveController, KalmanController]
KW = {"episode_seconds": 6.0, "dropout_prob": 0.05, "delay_jitter": 0.2}


def _vec(env_id, n, **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.DISABLED, **kw)


class _SB3LikeVecEnv:
    """What the controllers use of an SB3 ``VecEnv`` (``get_attr``), without importing torch."""

    def __init__(self, env):
        self.envs = [env]

    def get_attr(self, name, indices=None):
        return [e.get_wrapper_attr(name) for e in self.envs]


def test_config_is_read_from_single_wrapped_vector_and_sb3_envs():
    single = gym.make(HOVER, dt=0.05)
    vec = _vec(HOVER, 2, dt=0.05)
    sb3 = _SB3LikeVecEnv(gym.make(HOVER, dt=0.05))
    for env in (single, single.unwrapped, vec, sb3, single.unwrapped.config):
        cfg = config_of(env)
        assert cfg.dt == 0.05
        assert PaperController(env).dt == 0.05
    with pytest.raises(ValueError, match="uav_chase_env"):
        config_of(gym.make("CartPole-v1"))


@pytest.mark.parametrize("cls", CLASSES)
def test_single_env_and_vector_env_give_the_same_actions(cls):
    """Sub-env i of the vector env is the single env seeded seeds[i]: same obs, same actions."""
    seeds = [7, 8, 9]
    vec = _vec(HOVER, 3, **KW)
    vpol = cls(vec)
    obs, _ = vec.reset(seed=seeds)
    singles = [gym.make(HOVER, **KW) for _ in seeds]
    spols = [cls(e) for e in singles]
    sobs = [e.reset(seed=s)[0] for e, s in zip(singles, seeds, strict=True)]
    start = np.ones(3, dtype=bool)
    for _ in range(40):
        va, _ = vpol.predict(obs, episode_start=start)
        sa = [p.predict(o, episode_start=[bool(start[i])])[0] for i, (p, o) in enumerate(zip(spols, sobs,
                                                                                               strict=True))]
        assert va.shape == (3, 3) and va.dtype == np.float32
        np.testing.assert_array_equal(va, np.stack(sa))
        assert vpol.last_prediction.shape == (3, 2)
        start[:] = False
        obs, *_ = vec.step(va)
        sobs = [e.step(a)[0] for e, a in zip(singles, sa, strict=True)]


@pytest.mark.parametrize("cls", CLASSES)
def test_episode_start_resets_only_the_flagged_envs(cls):
    vec = _vec(HOVER, 2, episode_seconds=5.0)
    pol = cls(vec)
    obs, _ = vec.reset(seed=[1, 2])
    pol.predict(obs)  # episode_start=None on the first call: start
    for _ in range(20):
        obs, *_ = vec.step(pol.predict(obs, episode_start=[False, False])[0])
    # A fresh controller seeing this observation as an episode start, for sub-env 0 only:
    fresh = cls(vec)
    want0 = fresh.predict(obs[:1], episode_start=[True])[0][0]
    twin = copy.deepcopy(pol)
    got, _ = pol.predict(obs, episode_start=[True, False])
    np.testing.assert_array_equal(got[0], want0)  # sub-env 0 restarted
    np.testing.assert_array_equal(got[1], twin.predict(obs, episode_start=[False, False])[0][1])


def test_predict_returns_state_through_and_single_shape():
    env = gym.make(HOVER)
    pol = PaperController(env)
    obs, _ = env.reset(seed=0)
    action, state = pol.predict(obs, state="s", deterministic=False)
    assert action.shape == (3,) and state == "s"
    assert np.all(np.abs(action) <= 1.0)
    assert pol.last_prediction.shape == (1, 2)


def test_reset_starts_new_episodes_on_the_next_call():
    env = gym.make(HOVER, episode_seconds=3.0)
    pol = KalmanController(env)
    obs, _ = env.reset(seed=3)
    first = pol.predict(obs)[0]
    for _ in range(10):
        obs, *_ = env.step(pol.predict(obs, episode_start=[False])[0])
    obs, _ = env.reset(seed=3)
    pol.reset()
    np.testing.assert_array_equal(pol.predict(obs)[0], first)
    with pytest.raises(ValueError, match="n_envs"):
        pol.reset(0)


def test_bad_observations_are_rejected():
    env = gym.make(HOVER)
    pol = NaiveController(env)
    with pytest.raises(ValueError, match="shape"):
        pol.predict(np.zeros(10))
    obs, _ = env.reset(seed=0)
    bad = obs.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        pol.predict(bad)
    with pytest.raises(ValueError, match="episode_start"):
        pol.predict(np.stack([obs, obs]), episode_start=[True])


def test_registry_builds_every_named_policy_with_options():
    fw = gym.make(FW)
    for name in POLICIES:
        assert hasattr(make_policy(name, fw), "predict")
    assert make_policy("paper:gamma=3", fw).gamma == 3.0
    assert make_policy("orbit:lead=0.5,margin=10", fw).lead == 0.5
    with pytest.raises(ValueError, match="unknown policy"):
        make_policy("pid", fw)
    with pytest.raises(ValueError, match="gama"):
        make_policy("paper:gama=3", fw)
    with pytest.raises(ValueError, match="fixed-wing"):
        OrbitController(gym.make(HOVER))


def test_a_folder_named_like_a_controller_does_not_shadow_it(tmp_path, monkeypatch):
    from baselines.registry import is_run_path

    (tmp_path / "paper").mkdir()
    (tmp_path / "myrun").mkdir()
    monkeypatch.chdir(tmp_path)
    assert not is_run_path("paper") and not is_run_path("paper:horizon=1.0")
    assert is_run_path("./paper") and is_run_path("myrun")
    env = gym.make("uav_chase_env/HoverChase-v0")
    assert isinstance(make_policy("paper", env), PaperController)
