"""The paper's controller: exponential tracking, the altitude law (12), dropouts."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav_chase_env  # noqa: F401
from baselines.policies import PaperController
from baselines.policies.base import tracking_waypoint

T = 0.1


def _straight_track(speed=15.0, heading=0.5, steps=300):
    t = np.arange(steps) * T
    return np.stack([speed * np.cos(heading) * t, speed * np.sin(heading) * t], axis=1)


def _rollout(env, pol, steps, seed):
    obs, info = env.reset(seed=seed)
    infos, obses, preds, actions = [info], [obs], [], []
    start = True
    for _ in range(steps):
        action, _ = pol.predict(obs, episode_start=[start])
        start = False
        preds.append(pol.last_prediction[0].copy())
        actions.append(action)
        obs, _, term, trunc, info = env.step(action)
        infos.append(info)
        obses.append(obs)
        if term or trunc:
            break
    return infos, obses, np.array(preds), np.array(actions)


def test_law_7_cancels_the_prey_terms_of_the_error_equation():
    """Eq. (6) with x_ref from (7): the next velocity error no longer depends on the prey."""
    tx, tv = 0.25, 0.5
    rng = np.random.default_rng(0)
    xc, vc, xp, vp, ap = rng.normal(size=(5, 10, 2))
    xref = tracking_waypoint(xp, vp, ap, tx, tv)
    vc_next = vc + T * ((xref - xc) / (tx * tv) - vc / tv)  # eq. (2)
    vp_next = vp + T * ap  # eq. (1)
    dv_next = vc_next - vp_next
    want = -(T / (tx * tv)) * (xc - xp) + (1 - T / tv) * (vc - vp)
    np.testing.assert_allclose(dv_next, want, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noise_free_hover_tracking_of_a_straight_prey_is_below_1cm_within_10s(seed):
    env = gym.make("uav_chase_env/HoverChase-v0", scenario="replay", prey_trajectory=_straight_track(),
                   pos_noise_var=0.0, vel_noise_var=0.0, init_offset=2.0, init_speed_range=2.0,
                   init_heading_range=10.0, episode_seconds=12.0)
    infos, *_ = _rollout(env, PaperController(env), 120, seed)
    d = np.array([i["distance"] for i in infos])
    assert d[0] > 0.5  # a real initial error to remove
    assert d[100:].max() < 0.01  # from 10 s on


def test_altitude_law_never_descends_and_matches_equation_12():
    gamma = 400.0  # large, so the climb is visible within a short, noisy chase
    env = gym.make("uav_chase_env/HoverChase-v0", episode_seconds=15.0, init_offset=10.0)
    pol = PaperController(env, gamma=gamma)
    obs, _ = env.reset(seed=5)
    cfg = env.unwrapped.config
    tan2 = np.tan(np.radians(cfg.fov_deg) / 2) ** 2
    z_prev = float(obs[3])
    start = True
    commanded = []
    for _ in range(150):
        action, _ = pol.predict(obs, episode_start=[start])
        start = False
        dx = pol.last_prediction[0]  # the ESTIMATED planar error (chaser at 0)
        z = float(obs[3])
        rate = gamma * 4 * (dx @ dx) / (z**3 * tan2)
        want = min(z_prev + T * rate, cfg.alt_max)
        assert pol.altitude.z_ref[0] == pytest.approx(want, rel=1e-12)
        assert pol.altitude.z_ref[0] >= z_prev
        z_prev = pol.altitude.z_ref[0]
        commanded.append(env.unwrapped.action_to_waypoint(action)[2])
        obs, _, term, trunc, _ = env.step(action)
        if term or trunc:
            break
    commanded = np.array(commanded)
    assert np.all(np.diff(commanded) >= -1e-4)  # float32 action rounding only
    assert commanded[-1] > commanded[0] + 0.5


def test_gamma_zero_holds_the_start_altitude():
    env = gym.make("uav_chase_env/HoverChase-v0", episode_seconds=3.0)
    pol = PaperController(env, gamma=0.0)
    _, _, _, actions = _rollout(env, pol, 30, seed=0)
    z = [env.unwrapped.action_to_waypoint(a)[2] for a in actions]
    np.testing.assert_allclose(z, env.unwrapped.config.alt_start, atol=1e-4)


def test_estimate_is_propagated_exactly_through_dropouts():
    """Noise-free constant-velocity prey, long dropout bursts: whole windows without any valid
    measurement occur, and the propagated estimate stays on the truth."""
    env = gym.make("uav_chase_env/HoverChase-v0", scenario="replay", prey_trajectory=_straight_track(),
                   pos_noise_var=0.0, vel_noise_var=0.0, dropout_prob=0.08, dropout_burst_mean=2.0,
                   episode_seconds=20.0)
    pol = PaperController(env)
    infos, obses, preds, _ = _rollout(env, pol, 200, seed=4)
    blind = [k for k in range(len(preds)) if obses[k][12::6].max() == 0]
    assert len(blind) >= 5, "the setting should produce fully blind windows"
    for k in range(12, len(preds)):
        truth = infos[k]["prey_pos"] - infos[k]["chaser_pos"][:2]
        np.testing.assert_allclose(preds[k], truth, atol=1e-3)


def test_paper_controller_keeps_the_default_hover_chase_in_view():
    env = gym.make("uav_chase_env/HoverChase-v0", episode_seconds=10.0)
    infos, *_ = _rollout(env, PaperController(env), 100, seed=11)
    assert np.mean([i["in_fov"] for i in infos]) == 1.0


def test_invalid_gamma_is_rejected():
    env = gym.make("uav_chase_env/HoverChase-v0")
    for bad in (-1.0, float("nan"), "1"):
        with pytest.raises(ValueError, match="gamma"):
            PaperController(env, gamma=bad)
