"""The paper's estimator: FIR acceleration, eq. (9), and the prediction over the delay, eq. (10)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav_chase_env  # noqa: F401  (registers the ids)
from baselines.policies import PaperController, estimation

T = 0.1


def test_fir_weights_are_the_papers_and_sum_to_one():
    np.testing.assert_allclose(estimation.FIR_WEIGHTS * 32, [17, 8, 4, 2, 1])
    assert estimation.FIR_WEIGHTS.sum() == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(estimation.FIR_WEIGHTS) < 0)  # most weight on the newest difference


@pytest.mark.parametrize("gaps", [[1, 1, 1, 1, 1], [1, 3, 1, 2, 1], [2, 2, 1, 4, 1]])
def test_fir_returns_the_exact_slope_of_a_linear_velocity(gaps):
    rng = np.random.default_rng(0)
    n = 7
    a = rng.normal(size=(n, 2)) * 3
    v0 = rng.normal(size=(n, 2)) * 10
    age = 0.5 + T * np.concatenate([[0], np.cumsum(gaps)])  # newest first, uneven spacing
    age = np.broadcast_to(age, (n, 6))
    vel = v0[:, None, :] - a[:, None, :] * age[..., None]  # v(t) = v0 + a t, t = -age
    got, has = estimation.fir_acceleration(vel, age, np.ones((n, 6), dtype=bool))
    assert has.all()
    np.testing.assert_allclose(got, a, rtol=1e-12, atol=1e-12)


def test_fir_is_equation_9_on_regular_samples():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(1, 6, 2))  # arbitrary (not linear) velocities
    age = (0.5 + T * np.arange(6))[None]
    got, _ = estimation.fir_acceleration(v, age, np.ones((1, 6), dtype=bool))
    want = sum(c * (v[0, i] - v[0, i + 1]) for i, c in enumerate(estimation.FIR_WEIGHTS)) / T
    np.testing.assert_allclose(got[0], want, rtol=1e-12)


def test_fir_noise_gain_is_the_variance_amplification_of_equation_9():
    # The taps reproduce eq. (9) on any samples, and white velocity noise of variance s^2 comes
    # out with variance G s^2 / T^2 (Monte Carlo, 200k draws: relative error ~0.3 %).
    h = estimation.fir_taps()
    np.testing.assert_allclose(h * 32, [17, -9, -4, -2, -1, -1])
    assert estimation.fir_noise_gain() == pytest.approx(392 / 1024, rel=1e-15)
    rng = np.random.default_rng(3)
    s2, n = 5.0, 200_000
    v = rng.normal(scale=np.sqrt(s2), size=(n, 6, 2))
    age = np.broadcast_to(0.5 + T * np.arange(6), (n, 6))
    got, _ = estimation.fir_acceleration(v, age, np.ones((n, 6), dtype=bool))
    np.testing.assert_allclose(got, np.einsum("k,nkd->nd", h, v) / T, rtol=1e-9, atol=1e-9)
    assert got.var(axis=0).mean() == pytest.approx(estimation.fir_noise_gain() * s2 / T**2, rel=0.02)


def test_fir_renormalises_over_missing_measurements_and_reports_none():
    age = (0.5 + T * np.arange(6))[None].repeat(2, 0)
    a = np.array([1.5, -2.0])
    vel = 4.0 - a * age[..., None]
    ok = np.array([[True, True, False, False, False, False], [True] + [False] * 5])
    got, has = estimation.fir_acceleration(vel, age, ok)
    assert has.tolist() == [True, False]
    np.testing.assert_allclose(got[0], a, rtol=1e-12)
    np.testing.assert_array_equal(got[1], 0.0)


def test_sort_by_capture_orders_and_drops_duplicate_captures():
    age = np.array([[0.6, 0.5, 0.7, 0.7, 0.9, 0.8]])
    valid = np.array([[True, True, True, True, False, True]])
    order, ok = estimation.sort_by_capture(age, valid, T)
    kept = order[0][ok[0]]
    np.testing.assert_allclose(age[0, kept], [0.5, 0.6, 0.7, 0.8])
    assert ok[0].sum() == 4  # one of the two 0.7 s captures and the invalid slot are not usable


@pytest.mark.parametrize("n", [0, 1, 2, 5, 9])
def test_prediction_equals_n_steps_of_the_double_integrator(n):
    rng = np.random.default_rng(n)
    x, v, a = rng.normal(size=(3, 4, 2)) * 10
    px, pv = x.copy(), v.copy()
    for _ in range(n):  # eq. (1): x += T v, v += T a
        px, pv = px + T * pv, pv + T * a
    gx, gv = estimation.predict_over_delay(x, v, a, np.full(4, n * T), T)
    np.testing.assert_allclose(gx, px, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(gv, pv, rtol=1e-12, atol=1e-12)
    # and A^n (x, v) + sum_{i<n} A^i b a with A = [[1, T], [0, 1]], b = (0, T), per axis
    A = np.array([[1.0, T], [0.0, 1.0]])
    b = np.array([0.0, T])
    s = np.stack([x[0], v[0]])  # (2 states, 2 axes)
    want = np.linalg.matrix_power(A, n) @ s + sum(
        (np.linalg.matrix_power(A, i) @ b)[:, None] * a[0][None] for i in range(n))
    np.testing.assert_allclose(np.stack([gx[0], gv[0]]), want, rtol=1e-12, atol=1e-12)


def _const_accel_track(a, v0=(8.0, -3.0), steps=500):
    t = np.arange(steps) * T
    return np.asarray(v0)[None] * t[:, None] + 0.5 * np.asarray(a)[None] * t[:, None] ** 2


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_paper_predictor_recovers_the_true_current_state_behind_the_delay(jitter):
    """Noise-free, constant-acceleration prey: eqs. (9)-(10) give the prey's state *now*."""
    a = np.array([0.8, 0.5])
    env = gym.make("uav_chase_env/HoverChase-v0", scenario="replay",
                   prey_trajectory=_const_accel_track(a), pos_noise_var=0.0, vel_noise_var=0.0,
                   delay=0.5, delay_jitter=jitter, episode_seconds=4.0)
    pol = PaperController(env)
    obs, info = env.reset(seed=3)
    start = True
    errors = []
    for k in range(35):
        action, _ = pol.predict(obs, episode_start=[start])
        start = False
        truth = info["prey_pos"] - info["chaser_pos"][:2]
        if k >= 12:  # the FIR's six measurements all lie on the track (not the pre-roll)
            errors.append(np.abs(pol.last_prediction[0] - truth).max())
            np.testing.assert_allclose(pol.last_estimate["vel"][0], info["prey_vel"], atol=1e-3)
            np.testing.assert_allclose(pol.last_estimate["acc"][0], a, atol=1e-2)
        obs, _, _, _, info = env.step(action)
    # float32 observations limit the agreement to ~1e-4 m
    assert max(errors) < 2e-3
