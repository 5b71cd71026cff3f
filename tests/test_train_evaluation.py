"""``train.evaluation``: the self-contained evaluator agrees with ``baselines.evaluate``."""

from __future__ import annotations

import pytest

from train.evaluation import evaluate_on_seeds, evaluate_with_baselines, paper_reference

KW = {"episode_seconds": 4.0, "lost_time": 0.5, "delay": 1.0}


@pytest.mark.parametrize("env,spec", [("HoverChase-v0", "paper"), ("FixedWingChase-v0", "naive")])
def test_same_metrics_as_baselines(env, spec):
    seeds = [1000, 1001, 1002]
    ours = evaluate_on_seeds(spec, env, KW, seeds)
    theirs = evaluate_with_baselines(env, [spec], seeds, KW)["policies"][spec]
    for key in ("in_view_fraction", "mean_norm_distance", "loss_rate", "mean_return", "mean_altitude"):
        assert ours[key] == pytest.approx(theirs[key], abs=2e-6), key
    assert ours["mean_distance"] > 0


def test_reference_averages_the_settings():
    ref = paper_reference("HoverChase-v0", [(KW, [10_000, 10_001]), ({**KW, "delay": 0.0}, [10_002])])
    a = evaluate_on_seeds("paper", "HoverChase-v0", KW, [10_000, 10_001])["mean_return"]
    b = evaluate_on_seeds("paper", "HoverChase-v0", {**KW, "delay": 0.0}, [10_002])["mean_return"]
    assert ref["paper_mean_return"] == pytest.approx((2 * a + b) / 3, abs=1e-5)
    assert ref["seeds"] == [10_000, 10_001, 10_002] and len(ref["settings"]) == 2
