"""Evaluation metrics (baselines.metrics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.metrics import EpisodeData, clean, episode_row, mean_ci95, reacquisition_spells, summarize


def _ep(in_fov, terminated=False, seed=0, dt=0.1):
    in_fov = np.asarray(in_fov, dtype=bool)
    n = in_fov.size
    return EpisodeData(seed=seed, in_fov=in_fov, norm_distance=np.where(in_fov, 0.5, 1.5),
                       altitude=30.0 + np.arange(n), reward=np.ones(n), terminated=terminated, dt=dt)


def test_reacquisition_spells_count_only_spells_that_end_in_view():
    spells = reacquisition_spells([False, True, True, False, False, True, False, False], 0.1)
    np.testing.assert_allclose(spells, [0.1, 0.2])  # the trailing spell is not a reacquisition
    assert reacquisition_spells([True] * 5, 0.1).size == 0
    assert reacquisition_spells([], 0.1).size == 0


def test_episode_row_values():
    row = episode_row(_ep([True, False, False, True], terminated=False, seed=4))
    assert row["seed"] == 4 and row["steps"] == 4 and row["terminated"] is False
    assert row["in_view_fraction"] == 0.5
    assert row["mean_norm_distance"] == 1.0
    assert row["mean_reacquisition_time"] == pytest.approx(0.2)
    assert row["mean_altitude"] == 31.5 and row["max_altitude"] == 33.0
    assert row["return"] == 4.0
    assert episode_row(_ep([True, False]))["mean_reacquisition_time"] is None


def test_summary_aggregates_and_ci():
    eps = [_ep([True] * 4, seed=0), _ep([True, False, True, True], seed=1),
           _ep([True, False, False, False], terminated=True, seed=2)]
    s = summarize(eps)
    ivf = np.array([1.0, 0.75, 0.25])
    assert s["in_view_fraction"] == clean(ivf.mean())
    half = 1.959963984540054 * ivf.std(ddof=1) / math.sqrt(3)
    assert ivf.mean() + half > 1.0  # the normal interval is clipped to [0, 1]
    assert s["in_view_ci95"] == [clean(ivf.mean() - half), 1.0]
    assert s["loss_rate"] == clean(1 / 3)
    assert s["reacquisitions"] == 1 and s["mean_reacquisition_time"] == pytest.approx(0.1)
    assert s["p95_norm_distance"] == 1.5
    assert s["max_altitude"] == 33.0
    assert [r["seed"] for r in s["episodes"]] == [0, 1, 2]
    assert summarize([_ep([True])])["in_view_ci95"] is None
    with pytest.raises(ValueError):
        summarize([])


def test_clean_rounds_and_maps_non_finite_to_none():
    assert clean(1 / 3) == 0.333333
    assert clean(float("nan")) is None and clean(float("inf")) is None and clean(None) is None
    assert math.copysign(1.0, clean(-0.0)) == 1.0
    assert mean_ci95(np.array([2.0])) == (2.0, None)


def _rec(in_fov, terminated=False, horizon=None, seed=0, dt=0.1, distance=None):
    """An episode record with the horizon and planar distances of the loss-aware metrics."""
    ep = _ep(in_fov, terminated=terminated, seed=seed, dt=dt)
    ep.horizon = horizon
    ep.planar_distance = None if distance is None else np.asarray(distance, dtype=np.float64)
    return ep


def test_lost_episode_counts_the_steps_after_the_loss_as_out_of_view():
    # In view for 6 of its 10 steps, then lost (terminated) with a 40-step horizon.
    ep = _rec([True] * 6 + [False] * 4, terminated=True, horizon=40, distance=np.arange(10.0))
    row = episode_row(ep)
    assert row["in_view_fraction"] == 0.6  # the flattering one: over the steps it lasted
    assert row["in_view_horizon_fraction"] == 6 / 40
    assert row["time_to_loss"] == 1.0  # 10 steps x 0.1 s: the time of the termination
    assert row["horizon"] == 40
    assert row["mean_planar_distance"] == 4.5


def test_never_lost_episode_lasts_the_horizon():
    ep = _rec([True, False, True, True], terminated=False, horizon=4, distance=[1.0, 2.0, 3.0, 6.0])
    row = episode_row(ep)
    assert row["in_view_horizon_fraction"] == row["in_view_fraction"] == 0.75
    assert row["time_to_loss"] == pytest.approx(0.4)
    # Without a given horizon the episode's own length is the horizon.
    assert episode_row(_rec([True] * 5))["time_to_loss"] == pytest.approx(0.5)


def test_replay_shorter_than_the_env_horizon_uses_its_scripted_length():
    # A replayed track of 20 steps in an env whose max_episode_steps is 400: the episode's
    # horizon is 20, so a full run in view scores 1 and lasts 2 s.
    ep = _rec([True] * 20, terminated=False, horizon=20, distance=np.full(20, 3.0))
    row = episode_row(ep)
    assert row["in_view_horizon_fraction"] == 1.0 and row["time_to_loss"] == 2.0
    with pytest.raises(ValueError, match="horizon"):
        EpisodeData(0, np.ones(5, bool), np.ones(5), np.ones(5), np.ones(5), False, 0.1, horizon=3)


def test_summary_of_the_loss_aware_metrics_and_their_intervals():
    eps = [_rec([True] * 10, horizon=10, distance=np.full(10, 2.0), seed=0),
           _rec([True] * 3 + [False] * 2, terminated=True, horizon=10, distance=np.full(5, 8.0), seed=1),
           _rec([True] * 8 + [False] * 2, horizon=10, distance=np.full(10, 5.0), seed=2)]
    s = summarize(eps)
    ivh = np.array([1.0, 0.3, 0.8])
    ttl = np.array([1.0, 0.5, 1.0])
    assert s["in_view_horizon_fraction"] == clean(ivh.mean())
    half = 1.959963984540054 * ivh.std(ddof=1) / math.sqrt(3)
    assert s["in_view_horizon_ci95"] == [clean(ivh.mean() - half), 1.0]  # clipped to [0, 1]
    assert s["mean_time_to_loss"] == clean(ttl.mean())
    half_t = 1.959963984540054 * ttl.std(ddof=1) / math.sqrt(3)
    assert s["time_to_loss_ci95"] == [clean(ttl.mean() - half_t), 1.0]  # clipped to the horizon
    assert s["mean_planar_distance"] == 5.0
    half_d = 1.959963984540054 * 3.0 / math.sqrt(3)
    assert s["planar_distance_ci95"] == [clean(5.0 - half_d), clean(5.0 + half_d)]
    # An episode without recorded distances leaves the distance metric empty, not wrong.
    assert summarize([_rec([True])])["mean_planar_distance"] is None
    assert summarize([_rec([True], distance=[1.0])])["planar_distance_ci95"] is None
