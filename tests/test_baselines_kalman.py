"""The delay-aware Kalman controller: exact on clean data, better than the paper's on noisy data."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import uav_chase_env  # noqa: F401
from baselines.evaluate import evaluate_policies
from baselines.policies import KalmanController
from baselines.policies.kalman_filter import DelayedKalmanFilter

T = 0.1


def _track(steps=400, a=(0.0, 0.0)):
    t = np.arange(steps) * T
    return np.array([12.0, 5.0])[None] * t[:, None] + 0.5 * np.asarray(a)[None] * t[:, None] ** 2


@pytest.mark.parametrize("kw", [
    {},
    {"delay_jitter": 0.3},
    {"dropout_prob": 0.08, "dropout_burst_mean": 1.0},
    {"delay": 1.0, "delay_jitter": 0.2, "dropout_prob": 0.05},
    {"delay_jitter": 1.2},  # longer than the observation's 8 slots
])
def test_noise_free_estimate_converges_to_the_truth_despite_delay_jitter_and_dropouts(kw):
    """An indexing error of one step would show as |v| T = 1.3 m; the estimate must be exact."""
    env = gym.make("uav_chase_env/HoverChase-v0", scenario="replay", prey_trajectory=_track(),
                   pos_noise_var=0.0, vel_noise_var=0.0, episode_seconds=15.0, **kw)
    pol = KalmanController(env)
    obs, info = env.reset(seed=2)
    start = True
    for k in range(150):
        action, _ = pol.predict(obs, episode_start=[start])
        start = False
        if k >= 60:
            truth = info["prey_pos"] - info["chaser_pos"][:2]
            np.testing.assert_allclose(pol.last_prediction[0], truth, atol=0.02)
        obs, _, term, trunc, info = env.step(action)
        assert not term


def test_singer_option_decays_the_acceleration_and_stays_exact_for_constant_velocity():
    env = gym.make("uav_chase_env/HoverChase-v0", scenario="replay", prey_trajectory=_track(),
                   pos_noise_var=0.0, vel_noise_var=0.0, episode_seconds=10.0, delay_jitter=0.2)
    pol = KalmanController(env, accel_tau=2.0)
    assert pol.filter.F[2, 2] == pytest.approx(np.exp(-T / 2.0))
    obs, info = env.reset(seed=0)
    start = True
    for k in range(90):
        action, _ = pol.predict(obs, episode_start=[start])
        start = False
        if k >= 60:
            truth = info["prey_pos"] - info["chaser_pos"][:2]
            np.testing.assert_allclose(pol.last_prediction[0], truth, atol=0.02)
        obs, _, _, _, info = env.step(action)
    with pytest.raises(ValueError, match="accel_tau"):
        KalmanController(env, accel_tau=0.0)


def test_filter_uses_the_env_noise_and_delay():
    env = gym.make("uav_chase_env/HoverChase-v0", pos_noise_var=7.0, vel_noise_var=3.0, delay=0.8,
                   delay_jitter=0.2)
    f = KalmanController(env).filter
    np.testing.assert_allclose(np.diag(f.R), [7.0, 3.0])
    assert (f.n, f.n_jit) == (8, 2)


@pytest.mark.parametrize("jitter", [0.3, 0.7, 1.0, 1.5])
def test_every_delivered_measurement_is_used_once_whatever_the_jitter(jitter):
    """The settled filter updates once per valid delivered measurement whose capture has settled,
    also when the jitter outlasts the observation's 8 slots (1.0 s and 1.5 s: 10 and 15 steps):
    a slot that leaves the window before its capture settles is kept until then."""
    env = gym.make("uav_chase_env/HoverChase-v0", delay_jitter=jitter, dropout_prob=0.1,
                   dropout_burst_mean=0.3, backend="numpy")
    ctrl = KalmanController(env)
    f, dt, H = ctrl.filter, env.unwrapped.config.dt, env.unwrapped.config.history_len
    updates = []
    update = f._update

    def counting(X, P, i, z):
        if X is f.X:  # the settled filter, not the copy advanced to now
            updates.append(len(i))
        update(X, P, i, z)

    f._update = counting

    def slots(obs):  # (capture step, valid) of each slot, newest first, at the filter's time
        age = np.rint(obs[8 + 5 :: 6][:H] / dt).astype(int)
        return list(zip((f.t[0] - age).tolist(), (obs[8 + 4 :: 6][:H] > 0.5).tolist(), strict=True))

    obs, _ = env.reset(seed=0)
    delivered, start = [], True
    for _ in range(150):
        action, _ = ctrl.predict(obs[None], episode_start=np.array([start]))  # the filter takes obs
        delivered += slots(obs) if start else slots(obs)[:1]  # the pre-roll's H, then one a step
        start = False
        obs, _, term, trunc, _ = env.step(action[0])
        if term or trunc:
            break
    expected = sum(1 for cap, ok in delivered if ok and cap <= f.s[0])
    assert sum(updates) == expected > 80


def test_filter_rejects_bad_parameters():
    cfg = gym.make("uav_chase_env/HoverChase-v0").unwrapped.config
    for bad in (0.0, -1.0, float("inf"), "x"):
        with pytest.raises(ValueError, match="accel_noise"):
            DelayedKalmanFilter(cfg, accel_noise=bad)


def _sign_test_p(wins: int, n: int) -> float:
    """One-sided exact binomial p-value of >= wins successes out of n under p = 1/2."""
    return sum(math.comb(n, k) for k in range(wins, n + 1)) / 2**n


def test_kalman_beats_the_paper_controller_significantly_on_noisy_sensing():
    """Paired per-seed comparison of the mean normalised distance (lower is better) on a noisy
    setting (4x the paper's noise variance), with a one-sided sign test."""
    n = 30
    res = evaluate_policies(
        "HoverChase-v0", ["paper", "kalman"], n, 2024,
        {"pos_noise_var": 20.0, "vel_noise_var": 20.0, "episode_seconds": 10.0}, progress=False)
    paper = np.array([e["mean_norm_distance"] for e in res["policies"]["paper"]["episodes"]])
    kalman = np.array([e["mean_norm_distance"] for e in res["policies"]["kalman"]["episodes"]])
    wins = int((kalman < paper).sum())
    assert _sign_test_p(wins, n) < 0.01, (wins, paper.mean(), kalman.mean())
    assert kalman.mean() < paper.mean()


def test_kalman_climb_is_kalman_except_the_altitude_while_blind():
    """On the same observations, ``kalman_climb`` acts as ``kalman`` except that, while the
    newest valid measurement is older than the delay plus ``blind_climb``, it asks for the top
    of the altitude band."""
    from baselines.policies import KalmanClimbController

    env = gym.make_vec("uav_chase_env/HoverChase-v0", num_envs=8, vectorization_mode="vector_entry_point",
                       dropout_prob=0.2, dropout_burst_mean=1.0, episode_seconds=20.0)
    plain, climb = KalmanController(env), KalmanClimbController(env)
    assert climb.blind_climb == 0.5 and climb.name == "kalman_climb"
    obs, _ = env.reset(seed=list(range(8)))
    blind_steps = 0
    for _ in range(150):
        a0, _ = plain.predict(obs, deterministic=True)
        a1, _ = climb.predict(obs, deterministic=True)
        age = obs[:, 7]
        blind = age > 0.5 + 0.5 + 0.05  # delay + blind_climb, half a step above
        np.testing.assert_array_equal(a1[:, :2], a0[:, :2])
        np.testing.assert_array_equal(a1[~blind, 2], a0[~blind, 2])
        assert np.all(a1[blind, 2] == 1.0)
        blind_steps += int(blind.sum())
        obs = env.step(a1)[0]
    assert blind_steps > 20


def test_kalman_climb_loses_the_prey_less_under_dropouts():
    kw = {"dropout_prob": 0.2, "dropout_burst_mean": 1.0, "episode_seconds": 20.0}
    res = evaluate_policies("HoverChase-v0", ["kalman", "kalman_climb"], 40, 0, kw, progress=False)
    plain, climb = res["policies"]["kalman"], res["policies"]["kalman_climb"]
    assert climb["loss_rate"] < plain["loss_rate"]
    assert climb["in_view_fraction"] > plain["in_view_fraction"]
    assert climb["mean_return"] > plain["mean_return"]  # under the env's default reward


def test_blind_climb_must_be_a_nonnegative_number():
    env = gym.make("uav_chase_env/HoverChase-v0")
    for bad in (-1.0, float("nan"), "soon"):
        with pytest.raises(ValueError, match="blind_climb"):
            KalmanController(env, blind_climb=bad)
