"""``python -m baselines.tune``: grid expansion, training-seed guard, ranking, CLI errors."""

from __future__ import annotations

import pytest

from baselines import tune


def test_grid_expands_to_every_combination_keeping_fixed_options():
    grid = tune.parse_grid(["radius_factor=0.5,1.0", "lead=0"])
    assert grid == {"radius_factor": ["0.5", "1.0"], "lead": ["0"]}
    assert tune.grid_specs("standoff:estimator=paper", grid) == [
        "standoff:estimator=paper,radius_factor=0.5,lead=0",
        "standoff:estimator=paper,radius_factor=1.0,lead=0",
    ]
    for bad in (["lead"], ["lead="], ["=1"], ["lead=1", "lead=2"], ["lead=[1"]):
        with pytest.raises(ValueError, match="--grid"):
            tune.parse_grid(bad)


def test_tune_ranks_by_mean_in_view_and_refuses_held_out_seeds():
    specs = ["standoff:margin=0", "standoff"]
    settings = ["episode_seconds=6", "episode_seconds=6,lost_time=.inf"]
    rows = tune.tune("FixedWingChase-v0", specs, settings, 2, 0)
    assert [len(r["in_view"]) for r in rows] == [2, 2]
    assert rows[0]["mean"] >= rows[1]["mean"]
    assert rows[0]["policy"] == "standoff"  # a 30 m footprint cannot hold the circle
    with pytest.raises(ValueError, match="training range"):
        tune.tune("FixedWingChase-v0", specs, ["default"], 20, 990)


def test_cli_prints_the_table_and_errors_in_one_line(capsys):
    assert tune.main(["--env", "FixedWingChase-v0", "--policy", "standoff", "--grid", "lead=0,1.5",
                      "--settings", "episode_seconds=3", "--episodes", "2", "--top", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("FixedWingChase-v0  seeds=0..1") and len(out) == 3
    assert tune.main(["--env", "FixedWingChase-v0", "--policy", "standoff", "--grid", "lead=0",
                      "--seed", "1000", "--episodes", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: seeds 1000..1001 leave the training range") and err.count("\n") == 1
    assert tune.main(["--env", "FixedWingChase-v0", "--policy", "standoff", "--grid", "speed=1",
                      "--episodes", "1", "--settings", "episode_seconds=1"]) == 2
    assert "speed" in capsys.readouterr().err
