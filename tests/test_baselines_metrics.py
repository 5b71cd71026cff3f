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
