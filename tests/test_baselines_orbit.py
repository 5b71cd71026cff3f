"""The fixed-wing loiter controller."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav_chase_env  # noqa: F401
from baselines.evaluate import evaluate_policies
from baselines.policies import OrbitController

FW = "uav_chase_env/FixedWingChase-v0"


def test_orbit_is_flyable_and_its_footprint_covers_it():
    env = gym.make(FW)
    cfg = env.unwrapped.config
    pol = OrbitController(env)
    r_min = cfg.speed_min**2 / cfg.accel_max
    assert pol.radius >= r_min - 1e-9  # a circle the airframe can fly
    assert pol.altitude_cmd * cfg.tan_half_fov >= pol.radius  # the footprint covers it
    assert cfg.alt_min <= pol.altitude_cmd <= cfg.alt_max


def test_orbit_commands_the_minimum_speed_for_a_slow_prey():
    """The waypoint is tau_x V ahead: V = speed_min (the tightest turns) for a slow prey."""
    env = gym.make(FW, scenario="replay", prey_trajectory=np.zeros((200, 2)), pos_noise_var=0.0,
                   vel_noise_var=0.0, episode_seconds=5.0)
    pol = OrbitController(env)
    obs, _ = env.reset(seed=0)
    cfg = env.unwrapped.config
    action, _ = pol.predict(obs)
    offset = np.hypot(*(action[:2] * cfg.max_offset))
    assert offset == pytest.approx(cfg.tau_x * cfg.speed_min, rel=1e-5)


def test_orbit_circles_a_stationary_prey_at_its_radius():
    """Once established (lost_time = inf lets it finish its entry loop) the chaser stays on a
    circle about the prey at about the orbit radius, with the prey in view."""
    env = gym.make(FW, scenario="replay", prey_trajectory=np.zeros((401, 2)), lost_time=float("inf"),
                   episode_seconds=40.0)
    pol = OrbitController(env)
    obs, info = env.reset(seed=1)
    d, inview = [], []
    start = True
    for _ in range(400):
        action, _ = pol.predict(obs, episode_start=[start])
        start = False
        obs, _, _, trunc, info = env.step(action)
        d.append(info["distance"])
        inview.append(info["in_fov"])
        if trunc:
            break
    d = np.array(d[-150:])
    assert np.all(inview[-150:])
    assert abs(np.median(d) - pol.radius) < 0.25 * pol.radius


def test_orbit_keeps_the_prey_in_view_longer_than_the_paper_law_on_the_fixed_wing():
    res = evaluate_policies("FixedWingChase-v0", ["paper", "orbit"], 12, 300,
                            {"episode_seconds": 10.0}, progress=False)
    paper = np.array([e["in_view_fraction"] for e in res["policies"]["paper"]["episodes"]])
    orbit = np.array([e["in_view_fraction"] for e in res["policies"]["orbit"]["episodes"]])
    assert (orbit > paper).sum() >= 11, (paper, orbit)  # sign test: p = 13/4096 < 0.005
