"""The fixed-wing standoff controller: the Lyapunov field, convergence to its circle, registry."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import uav_chase_env  # noqa: F401
from baselines import POLICIES, StandoffController
from baselines.policies.standoff import lyapunov_field, relative_speed
from baselines.registry import make_policy

FW = "uav_chase_env/FixedWingChase-v0"
RNG = np.random.default_rng(0)


def _points(n=200, low=1.0, high=400.0):
    r = RNG.uniform(low, high, n)
    a = RNG.uniform(-np.pi, np.pi, n)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


@pytest.mark.parametrize("sense", [1.0, -1.0])
def test_field_is_a_unit_direction_tangent_on_the_circle(sense):
    rd = 60.0
    p = _points()
    u = lyapunov_field(p, rd, sense)
    np.testing.assert_allclose(np.hypot(u[:, 0], u[:, 1]), 1.0, rtol=1e-12)
    on = rd * p / np.hypot(p[:, 0], p[:, 1])[:, None]
    u_on = lyapunov_field(on, rd, sense)
    tangent = sense * np.stack([-on[:, 1], on[:, 0]], axis=1) / rd  # counter-clockwise for +1
    np.testing.assert_allclose(u_on, tangent, atol=1e-12)


def test_field_converges_radially_to_the_circle():
    """Radial speed -(r^2 - rd^2)/(r^2 + rd^2): inward outside, outward inside; following the
    field (Euler, any start) ends on the circle."""
    rd = 60.0
    p = _points()
    r = np.hypot(p[:, 0], p[:, 1])
    u = lyapunov_field(p, rd, 1.0)
    radial = np.einsum("nd,nd->n", u, p) / r
    np.testing.assert_allclose(radial, -(r**2 - rd**2) / (r**2 + rd**2), atol=1e-12)
    x = p.copy()
    for _ in range(4000):  # 400 s at 10 m/s
        x = x + 0.1 * 10.0 * lyapunov_field(x, rd, -1.0)
    np.testing.assert_allclose(np.hypot(x[:, 0], x[:, 1]), rd, atol=0.5)


def test_relative_speed_gives_the_wanted_airspeed():
    v_t = RNG.uniform(-15, 15, (100, 2))
    d = lyapunov_field(_points(100), 50.0)
    v = RNG.uniform(25, 40, 100)
    v0 = relative_speed(v_t, d, v)
    assert np.all(v0 >= 0)
    np.testing.assert_allclose(np.hypot(*(v_t + v0[:, None] * d).T), v, rtol=1e-12)


def _straight_prey_env(speed, seconds):
    steps = int(round(seconds / 0.1))
    track = np.arange(steps + 1)[:, None] * 0.1 * np.array([speed, 0.0])
    return gym.make(FW, scenario="replay", prey_trajectory=track, pos_noise_var=0.0, vel_noise_var=0.0,
                    lost_time=float("inf"), episode_seconds=seconds, max_episode_steps=steps)


def _distances(env, pol, steps=500):
    obs, _ = env.reset(seed=0)
    d = []
    for k in range(steps):
        obs, _, _, _, info = env.step(pol.predict(obs, episode_start=[k == 0])[0])
        d.append(info["distance"])
    return np.array(d)


def test_standoff_converges_to_its_circle_around_a_constant_velocity_prey():
    """A prey at 3 m/s: circles of radius >= (v_min + v_t)^2/a_max = 78.4 m are flyable. After
    30 s the chaser stays within 3 % of the commanded circle (noise off, lead 0: the centre is
    the prey), for two radii; without the look-ahead the heading lag settles it outside."""
    env = _straight_prey_env(3.0, 50.0)
    for factor in (1.3, 2.0):
        pol = StandoffController(env, radius_factor=factor, lead=0.0)
        d = _distances(env, pol)[300:]
        assert np.all(np.abs(d - pol.base_radius) < 0.03 * pol.base_radius), (factor, d.min(), d.max())
    lagging = StandoffController(env, radius_factor=1.3, lead=0.0, lookahead=0.0)
    assert _distances(env, lagging)[300:].min() > 1.1 * lagging.base_radius


def test_standoff_flies_at_the_top_of_the_band_and_the_minimum_airspeed():
    env = _straight_prey_env(0.0, 5.0)
    cfg = env.unwrapped.config
    pol = StandoffController(env)
    obs, _ = env.reset(seed=0)
    action, _ = pol.predict(obs)
    wp = env.unwrapped.action_to_waypoint(action)
    assert wp[2] == pytest.approx(cfg.alt_max)  # footprint R + margin > 86.6 m
    offset = np.hypot(*(action[:2] * cfg.max_offset))
    assert offset == pytest.approx(cfg.tau_x * cfg.speed_min, rel=1e-5)  # V = v_min for a slow prey


def test_adapted_radius_grows_with_the_prey_speed_up_to_its_cap():
    env = gym.make(FW)
    pol = StandoffController(env, radius_factor=1.0, adapt_radius=True, max_radius=120.0)
    r = pol.standoff_radius(np.array([0.0, 5.0, 20.0]))
    np.testing.assert_allclose(r, [62.5, 90.0, 120.0])
    fixed = StandoffController(env, radius_factor=1.0)
    np.testing.assert_allclose(fixed.standoff_radius(np.array([0.0, 20.0])), 62.5)


def test_registry_entry_options_and_errors():
    fw = gym.make(FW)
    assert POLICIES["standoff"] is StandoffController
    pol = make_policy("standoff:radius_factor=1.2,adapt_radius=true,estimator=paper", fw)
    assert isinstance(pol, StandoffController) and pol.adapt_radius and pol.estimator == "paper"
    assert pol.base_radius == pytest.approx(1.2 * 62.5)
    with pytest.raises(ValueError, match="fixed-wing"):
        make_policy("standoff", gym.make("uav_chase_env/HoverChase-v0"))
    for bad, field in [("radius_factor=0", "radius_factor"), ("adapt_radius=1", "adapt_radius"),
                       ("estimator=fir", "estimator"), ("lead=-1", "lead"), ("max_radius=10", "max_radius"),
                       ("radius=5", "radius")]:
        with pytest.raises(ValueError, match=field):
            make_policy(f"standoff:{bad}", fw)


def test_predict_on_single_and_vector_envs_agree():
    kw = {"episode_seconds": 4.0, "dropout_prob": 0.05}
    seeds = [3, 4]
    vec = gym.make_vec(FW, num_envs=2, vectorization_mode="vector_entry_point",
                       autoreset_mode=AutoresetMode.DISABLED, **kw)
    vpol = StandoffController(vec)
    obs, _ = vec.reset(seed=seeds)
    singles = [gym.make(FW, **kw) for _ in seeds]
    spols = [StandoffController(e) for e in singles]
    sobs = [e.reset(seed=s)[0] for e, s in zip(singles, seeds, strict=True)]
    for k in range(40):
        va, _ = vpol.predict(obs, episode_start=np.full(2, k == 0))
        sa = [p.predict(o, episode_start=[k == 0])[0] for p, o in zip(spols, sobs, strict=True)]
        assert va.shape == (2, 3) and va.dtype == np.float32 and np.all(np.abs(va) <= 1)
        np.testing.assert_array_equal(va, np.stack(sa))
        obs, *_ = vec.step(va)
        sobs = [e.step(a)[0] for e, a in zip(singles, sa, strict=True)]
    assert vpol.last_prediction.shape == (2, 2) and vpol.radius.shape == (2,)
