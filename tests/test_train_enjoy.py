"""``python -m train.enjoy``: headless runs and recordings."""

from __future__ import annotations

import pytest

from train.enjoy import main
from train.train import main as train_main


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("enjoy") / "run"
    argv = ["--algo", "ppo", "--env", "HoverChase-v0", "--timesteps", "64", "--n-envs", "2",
            "--out", str(run),
            "--params", "n_steps=32", "batch_size=32", "n_epochs=1", "env_mix=null",
            "policy_kwargs={net_arch: [8]}",
            "--env-kwargs", "episode_seconds=1.0", "--eval-freq", "0", "--checkpoint-freq", "0",
            "--eval-episodes", "1", "--no-progress-bar"]
    assert train_main(argv) == 0
    return run


def test_headless_run_prints_episodes(tiny_run, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main([str(tiny_run), "--episodes", "2"]) == 0
    out = capsys.readouterr().out
    assert "episode 0 (seed 1000)" in out and "episode 1 (seed 1001)" in out


def test_episode_stats_are_those_of_baselines_evaluate(tiny_run, monkeypatch):
    """The same seeds and metrics as ``baselines.evaluate`` (in view: visible steps over the
    episode's steps, and over the horizon)."""
    from baselines.evaluate import evaluate_policies
    from train.enjoy import build_parser, run

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    stats = run(build_parser().parse_args([str(tiny_run), "--episodes", "2", "--seed", "1000"]))
    ref = evaluate_policies("HoverChase-v0", [str(tiny_run)], episodes=2, seed=1000,
                            env_kwargs={"episode_seconds": 1.0}, progress=False)
    rows = next(iter(ref["policies"].values()))["episodes"]
    for ours, theirs in zip(stats, rows, strict=True):
        assert ours["seed"] == theirs["seed"] and ours["steps"] == theirs["steps"]
        assert ours["in_view_fraction"] == pytest.approx(theirs["in_view_fraction"])
        assert ours["in_view_horizon_fraction"] == pytest.approx(theirs["in_view_horizon_fraction"])
        assert ours["return"] == pytest.approx(theirs["return"], rel=1e-5)


def test_record_gif(tiny_run, tmp_path):
    pytest.importorskip("uav_chase_env.rendering")
    out = tmp_path / "a.gif"
    assert main([str(tiny_run), "--record", str(out), "--frame-skip", "3"]) == 0
    assert out.stat().st_size > 1000 and out.read_bytes()[:3] == b"GIF"


@pytest.mark.parametrize("argv,words", [(["--record", "x.avi"], ".mp4 or .gif"),
                                        (["--episodes", "0"], "episodes"),
                                        (["--env-kwargs", "warp=1"], "warp")])
def test_bad_input(tiny_run, capsys, argv, words):
    try:
        code = main([str(tiny_run), *argv])
    except SystemExit as e:  # argparse-level errors
        code = e.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and words in err


def test_missing_run(capsys, tmp_path):
    assert main([str(tmp_path / "nope")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("argv,words", [
    (["--record", "/nonexistent/fw.gif"], "does not exist"),
    (["--record", "{tmp}/folder.gif"], "is a folder"),
    (["--record", "{tmp}/out.avi"], ".mp4 or .gif"),
    (["--frame-skip", "0"], "--frame-skip"),
    (["--episodes", "-3"], "--episodes"),
    (["--seed", "-1"], "--seed"),
])
def test_bad_output_and_numbers_fail_before_any_episode(tiny_run, capsys, tmp_path, argv, words):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    (tmp_path / "folder.gif").mkdir()
    try:
        code = main([str(tiny_run), *argv])
    except SystemExit as e:  # argparse-level errors
        code = e.code
    assert code == 2
    out, err = capsys.readouterr()
    assert err.startswith("error:") and words in err and "\n" not in err.strip(), err
    assert "episode 0" not in out  # refused up front, not after playing the episode


def test_unwritable_record_folder(tiny_run, capsys, tmp_path):
    import os

    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write anywhere")
        assert main([str(tiny_run), "--record", str(locked / "a.gif")]) == 2
        assert "not writable" in capsys.readouterr().err
    finally:
        locked.chmod(0o700)
