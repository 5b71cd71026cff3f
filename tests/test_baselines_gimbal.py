"""Gimbal pointing: every classical policy emits 5-entry actions on a (5,) action space.

The env's ``camera="gimbal"`` option widens the action to ``Box(-1, 1, (5,))``: entries 3-4 are
the gimbal's set point as a ground offset from the point beneath the chaser over ``max_offset``.
These tests stand in for it with a wrapper that widens the action space and passes entries 0-2 on.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.vector import AutoresetMode

import uav_chase_env  # noqa: F401
from baselines import KalmanController, NaiveController, OrbitController, PaperController, StandoffController
from baselines.policies.base import action_size, pointing_action

HOVER = "uav_chase_env/HoverChase-v0"
FW = "uav_chase_env/FixedWingChase-v0"
CASES = [(PaperController, HOVER), (NaiveController, HOVER), (KalmanController, HOVER),
         (OrbitController, FW), (StandoffController, FW)]
KW = {"episode_seconds": 5.0, "dropout_prob": 0.05, "delay_jitter": 0.2}


class GimbalStub(gym.ActionWrapper):
    """A (5,) action space in front of a (3,) env: the gimbal entries are recorded, not used."""

    def __init__(self, env):
        super().__init__(env)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(5,), dtype=np.float32)
        self.pointing = None

    def action(self, action):
        self.pointing = np.asarray(action)[3:5].copy()
        return np.asarray(action)[:3]


class VectorGimbalStub:
    """What the controllers read of a vector env with a gimbal: ``single_action_space`` (5,)."""

    def __init__(self, vec):
        self.vec = vec
        self.unwrapped = vec.unwrapped
        self.num_envs = vec.num_envs
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(5,), dtype=np.float32)


@pytest.mark.parametrize("cls,env_id", CASES)
def test_five_entry_actions_point_at_the_prediction_and_keep_the_waypoint(cls, env_id):
    """Entries 0-2 equal the (3,)-space action bit for bit; 3-4 are the prediction over
    max_offset, clipped; a (3,) space gets 3 entries."""
    plain, wide = gym.make(env_id, **KW), GimbalStub(gym.make(env_id, **KW))
    p3, p5 = cls(plain), cls(wide)
    assert (p3.action_dim, p5.action_dim) == (3, 5)
    o3, _ = plain.reset(seed=11)
    o5, _ = wide.reset(seed=11)
    max_offset = plain.unwrapped.config.max_offset
    for k in range(50):
        a3, _ = p3.predict(o3, episode_start=[k == 0])
        a5, _ = p5.predict(o5, episode_start=[k == 0])
        assert a3.shape == (3,) and a5.shape == (5,) and a5.dtype == np.float32
        np.testing.assert_array_equal(a5[:3], a3)
        want = np.clip(p5.last_prediction[0] / max_offset, -1, 1).astype(np.float32)
        np.testing.assert_array_equal(a5[3:], want)
        o3, *_ = plain.step(a3)
        o5, *_ = wide.step(a5)
        np.testing.assert_array_equal(wide.pointing, a5[3:])


def _pointing_error(cls):
    """Mean |pointing set point - true prey offset| [m] over a noise-free hover chase."""
    env = GimbalStub(gym.make(HOVER, pos_noise_var=0.0, vel_noise_var=0.0, episode_seconds=20.0))
    pol = cls(env)
    obs, info = env.reset(seed=2)
    err = []
    for k in range(200):
        a, _ = pol.predict(obs, episode_start=[k == 0])
        # The set point is for the chaser's position at this observation, i.e. the info of the
        # previous step.
        true = info["prey_pos"] - info["chaser_pos"][:2]
        err.append(np.hypot(*(a[3:] * env.unwrapped.config.max_offset - true)))
        obs, _, _, _, info = env.step(a)
    return float(np.mean(err[20:]))


def test_paper_points_at_its_prediction_over_the_delay_naive_at_the_delayed_measurement():
    """Noise off: the paper's eq. (10) estimate is (nearly) the true prey, so its gimbal aims at
    it; the naive policy aims at the measurement, 0.5 s old, metres behind."""
    paper, naive = _pointing_error(PaperController), _pointing_error(NaiveController)
    assert paper < 0.5, paper
    assert naive > 3.0 * paper + 1.0, (paper, naive)


def test_pointing_is_scaled_and_clipped():
    np.testing.assert_allclose(pointing_action(np.array([[100.0, 20.0], [-10.0, -60.0]]), 50.0),
                               [[1.0, 0.4], [-0.2, -1.0]])


def test_vector_env_with_a_gimbal_gets_n_by_5_actions():
    vec = gym.make_vec(FW, num_envs=3, vectorization_mode="vector_entry_point",
                       autoreset_mode=AutoresetMode.DISABLED, episode_seconds=3.0)
    stub = VectorGimbalStub(vec)
    pol, ref = StandoffController(stub), StandoffController(vec)
    obs, _ = vec.reset(seed=[1, 2, 3])
    for k in range(10):
        a5, _ = pol.predict(obs, episode_start=np.full(3, k == 0))
        a3, _ = ref.predict(obs, episode_start=np.full(3, k == 0))
        assert a5.shape == (3, 5) and a3.shape == (3, 3)
        np.testing.assert_array_equal(a5[:, :3], a3)
        obs, *_ = vec.step(a3)


def test_camera_field_of_the_config_decides_and_odd_spaces_are_refused():
    cfg = gym.make(HOVER).unwrapped.config
    assert PaperController(cfg).action_dim == 3  # no space, no camera field: the waypoint only
    object.__setattr__(cfg, "camera", "gimbal")  # the config field of a pointable camera
    assert action_size(None, cfg) == 5 and PaperController(cfg).action_dim == 5
    object.__setattr__(cfg, "camera", "body")  # a body camera cannot be pointed: ignored
    assert action_size(gym.make(HOVER), cfg) == 3

    class Odd(GimbalStub):
        def __init__(self, env):
            super().__init__(env)
            self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)

    with pytest.raises(ValueError, match=r"action space of shape \(4,\)"):
        NaiveController(Odd(gym.make(HOVER)))
