"""train.selfplay: a tiny smoke run, its resume and its bad input (no real training)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("stable_baselines3")

from train import selfplay  # noqa: E402

TINY = ["--airframe", "hover", "--prey-dynamics", "free", "--timesteps-per-round", "32", "--n-envs", "2",
        "--eval-episodes", "2", "--env-kwargs", "backend=numpy", "episode_seconds=2.0",
        "prey_sensing_delay=0.3"]


def test_smoke_run_resume_and_matrix(tmp_path, capsys):
    out = tmp_path / "pe"
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(out)]) == 0
    r1 = out / "round_01"
    for name in ("prey.zip", "prey_vecnormalize.pkl", "chaser.zip", "chaser_vecnormalize.pkl"):
        assert (r1 / name).exists()
    stamp = (r1 / "chaser.zip").stat().st_mtime_ns
    res = json.loads((out / "results.json").read_text())
    assert res["chasers"] == ["paper", "kalman", "chaser_r1"]
    assert res["preys"] == ["straight", "evasive", "flee", "prey_r1"]
    assert all(0.0 <= res["in_view"][c][p] <= 1.0 for c in res["chasers"] for p in res["preys"])
    # Resume with one more round: round 1 is kept, round 2 trained, the matrix grown.
    assert selfplay.main([*TINY, "--rounds", "2", "--out", str(out)]) == 0
    assert (r1 / "chaser.zip").stat().st_mtime_ns == stamp
    assert (out / "round_02" / "chaser.zip").exists()
    res = json.loads((out / "results.json").read_text())
    assert res["rounds"] == 2
    assert set(res["in_view"]["chaser_r2"]) == {"straight", "evasive", "flee", "prey_r1", "prey_r2"}
    assert "chaser_r2" in capsys.readouterr().out


def test_bad_input_exits_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "pe"
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(out), "--env-kwargs", "dt=-1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "dt" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()  # nothing written
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    other = [a if a != "hover" else "fixed_wing" for a in TINY]
    assert selfplay.main([*other, "--rounds", "1", "--out", str(out)]) == 2
    assert "airframe" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        selfplay.main(["--airframe", "hover"])
    assert e.value.code == 2


def test_chaser_init_starts_round_one_and_export_ships_the_last_pair(tmp_path):
    out, pair = tmp_path / "pe", tmp_path / "pair"
    init = "train/pretrained/HoverChase-v0"
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(out), "--chaser-init", init,
                          "--export", str(pair)]) == 0
    from stable_baselines3 import PPO

    start = PPO.load(f"{init}/model.zip", device="cpu")
    learned = PPO.load(str(out / "round_01" / "chaser.zip"), device="cpu")
    # The chaser starts from the shipped agent's weights: 32 steps of PPO move them only slightly,
    # while a freshly initialised network's differ from them by far more.
    w0 = start.policy.state_dict()["mlp_extractor.policy_net.0.weight"]
    w1 = learned.policy.state_dict()["mlp_extractor.policy_net.0.weight"]
    assert float((w1 - w0).abs().max()) < 0.05
    for name in (*selfplay.PAIR_FILES, "config.yml", "selfplay_results.json"):
        assert (pair / name).is_file()
    assert (pair / "prey.zip").read_bytes() == (out / "round_01" / "prey.zip").read_bytes()
    import yaml

    cfg = yaml.safe_load((pair / "config.yml").read_text())
    assert (cfg["airframe"], cfg["prey_dynamics"], cfg["round"]) == ("hover", "free", 1)
    assert cfg["chaser_init"] == init
    assert set(cfg["training"]) == {"round_01/prey", "round_01/chaser"}
    assert cfg["total_timesteps"] == sum(t["timesteps"] for t in cfg["training"].values()) >= 64


def test_export_never_replaces_other_files(tmp_path, capsys):
    out, dest = tmp_path / "pe", tmp_path / "mine"
    dest.mkdir()
    (dest / "config.yml").write_text("algo: ppo\n")  # a folder of the user's own (a run, say)
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(out), "--export", str(dest)]) == 2
    _one_error_line(capsys, "--export", "other files")
    assert not out.exists() and (dest / "config.yml").read_text() == "algo: ppo\n"


def test_a_chaser_init_without_an_agent_exits_2(tmp_path, capsys):
    out = tmp_path / "pe"
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(out), "--chaser-init", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "--chaser-init" in err and "model.zip" in err
    assert not out.exists()


def _one_error_line(capsys, *words):
    err = capsys.readouterr().err
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1, err
    assert all(w in err for w in words), err


@pytest.mark.parametrize("kwarg, word", [("camera=gimbal", "camera"), ("num_chasers=2", "num_chasers"),
                                         ("scenario_options=x", "scenario_options")])
def test_a_game_the_run_cannot_play_exits_2_before_writing(tmp_path, capsys, kwarg, word):
    out = tmp_path / "pe"
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(out), "--env-kwargs", kwarg]) == 2
    _one_error_line(capsys, word)
    assert not out.exists()  # no selfplay.yml left behind


def test_output_paths_under_a_file_exit_2_before_training(tmp_path, capsys):
    file = tmp_path / "file"
    file.write_text("keep")
    out = tmp_path / "pe"
    for flags, flag in ((["--out", str(file)], "--out"), (["--out", str(file / "pe")], "--out"),
                        (["--out", str(out), "--export", str(file)], "--export"),
                        (["--out", str(out), "--export", str(file / "pair")], "--export")):
        assert selfplay.main([*TINY, "--rounds", "1", *flags]) == 2
        _one_error_line(capsys, flag, str(file))
    assert file.read_text() == "keep" and not out.exists()  # checked before anything was written


def test_a_chaser_init_that_does_not_fit_the_game_exits_2_before_writing(tmp_path, capsys):
    out = tmp_path / "pe"
    init = "train/pretrained/FixedWingChase-v0-gimbal"  # 60-dim gimbal observations, the game's are 56
    fixed_wing = [a if a != "hover" else "fixed_wing" for a in TINY]
    assert selfplay.main([*fixed_wing, "--rounds", "1", "--out", str(out), "--chaser-init", init]) == 2
    _one_error_line(capsys, "--chaser-init", init, "(60,)", "(56,)")
    assert not out.exists()  # no prey trained, no selfplay.yml to refuse a corrected rerun


def test_a_chaser_init_of_the_other_airframe_exits_2_before_writing(tmp_path, capsys):
    """The fixed wing's agent has the hover game's shapes but flies another airframe."""
    out = tmp_path / "pe"
    init = "train/pretrained/FixedWingChase-v0"
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(out), "--chaser-init", init]) == 2
    _one_error_line(capsys, "--chaser-init", "FixedWingChase-v0", "hover")
    assert not out.exists()


def test_an_out_that_holds_a_training_run_is_refused(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.yml").write_text("algo: ppo\n")
    (run / "model.zip").write_text("a model")
    assert selfplay.main([*TINY, "--rounds", "1", "--out", str(run)]) == 2
    _one_error_line(capsys, str(run), "already holds a run")
    assert sorted(p.name for p in run.iterdir()) == ["config.yml", "model.zip"]
