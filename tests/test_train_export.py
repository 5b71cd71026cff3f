"""``train.export`` (agent folders) and ``train.compare`` (held-out tables)."""

from __future__ import annotations

import pytest
import yaml

from train import rundir
from train.compare import BOUND_ROW, SETTINGS, compare, gap_closed, markdown
from train.export import checkpoint_steps, export_run
from train.export import main as export_main
from train.train import main as train_main

from .conftest import one_line_error


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("export") / "run"
    argv = ["--algo", "ppo", "--env", "HoverChase-v0", "--timesteps", "128", "--n-envs", "2",
            "--out", str(run), "--params", "n_steps=32", "batch_size=32", "n_epochs=1", "env_mix=null",
            "policy_kwargs={net_arch: [8]}", "--env-kwargs", "episode_seconds=1.0", "--eval-freq", "64",
            "--checkpoint-freq", "64", "--eval-episodes", "1", "--no-progress-bar"]
    assert train_main(argv) == 0
    return run


@pytest.mark.parametrize("best", [False, True])
def test_export_writes_only_the_agent_files(tiny_run, tmp_path, best):
    out = export_run(tiny_run, tmp_path / "agent", best=best)
    assert sorted(p.name for p in out.iterdir()) == sorted([rundir.CONFIG, rundir.MODEL, rundir.VECNORM])
    cfg = yaml.safe_load((out / rundir.CONFIG).read_text())
    assert cfg["command"][0].startswith("python -m train.train --algo ppo")
    assert ("selected_at_timesteps" in cfg) == best
    from train.agent import load_run

    load_run(out)


def test_export_a_checkpoint_scores_like_the_model_it_copies(tiny_run, tmp_path, capsys):
    import filecmp

    steps = checkpoint_steps(tiny_run)
    assert steps and (tiny_run / rundir.CHECKPOINTS / f"model_{steps[0]}_steps.zip").is_file()
    out = tmp_path / "ck"
    assert export_main([str(tiny_run), str(out), "--checkpoint", str(steps[0])]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted([rundir.CONFIG, rundir.MODEL, rundir.VECNORM])
    ck = tiny_run / rundir.CHECKPOINTS
    assert filecmp.cmp(out / rundir.MODEL, ck / f"model_{steps[0]}_steps.zip", shallow=False)
    assert filecmp.cmp(out / rundir.VECNORM, ck / f"model_vecnormalize_{steps[0]}_steps.pkl", shallow=False)
    cfg = yaml.safe_load((out / rundir.CONFIG).read_text())
    assert cfg["checkpoint_timesteps"] == cfg["timesteps_done"] == steps[0]
    assert cfg["export_command"].endswith(f"--checkpoint {steps[0]}")
    from train.agent import load_run

    load_run(out)
    capsys.readouterr()
    bad = tmp_path / "bad"
    assert export_main([str(tiny_run), str(bad), "--checkpoint", "7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"no checkpoint at 7 steps (it has: {steps[0]}" in err[0]
    assert not bad.exists()
    with pytest.raises(SystemExit):  # argparse: not both
        export_main([str(tiny_run), str(bad), "--best", "--checkpoint", str(steps[0])])
    with pytest.raises(ValueError, match="not both"):
        export_run(tiny_run, bad, best=True, checkpoint=steps[0])


def test_export_bad_run(tmp_path, capsys):
    assert export_main([str(tmp_path / "nope"), str(tmp_path / "x")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_compare_table(tiny_run):
    res = compare("HoverChase-v0", str(tiny_run), episodes=2, seed=1000, settings=["default", "delay"],
                  policies=["paper", "naive"], extra_kwargs={"episode_seconds": 1.0})
    assert set(res["settings"]) == {"default", "delay"}
    assert res["settings"]["delay"]["env_kwargs"] == {"delay": 1.0, "episode_seconds": 1.0}
    table = markdown(res)
    assert table.count("\n") == 2 + 2 * 3 and "paper)" in table
    # The per-episode values (seed order) that pair the policies in train.verdict.
    for s in res["settings"].values():
        for m in s["policies"].values():
            assert "episodes" not in m and len(m["in_view_per_episode"]) == 2
            assert abs(sum(m["in_view_per_episode"]) / 2 - m["in_view_fraction"]) < 1e-6
            assert abs(sum(m["in_view_horizon_per_episode"]) / 2 - m["in_view_horizon_fraction"]) < 1e-6
            assert abs(sum(m["time_to_loss_per_episode"]) / 2 - m["mean_time_to_loss"]) < 1e-3
            assert all(0 < t <= 1.0 for t in m["time_to_loss_per_episode"])  # the 1 s horizon


def test_compare_with_the_bound_row_and_the_paper_and_stop_and_go_settings(tiny_run):
    import json

    assert SETTINGS["lost_time_inf"] == {"lost_time": float("inf")}
    assert SETTINGS["stop_and_go"] == {"scenario": "stop_and_go"}
    res = compare("HoverChase-v0", str(tiny_run), episodes=2, seed=1000,
                  settings=["lost_time_inf", "stop_and_go"], policies=["paper"],
                  extra_kwargs={"episode_seconds": 2.0}, bound=True)
    json.dumps(res, allow_nan=False)  # lost_time=inf is written as "inf"
    assert res["settings"]["lost_time_inf"]["env_kwargs"] == {"lost_time": "inf", "episode_seconds": 2.0}
    for s in res["settings"].values():
        pols = s["policies"]
        assert list(pols)[-1] == BOUND_ROW
        b = pols[BOUND_ROW]
        assert b["in_view_horizon_fraction"] <= b["reachability_upper"]
        assert b["in_view_horizon_fraction"] >= pols["paper"]["in_view_horizon_fraction"]
        for m in pols.values():
            assert m["mean_distance_m"] == m["mean_planar_distance"]
            assert m["mean_time_to_loss"] == pytest.approx(2.0)  # never lost with lost_time=inf
    table = markdown(res)
    head = table.splitlines()[0]
    for col in ("in-view/horizon", "gap closed", "time to loss [s]"):
        assert col in head
    assert table.count("*bound* (oracle") == 2


def test_gap_closed_is_the_share_of_the_paper_to_bound_gap():
    paper, bound = {"in_view_horizon_fraction": 0.2}, {"in_view_horizon_fraction": 0.6}
    assert gap_closed({"in_view_horizon_fraction": 0.5}, paper, bound) == pytest.approx(0.75)
    assert gap_closed({"in_view_horizon_fraction": 0.1}, paper, bound) == pytest.approx(-0.25)
    assert gap_closed({"in_view_horizon_fraction": 0.5}, paper, paper) is None  # no gap to close
    assert gap_closed({"in_view_horizon_fraction": 0.5}, paper, None) is None


@pytest.mark.parametrize("seed,episodes", [(0, 5), (9_990, 20)])
def test_compare_refuses_seeds_that_are_not_held_out(tiny_run, seed, episodes):
    with pytest.raises(ValueError, match="held out"):
        compare("HoverChase-v0", str(tiny_run), episodes=episodes, seed=seed, settings=["default"],
                policies=["naive"])


def test_export_never_overwrites_a_run(tiny_run, tmp_path, capsys):
    import shutil

    other = tmp_path / "other"
    shutil.copytree(tiny_run, other)
    before = (other / rundir.MODEL).read_bytes()
    assert export_main([str(tiny_run), str(other)]) == 2
    assert "holds a training run" in capsys.readouterr().err
    assert (other / rundir.MODEL).read_bytes() == before
    assert export_main([str(tiny_run), str(tiny_run)]) == 2
    assert "the folder being exported" in capsys.readouterr().err
    agent = export_run(tiny_run, tmp_path / "agent")
    assert export_main([str(tiny_run), str(agent), "--best"]) == 0  # an earlier export is replaced
    assert "selected_at_timesteps" in yaml.safe_load((agent / rundir.CONFIG).read_text())


@pytest.mark.parametrize("argv", [["--episodes", "0"], ["--seed", "-1"]])
def test_compare_numeric_flags(capsys, argv):
    from train.compare import main as compare_main

    with pytest.raises(SystemExit) as e:
        compare_main(["--env", "HoverChase-v0", "--agent", "x", *argv])
    assert e.value.code == 2 and argv[0] in capsys.readouterr().err


def test_export_into_a_file_is_one_line_before_loading_the_run(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("mine")
    # RUN_DIR need not exist: DEST is checked first, before the model is loaded.
    assert export_main([str(tmp_path / "no_run"), str(afile)]) == 2
    assert f"DEST {afile}: is a file" in one_line_error(capsys)
    assert afile.read_text() == "mine"


def test_compare_refuses_a_classical_agent(capsys):
    from train.compare import main as compare_main

    assert compare_main(["--env", "HoverChase-v0", "--agent", "naive", "--policies", "paper",
                         "--episodes", "2", "--settings", "default"]) == 2
    assert "--agent 'naive' is not a run folder" in one_line_error(capsys)


@pytest.mark.parametrize("flag,target,words", [
    ("--json", "DIR", "is a folder"), ("--markdown", "/nonexistent/x.md", "/nonexistent does not exist")])
def test_compare_checks_its_outputs_before_comparing(flag, target, words, tmp_path, capsys, monkeypatch):
    import train.compare as tc

    def never(*a, **k):
        raise AssertionError("compared before checking the outputs")

    monkeypatch.setattr(tc, "compare", never)
    target = str(tmp_path) if target == "DIR" else target
    assert tc.main(["--env", "HoverChase-v0", "--agent", "runs/x", flag, target]) == 2
    err = one_line_error(capsys)
    assert f"{flag} {target}" in err and words in err


def test_compare_defaults_to_the_policies_of_the_airframe(tiny_run):
    from train.compare import default_policies

    assert default_policies("HoverChase-v0") == ["paper", "kalman", "kalman_climb", "naive"]
    fw = ["paper", "kalman", "kalman_climb", "naive", "orbit", "standoff"]
    assert default_policies("uav_chase_env/FixedWingChase-v0") == fw
    res = compare("HoverChase-v0", str(tiny_run), episodes=2, seed=1000, settings=["default"],
                  extra_kwargs={"episode_seconds": 1.0})  # no orbit: it needs a fixed wing
    assert list(res["settings"]["default"]["policies"]) == ["learned:run", "paper", "kalman", "kalman_climb",
                                                            "naive"]


def test_compare_bound_refuses_the_gimbal_before_evaluating(capsys):
    from train.compare import main as compare_main

    assert compare_main(["--env", "HoverChase-v0", "--agent", "runs/x", "--bound", "--episodes", "2",
                         "--settings", "default", "--env-kwargs", "camera=gimbal"]) == 2
    assert "camera='gimbal' is not supported by the oracle" in one_line_error(capsys)


def test_export_never_replaces_files_that_are_not_an_earlier_export(tiny_run, tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / rundir.MODEL).write_text("mine")
    assert export_main([str(tiny_run), str(mine)]) == 2
    err = one_line_error(capsys)
    assert str(mine) in err and "not an earlier export" in err, err
    assert sorted(p.name for p in mine.iterdir()) == [rundir.MODEL]
    assert (mine / rundir.MODEL).read_text() == "mine"
    empty = tmp_path / "empty"
    empty.mkdir()
    assert export_main([str(tiny_run), str(empty)]) == 0  # an empty folder holds nothing to lose
    assert (empty / rundir.MODEL).is_file()
