"""Training cost: steps and wall time of a run's evaluations to reach a reference level."""

from __future__ import annotations

import json

from train.cost import first_reaching, main, training_cost
from train.train import main as train_main


def test_first_reaching_finds_the_first_evaluation_at_the_level():
    log = [(100, 1.0, -5.0), (200, 2.0, 3.0), (300, 3.0, 9.0)]
    assert first_reaching(log, 2.0) == {"timesteps": 200, "wall_seconds": 2.0, "value": 3.0}
    assert first_reaching(log, 3.0)["timesteps"] == 200  # reaching the level is enough
    assert first_reaching(log, 10.0) is None
    assert first_reaching([], 0.0) is None


def test_cost_of_a_tiny_run(tmp_path, capsys):
    run = tmp_path / "run"
    assert train_main(["--algo", "ppo", "--env", "HoverChase-v0", "--timesteps", "256", "--n-envs", "2",
                       "--out", str(run), "--params", "n_steps=64", "batch_size=64", "n_epochs=1",
                       "env_mix=null", "policy_kwargs={net_arch: [16]}", "--env-kwargs",
                       "episode_seconds=3.0", "--eval-freq", "64", "--eval-episodes", "2",
                       "--no-progress-bar"]) == 0
    res = training_cost(run, ["paper", "naive"])
    steps = [e["timesteps"] for e in res["evaluations"]]
    assert len(steps) >= 2 and steps == sorted(steps)
    for ref in res["references"].values():
        for hit in (ref["return"], ref["in_view"]):
            assert hit is None or hit["timesteps"] in steps
    assert main([str(run), "--reference", "paper", "--json", str(tmp_path / "c.json")]) == 0
    assert "paper: return" in capsys.readouterr().out
    assert json.loads((tmp_path / "c.json").read_text())["references"]["paper"]["level"]["mean_return"] < 1e9


def test_a_folder_without_a_run_exits_2(tmp_path, capsys):
    assert main([str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")


def test_the_json_path_is_checked_before_the_references_are_scored(tmp_path, capsys, monkeypatch):
    import pytest

    import train.cost

    def never(*args, **kwargs):
        pytest.fail("training_cost ran although --json cannot be written")

    monkeypatch.setattr(train.cost, "training_cost", never)
    for target, words in ((tmp_path / "no" / "c.json", "does not exist"), (tmp_path, "is a folder")):
        assert main([str(tmp_path), "--json", str(target)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: --json") and words in err[0], err
