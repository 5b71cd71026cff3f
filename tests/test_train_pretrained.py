"""The shipped pretrained agents load and beat the naive controller on a handful of episodes."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest

from train.agent import load_run

PRETRAINED = Path(__file__).resolve().parents[1] / "train" / "pretrained"
IDS = ["HoverChase-v0", "FixedWingChase-v0"]
ALLOWED = {"model.zip", "vecnormalize.pkl", "config.yml", "eval.json", "README.md"}


def _folder(env: str) -> Path:
    d = PRETRAINED / env
    if not (d / "model.zip").is_file():
        pytest.skip(f"no pretrained agent in {d} yet (train it with the command in docs/training.md)")
    return d


@pytest.mark.parametrize("env", IDS)
def test_pretrained_folder_is_small_and_complete(env):
    d = _folder(env)
    names = {p.name for p in d.iterdir()}
    assert {"model.zip", "vecnormalize.pkl", "config.yml"} <= names <= ALLOWED
    assert sum(p.stat().st_size for p in d.iterdir()) < 1_500_000
    pol = load_run(d, gym.make("uav_chase_env/" + env))
    assert pol.config["env"] == "uav_chase_env/" + env
    assert "command" in pol.config and pol.config["timesteps_done"] > 0


@pytest.mark.parametrize("env", IDS)
def test_pretrained_beats_naive(env):
    from baselines.evaluate import evaluate_policies

    d = _folder(env)
    res = evaluate_policies(env, [str(d), "naive"], episodes=4, seed=1000, progress=False)
    learned, naive = res["policies"][f"learned:{env}"], res["policies"]["naive"]
    assert learned["in_view_fraction"] >= naive["in_view_fraction"]
    assert learned["mean_norm_distance"] < naive["mean_norm_distance"]
