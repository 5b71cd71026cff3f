"""train.game_vec: SB3's VecEnv over one side of the batched game."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("stable_baselines3")

from baselines.policies import PaperController  # noqa: E402
from train.game_vec import GameSideVecEnv  # noqa: E402
from uav_chase_env.games import pursuit_evasion_v0 as pe  # noqa: E402
from uav_chase_env.games.policies import StraightPrey  # noqa: E402

KW = {"backend": "numpy", "episode_seconds": 1.0}


def test_prey_side_steps_all_games_and_reports_episode_ends():
    cfg = pe.batch(1, **KW).cfg
    venv = GameSideVecEnv(pe.as_prey_env(PaperController(cfg), num_games=3, **KW))
    venv.seed(5)
    obs = venv.reset()
    assert obs.shape == (3,) + venv.observation_space.shape
    again = GameSideVecEnv(pe.as_prey_env(PaperController(cfg), num_games=3, **KW))
    again.seed(5)
    np.testing.assert_array_equal(again.reset(), obs)  # sub-env i seeded 5 + i, like SB3's
    for t in range(10):  # 1 s of 0.1 s steps: the horizon ends every game at the 10th
        obs, rew, done, infos = venv.step(np.ones((3, 2), dtype=np.float32))
        assert set(rew.tolist()) <= {-1.0, 0.0}
        assert done.all() == (t == 9)
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert all(info["terminal_observation"].shape == obs.shape[1:] for info in infos)


def test_chaser_side_needs_one_chaser_per_game():
    with pytest.raises(ValueError, match="num_chasers"):
        GameSideVecEnv(pe.as_chaser_env(StraightPrey(), num_games=2, num_chasers=2, **KW))
    venv = GameSideVecEnv(pe.as_chaser_env(StraightPrey(), num_games=2, **KW))
    assert venv.num_envs == 2 and venv.action_space.shape == (3,)
