"""Chaser dynamics: eq. (2) exactly inside the envelope, the limits, the fixed-wing autopilot."""

import math

import numpy as np
import pytest

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import chaser, params


def _eq2_closed_form(x0, v0, x_ref, k, T=0.1, tau_x=0.25, tau_v=0.5):
    """State after k steps of the linear recursion (2), by matrix power (per axis)."""
    A = np.array([[1.0, T], [-T / (tau_x * tau_v), 1.0 - T / tau_v]])
    s_star = np.array([x_ref, 0.0])
    s = np.linalg.matrix_power(A, k) @ (np.array([x0, v0]) - s_star) + s_star
    return s


def test_hover_step_is_eq2_inside_envelope():
    cfg = ChaseConfig.from_kwargs("hover")
    p = params.from_config(cfg)
    x0 = np.array([[10.0, -5.0, 30.0]])
    wp = x0 + np.array([[0.6, -0.3, 0.5]])  # |u0| = 6.7 m/s^2 < a_max: no limit binds
    pos, vel = x0.copy(), np.zeros((1, 3))
    for k in range(1, 120):
        pos, vel = chaser.hover_step(pos, vel, wp, None, p)
        for axis in range(3):
            x, v = _eq2_closed_form(x0[0, axis], 0.0, wp[0, axis], k)
            assert pos[0, axis] == pytest.approx(x, abs=1e-9)
            assert vel[0, axis] == pytest.approx(v, abs=1e-9)


def test_eq2_eigenvalue_modulus_matches_docs_model():
    T, tx, tv = 0.1, 0.25, 0.5
    A = np.array([[1.0, T], [-T / (tx * tv), 1.0 - T / tv]])
    rho = max(abs(np.linalg.eigvals(A)))
    assert rho == pytest.approx(math.sqrt(1 - T / tv + T**2 / (tx * tv)), rel=1e-12)
    assert rho == pytest.approx(0.938, abs=5e-4)


def test_hover_limits_bind_for_far_waypoints():
    cfg = ChaseConfig.from_kwargs("hover")
    p = params.from_config(cfg)
    pos, vel = np.array([[0.0, 0.0, 30.0]]), np.zeros((1, 3))
    wp = np.array([[500.0, 300.0, 200.0]])  # far away and far above the band
    for _ in range(300):
        new_pos, new_vel = chaser.hover_step(pos, vel, wp, None, p)
        acc = (new_vel - vel) / cfg.dt
        # the acceleration limit holds except where a speed clamp removed velocity
        assert np.hypot(new_vel[0, 0], new_vel[0, 1]) <= cfg.speed_max + 1e-9
        assert abs(new_vel[0, 2]) <= cfg.climb_rate_max + 1e-9
        assert cfg.alt_min <= new_pos[0, 2] <= cfg.alt_max
        assert np.linalg.norm(acc[0, :2]) <= cfg.accel_max + 1e-6
        pos, vel = new_pos, new_vel
    assert pos[0, 2] == cfg.alt_max and vel[0, 2] == 0.0


def test_action_waypoint_round_trip_and_clip():
    p = params.from_config(ChaseConfig.from_kwargs("hover"))
    a = np.array([[0.2, -0.7, 0.1], [1.0, -1.0, -1.0]])
    xy = np.array([[3.0, 4.0], [-10.0, 2.0]])
    wp = chaser.action_to_waypoint(a, xy, p)
    assert wp[1].tolist() == [-10.0 + 50.0, 2.0 - 50.0, 25.0]
    np.testing.assert_allclose(chaser.waypoint_to_action(wp, xy, p), a, atol=1e-12)
    far = wp + np.array([[1e4, 0.0, 1e3], [0.0, 0.0, 0.0]])
    assert np.abs(chaser.waypoint_to_action(far, xy, p)).max() <= 1.0


def _fly_fixed_wing(wp_fn, steps=600, speed=30.0, heading=0.0):
    cfg = ChaseConfig.from_kwargs("fixed_wing")
    p = params.from_config(cfg)
    pos = np.array([[0.0, 0.0, 30.0]])
    spd, head, vz = np.array([speed]), np.array([heading]), np.zeros(1)
    out = []
    for k in range(steps):
        new = chaser.fixed_wing_step(pos, spd, head, vz, wp_fn(k, pos, head[0]), None, p)
        dpsi = abs((new[2][0] - head[0] + math.pi) % (2 * math.pi) - math.pi)
        out.append((pos[0].copy(), spd[0], dpsi))
        pos, spd, head, vz = new
    return cfg, out


def test_fixed_wing_envelope_and_loiter():
    target = np.array([[200.0, 100.0, 30.0]])
    cfg, out = _fly_fixed_wing(lambda k, pos, head: target)
    speeds = np.array([s for _, s, _ in out])
    assert speeds.min() >= cfg.speed_min - 1e-9 and speeds.max() <= cfg.speed_max + 1e-9
    # coordinated-turn limit: |psi_dot| <= a_max / V
    for _, s, dpsi in out:
        assert dpsi <= cfg.dt * cfg.accel_max / s + 1e-9
    # After arriving it loiters: the waypoint is far enough (|e| / tau_x > v_max) to keep full
    # speed, so it orbits on a circle of radius v_max^2 / a_max that passes near the waypoint.
    late = np.array([p[:2] for p, _, _ in out[300:]])
    r = np.hypot(late[:, 0] - 200.0, late[:, 1] - 100.0)
    assert r.max() < 2 * cfg.speed_max**2 / cfg.accel_max + 10.0
    path = np.sum(np.hypot(*np.diff(late, axis=0).T))
    assert path > cfg.speed_min * cfg.dt * len(late) * 0.99


def test_fixed_wing_turn_radius_is_v_squared_over_a():
    # A near waypoint (5 m: speed set point below v_min) always 90 deg to the left of the
    # heading: the aircraft turns at its maximum rate at minimum speed.
    def left(k, pos, head):
        return pos + 5.0 * np.array([[math.cos(head + math.pi / 2), math.sin(head + math.pi / 2), 0.0]])

    cfg, out = _fly_fixed_wing(left, steps=400, speed=25.0, heading=math.pi / 2)
    pts = np.array([p[:2] for p, _, _ in out[100:]])
    centre = pts.mean(axis=0)
    radius = np.hypot(*(pts - centre).T).mean()
    assert radius == pytest.approx(cfg.speed_min**2 / cfg.accel_max, rel=0.05)
