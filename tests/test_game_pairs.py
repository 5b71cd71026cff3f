"""The shipped pursuit-evasion pairs: complete, committed, matching their game, acting in it."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("stable_baselines3")

from train import game_study  # noqa: E402
from train.selfplay import PAIR_FILES  # noqa: E402
from uav_chase_env.games import pursuit_evasion_v0 as pe  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAIRS_DIR = ROOT / "train" / "pretrained" / "pursuit_evasion"
PAIRS = sorted(p for p in PAIRS_DIR.iterdir() if p.is_dir()) if PAIRS_DIR.is_dir() else []


def test_hover_free_is_shipped_complete_and_not_ignored():
    assert PAIRS_DIR / "hover_free" in PAIRS
    for pair in PAIRS:
        files = [pair / f for f in (*PAIR_FILES, "config.yml", "selfplay_results.json")]
        assert all(f.is_file() for f in files), pair
        assert sum(f.stat().st_size for f in files) < 2_000_000  # default MLPs: small files
        ignored = subprocess.run(["git", "-C", str(ROOT), "check-ignore", *map(str, files)],
                                 capture_output=True, text=True)
        assert ignored.returncode == 1, ignored.stdout  # 1: none of them is ignored


@pytest.mark.parametrize("pair", PAIRS, ids=[p.name for p in PAIRS])
def test_config_matches_the_game_the_pair_was_trained_in(pair):
    cfg = game_study.load_config(pair)
    assert pair.name == f"{cfg['airframe']}_{cfg['prey_dynamics']}"
    assert cfg["num_chasers"] == 1 and cfg["round"] == cfg["rounds"]
    env = pe.parallel_env(**game_study.game_kwargs(cfg, "numpy"))
    for side, agent in (("chaser", "chaser_0"), ("prey", "prey_0")):
        pol = game_study.pair_policy(pair, side)
        assert pol.model.observation_space.shape == env.observation_space(agent).shape, side
        assert pol.model.action_space.shape == env.action_space(agent).shape, side
        assert pol.norm.obs_rms.mean.shape == env.observation_space(agent).shape, side
    # The steps trained are those the config states (each model's own record).
    assert cfg["total_timesteps"] == sum(t["timesteps"] for t in cfg["training"].values())
    assert len(cfg["training"]) == 2 * cfg["rounds"]


def _play(pair, backend, steps=40):
    cfg = game_study.load_config(pair)
    env = pe.parallel_env(**game_study.game_kwargs(cfg, backend))
    chaser, prey = game_study.pair_policy(pair, "chaser"), game_study.pair_policy(pair, "prey")
    obs, _ = env.reset(seed=1000)
    acts = []
    for _ in range(steps):
        a = {"chaser_0": chaser.predict(obs["chaser_0"][None])[0][0],
             "prey_0": prey.predict(obs["prey_0"][None])[0][0]}
        for agent, act in a.items():
            assert env.action_space(agent).contains(act.astype(np.float32)), agent
        acts.append(np.concatenate([a["chaser_0"], a["prey_0"]]))
        obs, rew, term, trunc, _ = env.step(a)
        assert rew["prey_0"] in (-1.0, 0.0)
        if term["prey_0"] or trunc["prey_0"]:
            break
    return np.array(acts)


@pytest.mark.parametrize("pair", PAIRS, ids=[p.name for p in PAIRS])
def test_the_pair_acts_in_the_parallel_env_alike_on_both_backends(pair):
    numpy_acts, default_acts = _play(pair, "numpy"), _play(pair, None)
    assert numpy_acts.shape == default_acts.shape and np.abs(numpy_acts).max() > 0
    np.testing.assert_allclose(numpy_acts, default_acts, atol=1e-4)


def test_the_study_runs_on_two_short_episodes(tmp_path, monkeypatch, capsys):
    short = game_study.game_kwargs

    def shorter(cfg, backend=None):  # 2 s episodes: the wiring, not the figures
        return {**short(cfg, backend), "episode_seconds": 2.0}

    monkeypatch.setattr(game_study, "game_kwargs", shorter)
    pair = PAIRS_DIR / "hover_free"
    assert game_study.main(["--pair", str(pair), "--episodes", "2", "--out", str(tmp_path)]) == 0
    js, md = tmp_path / "game_hover_free.json", tmp_path / "game_hover_free.md"
    import json

    study = json.loads(js.read_text())
    assert study["chasers"] == ["paper", "kalman", "learned"]
    assert study["preys"] == ["straight", "evasive", "flee", "learned"]
    assert study["seeds"] == [1000, 1001]
    for c in study["chasers"]:
        for p in study["preys"]:
            e = study["in_view"][c][p]
            assert 0.0 <= e["ci95"][0] <= e["mean"] <= e["ci95"][1] <= 1.0
    assert md.read_text() == game_study.to_markdown(study)
    assert "learned prey" in capsys.readouterr().out


def test_the_study_refuses_an_incomplete_pair(tmp_path, capsys):
    assert game_study.main(["--pair", str(tmp_path), "--episodes", "2", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "chaser.zip" in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_the_escape_plot_runs_on_two_short_episodes(tmp_path):
    pytest.importorskip("matplotlib")
    import json
    import runpy

    script = runpy.run_path(str(ROOT / "scripts" / "game_escape_plot.py"))
    main = script["main"]
    # 2 s episodes: the script's own namespace (run_path's, discarded after the test) gets them.
    main.__globals__["game_kwargs"] = lambda cfg, backend=None: {
        **game_study.game_kwargs(cfg, backend), "episode_seconds": 2.0}
    pair = PAIRS_DIR / "fixed_wing_free"
    assert main(["--pair", str(pair), "--episodes", "2", "--out", str(tmp_path)]) == 0
    facts = json.loads((tmp_path / "game_escape_fixed_wing_free.json").read_text())
    assert facts["seeds"] == [1000, 1001] and 1 <= len(facts["plotted"]) <= 2
    assert all(ep["seconds"] <= 2.0 + 1e-9 for ep in facts["plotted"])
    assert (tmp_path / "game_escape_fixed_wing_free.png").stat().st_size > 1000
    assert main(["--pair", str(pair), "--chaser", "naive", "--out", str(tmp_path)]) == 2


def test_the_study_refuses_an_out_under_a_file_before_running(tmp_path, capsys):
    file = tmp_path / "file"
    file.write_text("keep")
    for out in (file, file / "results"):
        assert game_study.main(["--pair", str(PAIRS_DIR / "hover_free"), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and "--out" in err and len(err.strip().splitlines()) == 1
    assert file.read_text() == "keep"
