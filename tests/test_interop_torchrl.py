"""torchrl: the registered ids through ``GymEnv``, single and native vector envs through ``GymWrapper``.

torchrl probes ``gym.make(id, frameskip=...)`` and falls back only on Python's ``TypeError`` for an
unexpected keyword, which :class:`uav_chase_env.ConfigError` is as well as a ``ValueError``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import uav_chase_env
from uav_chase_env import ChaseConfig, ConfigError

from .conftest import HOVER

torchrl_envs = pytest.importorskip("torchrl.envs", reason="torchrl is in the zoo extra")
torch = pytest.importorskip("torch")


def test_config_error_is_a_value_error_and_a_type_error():
    assert issubclass(ConfigError, ValueError) and issubclass(ConfigError, TypeError)
    assert uav_chase_env.ConfigError is ConfigError
    with pytest.raises(ConfigError, match=r"unknown configuration field\(s\) 'frameskip'.*unexpected "
                                          r"keyword argument 'frameskip'"):
        ChaseConfig.from_kwargs(frameskip=4)
    with pytest.raises(ConfigError, match=r"invalid dt=-1"):
        ChaseConfig.from_kwargs(dt=-1.0)
    with pytest.raises(ConfigError, match=r"unknown configuration field"):
        ChaseConfig().replace(nope=1)
    with pytest.raises(ConfigError, match=r"airframe"):
        ChaseConfig.from_kwargs(airframe="blimp")
    with pytest.raises(ConfigError, match="argument 'a'; got an unexpected keyword argument 'b'"):
        ChaseConfig.from_kwargs(b=1, a=2)
    # gym.make hands the error through unchanged.
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'"):
        gym.make(HOVER, frameskip=2)


def test_gym_env_builds_and_rolls_out():
    env = torchrl_envs.GymEnv(HOVER, episode_seconds=2.0)
    try:
        env.set_seed(3)
        td = env.rollout(6)
        assert td.batch_size == (6,)
        assert td["next", "observation"].shape == (6, env.observation_spec["observation"].shape[-1])
        assert td["action"].shape == (6, 3)
        assert np.isfinite(td["next", "reward"].numpy()).all()
    finally:
        env.close()


def test_gym_env_still_reports_a_real_bad_field():
    # torchrl drops its own frameskip= probe and retries; the user's mistake surfaces alone.
    with pytest.raises(ConfigError, match=r"unknown configuration field\(s\) 'bogus';"):
        torchrl_envs.GymEnv(HOVER, bogus=1)
    with pytest.raises(ConfigError, match="invalid delay"):
        torchrl_envs.GymEnv(HOVER, delay=-1.0)


def test_gym_wrapper_of_a_single_env_is_seeded_and_in_space():
    space = gym.make(HOVER).observation_space
    runs = []
    for _ in range(2):
        env = torchrl_envs.GymWrapper(gym.make(HOVER))
        try:
            env.set_seed(5)
            td = env.reset()
            obs = []
            for _ in range(4):  # a fixed action: torchrl's random actions use torch's global RNG
                td["action"] = torch.zeros(3)
                td = env.step(td)
                obs.append(td["next", "observation"].numpy())
                td = td["next"]
        finally:
            env.close()
        obs = np.stack(obs)
        assert all(space.contains(o) for o in obs)
        runs.append(obs)
    np.testing.assert_array_equal(runs[0], runs[1])


def _native(mode: AutoresetMode, n: int = 3):
    # 0.5 s episodes: every sub-env ends (and is reset) within the rollout below.
    return gym.make_vec(HOVER, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                        episode_seconds=0.5)


def test_gym_wrapper_of_the_native_vector_env_with_autoreset_disabled():
    env = torchrl_envs.GymWrapper(_native(AutoresetMode.DISABLED))
    try:
        assert env.batch_size == (3,)
        td = env.rollout(12, break_when_any_done=False)
        done = td["next", "done"].squeeze(-1).numpy()  # (3, 12)
        assert done.shape == (3, 12)
        # Every sub-env ends after 5 steps and starts again: torchrl reset it through reset_mask.
        assert done[:, 4].all() and done[:, 9].all() and not done[:, 5:9].any()
        assert np.isfinite(td["next", "observation"].numpy()).all()
    finally:
        env.close()


def test_autoreset_modes_that_torchrl_refuses():
    # NEXT_STEP: torchrl accepts only SAME_STEP or DISABLED.
    with pytest.raises(RuntimeError, match="auto-reset mode must be one of SAME_STEP or DISABLED"):
        torchrl_envs.GymWrapper(_native(AutoresetMode.NEXT_STEP))
    # SAME_STEP: torchrl cannot infer specs for the nested reward_terms info, and it checks its
    # final-observation reader with zero-filled observations, which the altitude entry's bound
    # [alt_min, alt_max] excludes (docs/interop.md). When a torchrl release lifts both, this test
    # fails and the docs can list SAME_STEP as supported.
    with pytest.raises((AssertionError, RuntimeError)):
        torchrl_envs.GymWrapper(_native(AutoresetMode.SAME_STEP))
