"""``train.evaluation``: a policy object's summary on any seeds agrees with ``baselines.evaluate``."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.evaluate import horizon_steps, make_eval_env
from baselines.registry import make_policy
from train.common import eval_seeds
from train.evaluation import eval_settings, evaluate_on_seeds, evaluate_with_baselines, paper_reference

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


class _Hold:
    """Holds position, whatever the action's length (a gimbal camera adds two pointing entries)."""

    def __init__(self, dim: int) -> None:
        self.dim = dim

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros((obs.shape[0], self.dim), dtype=np.float32), state


def test_in_view_counts_only_visible_steps():
    """With buildings the prey can be in the camera's cone but hidden: in view means visible, as in
    ``baselines.evaluate`` (the fixed wing's orbit looks past buildings in these episodes)."""
    kw = {"episode_seconds": 20.0, "lost_time": float("inf"), "occlusion": True, "scenario": "paper"}
    seeds = [1000, 1001, 1002, 1003]
    ours = evaluate_on_seeds("orbit", "FixedWingChase-v0", kw, seeds)
    env = make_eval_env("FixedWingChase-v0", len(seeds), kw)
    pol = make_policy("orbit", env)
    obs, _ = env.reset(seed=seeds)
    pol.reset(len(seeds))
    start, visible, in_cone = np.ones(len(seeds), dtype=bool), 0, 0
    for _ in range(horizon_steps(env)):
        action, _ = pol.predict(obs, episode_start=start)
        start[:] = False
        obs, _, _, _, info = env.step(action)
        visible, in_cone = visible + info["visible"], in_cone + info["in_fov"]
    env.close()
    assert (in_cone > visible).any()  # some steps hidden by a building
    assert [e["in_view_fraction"] for e in ours["episodes"]] == pytest.approx(visible / horizon_steps(env))


def test_a_gimbal_cameras_actions_pass_unchanged():
    res = evaluate_on_seeds(_Hold(5), "HoverChase-v0", {**KW, "camera": "gimbal"}, [1000, 1001])
    assert [e["length"] for e in res["episodes"]] == [40, 40]  # held, never lost (lost_time 0.5 s)


def test_eval_settings_split_the_seeds_over_a_mix():
    assert eval_settings({"delay": 1.0}, None, 3) == [({"delay": 1.0}, eval_seeds(3))]
    parts = eval_settings({"delay": 1.0}, [{"noise_std": 5.0}, {"delay": 0.0}], 5)
    assert [kw for kw, _ in parts] == [{"delay": 1.0, "noise_std": 5.0}, {"delay": 0.0}]
    assert [len(seeds) for _, seeds in parts] == [3, 2]  # the first setting gets the extra one
    assert [x for _, seeds in parts for x in seeds] == eval_seeds(5)  # each seed once, in order
