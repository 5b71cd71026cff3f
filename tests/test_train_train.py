"""Training CLI: smoke runs of every algorithm, resume, Ctrl-C, bad input."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest
import yaml
from stable_baselines3.common.callbacks import BaseCallback

from train import rundir
from train.train import EXIT_INTERRUPTED, main

from .conftest import one_line_error

TINY = {
    "ppo": ["n_steps=64", "batch_size=64", "n_epochs=1", "env_mix=null", "policy_kwargs={net_arch: [16]}"],
    "sac": ["learning_starts=64", "batch_size=32", "buffer_size=2000", "policy_kwargs={net_arch: [16]}"],
    "td3": ["learning_starts=64", "batch_size=32", "buffer_size=2000", "policy_kwargs={net_arch: [16]}"],
}


def tiny_argv(algo: str, out, timesteps: int = 256, env: str = "HoverChase-v0") -> list[str]:
    return ["--algo", algo, "--env", env, "--timesteps", str(timesteps), "--n-envs", "2", "--out", str(out),
            "--params", *TINY[algo], "--env-kwargs", "episode_seconds=3.0",
            "--eval-freq", "128", "--eval-episodes", "2", "--checkpoint-freq", "128", "--no-progress-bar"]


def _config(run):
    return yaml.safe_load((run / rundir.CONFIG).read_text())


@pytest.mark.parametrize("algo,env", [("ppo", "HoverChase-v0"), ("sac", "FixedWingChase-v0"),
                                      ("td3", "HoverChase-v0")])
def test_smoke_training_writes_a_complete_run_folder(tmp_path, algo, env):
    run = tmp_path / "run"
    assert main(tiny_argv(algo, run, env=env)) == 0
    for name in (rundir.CONFIG, rundir.COMMAND, rundir.MODEL, rundir.VECNORM, rundir.EVAL,
                 rundir.EVALUATIONS, rundir.REFERENCE):
        assert (run / name).is_file(), name
    assert (run / rundir.REPLAY).is_file() == (algo != "ppo")
    assert any((run / rundir.CHECKPOINTS).iterdir())
    assert any((run / rundir.TENSORBOARD).rglob("events.out.tfevents.*"))
    assert (run / rundir.BEST / rundir.MODEL).is_file()
    cfg = _config(run)
    assert cfg["algo"] == algo and cfg["env"] == "uav_chase_env/" + env
    assert cfg["timesteps_done"] >= 256 and cfg["interrupted"] is False
    assert cfg["env_kwargs"] == {"episode_seconds": 3.0}
    assert cfg["history"][0]["training_seeds"] == [0, 1]
    assert "--algo " + algo in (run / rundir.COMMAND).read_text()
    ev = np.load(run / rundir.EVALUATIONS)
    assert ev["results"].shape[1] == 2 and list(ev["timesteps"]) == sorted(ev["timesteps"])
    ref = json.loads((run / rundir.REFERENCE).read_text())
    assert ref["seeds"] == [10_000, 10_001] and np.isfinite(ref["paper_mean_return"])
    final = json.loads((run / rundir.EVAL).read_text())
    assert final["seeds"] == [10_000, 10_001] and set(final["policies"]) == {"learned:run", "paper"}


def test_env_mix_trains_and_evaluates_every_setting(tmp_path):
    run = tmp_path / "run"
    argv = tiny_argv("ppo", run, timesteps=128)
    argv[argv.index("env_mix=null")] = "env_mix=[{}, {delay: 1.0}]"
    assert main(argv) == 0
    final = json.loads((run / rundir.EVAL).read_text())
    assert [s["env_kwargs"] for s in final["settings"]] == [
        {"episode_seconds": 3.0}, {"episode_seconds": 3.0, "delay": 1.0}]
    assert [s["seeds"] for s in final["settings"]] == [[10_000], [10_001]]
    ref = json.loads((run / rundir.REFERENCE).read_text())
    assert len(ref["settings"]) == 2 and ref["seeds"] == [10_000, 10_001]
    assert _config(run)["hyperparams"]["env_mix"] == [{}, {"delay": 1.0}]


def _vecnorm_count(run):
    import pickle

    with open(run / rundir.VECNORM, "rb") as f:
        return pickle.load(f).obs_rms.count


def test_resume_continues_timesteps_normalisation_and_evaluations(tmp_path):
    run = tmp_path / "run"
    assert main(tiny_argv("ppo", run, timesteps=256)) == 0
    count0 = _vecnorm_count(run)
    n_evals0 = len(np.load(run / rundir.EVALUATIONS)["timesteps"])
    assert main(["--resume", str(run), "--timesteps", "512", "--no-progress-bar"]) == 0
    cfg = _config(run)
    assert cfg["timesteps_done"] == 512 and cfg["resumes"] == 1
    # The statistics went on from the saved ones (not restarted): 256 more observations.
    assert _vecnorm_count(run) == pytest.approx(count0 + 256, abs=2)
    assert len(np.load(run / rundir.EVALUATIONS)["timesteps"]) > n_evals0
    # The resumed block trains on fresh seeds of the training range.
    assert [h["training_seeds"] for h in cfg["history"]] == [[0, 1], [2, 3]]
    assert len((run / rundir.COMMAND).read_text().splitlines()) == 2
    # Nothing left to do: a clear error, no traceback.
    assert main(["--resume", str(run), "--no-progress-bar"]) == 2


def test_resume_restores_the_replay_buffer(tmp_path):
    from stable_baselines3 import SAC

    run = tmp_path / "run"
    assert main(tiny_argv("sac", run, timesteps=200)) == 0
    assert main(["--resume", str(run), "--timesteps", "300", "--no-progress-bar"]) == 0
    model = SAC.load(run / rundir.MODEL)
    model.load_replay_buffer(run / rundir.REPLAY)
    assert model.num_timesteps >= 300  # off-policy collection rounds up to whole train_freq rounds
    # Every transition of both blocks is kept (2 sub-envs per buffer row).
    assert model.replay_buffer.size() * 2 == model.num_timesteps


class _CtrlC(BaseCallback):
    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.n_calls >= self.at:
            raise KeyboardInterrupt
        return True


def test_ctrl_c_saves_the_model_and_resume_finishes(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(tiny_argv("ppo", run, timesteps=512), callbacks=[_CtrlC(70)]) == EXIT_INTERRUPTED
    assert "interrupted" in capsys.readouterr().err
    cfg = _config(run)
    assert cfg["interrupted"] is True and 0 < cfg["timesteps_done"] < 512
    assert (run / rundir.MODEL).is_file() and (run / rundir.VECNORM).is_file()
    assert not (run / rundir.EVAL).exists()
    assert main(["--resume", str(run), "--no-progress-bar"]) == 0
    assert _config(run)["timesteps_done"] >= 512 and _config(run)["interrupted"] is False


def test_sigterm_of_a_background_job_saves_the_run(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    run = tmp_path / "run"
    argv = tiny_argv("ppo", run, timesteps=10_000_000)
    # Started like a shell's background job: SIGINT ignored, so only our handler can save it.
    proc = subprocess.Popen([sys.executable, "-m", "train.train", *argv], stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    deadline = time.time() + 60
    while not any((run / rundir.TENSORBOARD).rglob("events.out.tfevents.*")) and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert "interrupted at" in err and (run / rundir.MODEL).is_file()
    assert _config(run)["interrupted"] is True


@pytest.mark.parametrize("argv,words", [
    (["--algo", "ppo", "--env", "Pong-v0"], "unknown env"),
    (["--algo", "ppo", "--env", "HoverChase-v0", "--env-kwargs", "delay=0.55"], "delay"),
    (["--algo", "ppo", "--env", "HoverChase-v0", "--env-kwargs", "warp=9"], "warp"),
    (["--algo", "ppo", "--env", "HoverChase-v0", "--params", "n_envs=0"], "n_envs"),
    (["--algo", "ppo", "--env", "HoverChase-v0", "--seed", "990", "--n-envs", "32"], "training range"),
    (["--algo", "ppo", "--env", "HoverChase-v0", "--params", "learning_rate=fast"], "learning_rate"),
    (["--env", "HoverChase-v0"], "--algo"),
    (["--resume", "/nonexistent/run"], "config.yml"),
])
def test_bad_input_is_one_clear_line(argv, words, capsys, tmp_path):
    assert main([*argv, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and words in err and "\n" not in err
    assert not (tmp_path / "r" / rundir.MODEL).exists()


def test_refuses_to_overwrite_a_run(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / rundir.CONFIG).write_text("algo: ppo\n")
    assert main(tiny_argv("ppo", run)) == 2
    assert "--resume" in capsys.readouterr().err


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba not installed")
def test_training_on_the_compiled_backend(tmp_path):
    run = tmp_path / "run"
    argv = tiny_argv("ppo", run, timesteps=128)
    argv[argv.index("episode_seconds=3.0")] = "backend=numba"
    assert main(argv) == 0
    cfg = _config(run)
    assert cfg["env_kwargs"] == {"backend": "numba"}
    final = json.loads((run / rundir.EVAL).read_text())
    assert set(final["policies"]) == {"learned:run", "paper"}


@pytest.mark.parametrize("argv,words", [
    (["--params", "bogus_param=1"], "unknown hyperparameter 'bogus_param'"),
    (["--params", "n_steps=-1"], "n_steps=-1"),
    (["--params", "clip_range=lin_x"], "clip_range"),
    (["--params", "policy_kwargs={net_archh: [8]}"], "net_archh"),
    (["--params", "env_mix=5"], "env_mix must be a list of mappings"),
    (["--eval-freq", "-1"], "--eval-freq"),
    (["--checkpoint-freq", "-5"], "--checkpoint-freq"),
    (["--threads", "0"], "--threads"),
    (["--timesteps", "0"], "--timesteps"),
    (["--n-envs", "0"], "--n-envs"),
    (["--eval-episodes", "0"], "--eval-episodes"),
    (["--seed", "-1"], "--seed"),
    (["--verbose", "7"], "--verbose"),
])
def test_bad_hyperparameters_and_flags_create_nothing(argv, words, capsys, tmp_path):
    code = None
    try:
        code = main(["--algo", "ppo", "--env", "HoverChase-v0", *argv, "--out", str(tmp_path / "r")])
    except SystemExit as e:  # argparse-level errors
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and words in err and "\n" not in err, err
    assert not (tmp_path / "r").exists()  # not even command.txt


def _tree(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_resume_refuses_an_export_and_points_to_init_from(tmp_path, capsys):
    import shutil
    from pathlib import Path

    agent = tmp_path / "HoverChase-v0"
    shutil.copytree(Path(__file__).parents[1] / "train" / "pretrained" / "HoverChase-v0", agent)
    before = _tree(agent)
    # The shipped agent stopped short of its target (selected early): a resume would train on.
    assert yaml.safe_load((agent / rundir.CONFIG).read_text())["timesteps_done"] < 2_000_000
    assert main(["--resume", str(agent), "--timesteps", "2000000", "--no-progress-bar"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err and f"--init-from {agent}" in err
    assert main(["--algo", "ppo", "--env", "HoverChase-v0", "--out", str(agent)]) == 2
    assert "never written into" in capsys.readouterr().err
    assert _tree(agent) == before  # nothing written into the export
    for argv, words in ((["--init-from", str(agent)], "--timesteps"),
                        (["--init-from", str(agent), "--timesteps", "64",
                          "--params", "policy_kwargs={net_arch: [8]}"], "policy_kwargs"),
                        (["--init-from", str(agent), "--timesteps", "64", "--env-kwargs", "history_len=10"],
                         "history_len"),
                        (["--init-from", str(agent), "--algo", "sac", "--timesteps", "64"], "does not match"),
                        (["--init-from", str(agent), "--resume", str(agent)], "exclude each other")):
        assert main([*argv, "--out", str(tmp_path / "new")]) == 2
        assert words in capsys.readouterr().err
        assert not (tmp_path / "new").exists()


class _Weights(BaseCallback):
    """Records the policy's weights when training starts."""

    def _on_training_start(self) -> None:
        self.start = {k: v.clone() for k, v in self.model.policy.state_dict().items()}

    def _on_step(self) -> bool:
        return True


@pytest.fixture(scope="module")
def lin_run(tmp_path_factory):
    """A finished tiny PPO run trained with the zoo's schedule form ``clip_range: lin_0.2``."""
    run = tmp_path_factory.mktemp("lin") / "run"
    argv = tiny_argv("ppo", run, timesteps=128)
    argv[argv.index("n_steps=64")] = "clip_range=lin_0.2"
    argv += ["--eval-freq", "0", "--checkpoint-freq", "0"]
    assert main(argv) == 0
    return run


def test_init_from_fine_tunes_an_export_into_a_new_run(lin_run, tmp_path):
    import torch

    from train.agent import load_run
    from train.export import export_run

    agent = export_run(lin_run, tmp_path / "agent")
    before = _tree(agent)
    new = tmp_path / "tuned"
    rec = _Weights()
    assert main(["--init-from", str(agent), "--timesteps", "128", "--out", str(new), "--params", "n_steps=32",
                 "--env-kwargs", "delay=1.0", "--eval-freq", "0", "--checkpoint-freq", "0",
                 "--no-progress-bar"], callbacks=[rec]) == 0
    exported = load_run(agent).model.policy.state_dict()
    assert all(torch.equal(rec.start[k], exported[k]) for k in exported)  # started from the export
    cfg = _config(new)
    assert cfg["init_from"] == str(agent) and cfg["env_kwargs"] == {"episode_seconds": 3.0, "delay": 1.0}
    assert cfg["hyperparams"]["n_steps"] == 32 and cfg["hyperparams"]["clip_range"] == "lin_0.2"
    assert cfg["timesteps_done"] >= 128 and not cfg["interrupted"]
    assert _tree(agent) == before


def test_interrupt_during_set_up_removes_a_new_run(tmp_path, capsys, monkeypatch):
    import train.train as tt

    def stop(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(tt, "_make_envs", stop)
    run = tmp_path / "run"
    assert main(tiny_argv("ppo", run)) == EXIT_INTERRUPTED
    assert "interrupted during set-up: removed" in capsys.readouterr().err
    assert not run.exists()
    kept = tmp_path / "kept"  # an existing --out folder keeps what it held before
    kept.mkdir()
    (kept / "notes.txt").write_text("mine")
    assert main(tiny_argv("ppo", kept)) == EXIT_INTERRUPTED
    assert [p.name for p in kept.iterdir()] == ["notes.txt"]


def test_interrupt_during_set_up_of_a_resume_keeps_the_run(lin_run, tmp_path, capsys, monkeypatch):
    import shutil

    import train.train as tt

    run = tmp_path / "run"
    shutil.copytree(lin_run, run)
    before = _tree(run)

    def stop(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(tt, "_make_envs", stop)
    assert main(["--resume", str(run), "--timesteps", "512"]) == EXIT_INTERRUPTED
    assert "still resumable" in capsys.readouterr().err
    after = _tree(run)
    assert {k: v for k, v in after.items() if k.name != rundir.COMMAND} == \
        {k: v for k, v in before.items() if k.name != rundir.COMMAND}
    monkeypatch.undo()
    assert main(["--resume", str(run), "--timesteps", "512", "--no-progress-bar"]) == 0
    assert _config(run)["timesteps_done"] >= 512


def test_sigterm_during_set_up_leaves_no_half_run(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    run, ready = tmp_path / "run", tmp_path / "ready"
    # Set-up is held deterministically inside _make_envs (after the folder and command.txt
    # exist) until the test has signalled.
    code = (
        "import sys, time, pathlib\n"
        "import train.train as tt\n"
        "real = tt._make_envs\n"
        "def held(*a, **k):\n"
        f"    pathlib.Path({str(ready)!r}).write_text('x')\n"
        "    time.sleep(120)\n"
        "    return real(*a, **k)\n"
        "tt._make_envs = held\n"
        "sys.exit(tt.main(sys.argv[1:]))\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, *tiny_argv("ppo", run)], stderr=subprocess.PIPE,
                            text=True)
    deadline = time.time() + 60
    while not ready.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert ready.exists() and (run / rundir.COMMAND).is_file()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert "interrupted during set-up" in err and "Traceback" not in err
    assert not run.exists()


@pytest.mark.parametrize("where", ["file", "under_a_file", "proc"])
def test_an_out_that_cannot_be_a_folder_is_one_line_and_creates_nothing(where, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("mine")
    out = {"file": afile, "under_a_file": afile / "run", "proc": "/proc/no_such_pid/run"}[where]
    assert main(tiny_argv("ppo", out)) == 2
    assert f"--out {out}" in one_line_error(capsys)
    assert afile.read_text() == "mine" and sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_a_hyperparameter_file_that_is_a_folder_is_one_line(tmp_path, capsys):
    assert main([*tiny_argv("ppo", tmp_path / "r"), "--hyperparams", str(tmp_path)]) == 2
    assert "is a folder" in one_line_error(capsys)
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("params,words", [
    (["n_timesteps=1e400"], "n_timesteps=inf"),
    (["n_timesteps=.nan"], "n_timesteps=nan"),
    (["n_timesteps=1.5"], "n_timesteps=1.5"),
    (["n_envs=nope"], "n_envs='nope'"),  # refused even though --n-envs replaces it
])
def test_integer_hyperparameters_are_checked_by_name_before_a_folder_exists(params, words, tmp_path,
                                                                           capsys):
    argv = ["--algo", "ppo", "--env", "HoverChase-v0", "--n-envs", "2", "--out", str(tmp_path / "r"),
            "--params", *TINY["ppo"], *params]
    assert main(argv) == 2
    err = one_line_error(capsys)
    assert words in err and "integer >= 1" in err
    assert not (tmp_path / "r").exists()


def test_a_zoo_style_float_budget_is_taken_as_an_integer():
    from train.hp_check import check_counts

    hp = {"n_timesteps": "1e6", "n_envs": 4}
    check_counts(hp)
    assert hp == {"n_timesteps": 1_000_000, "n_envs": 4} and isinstance(hp["n_timesteps"], int)
    hp = {"n_timesteps": 2.0e5}
    check_counts(hp)
    assert hp["n_timesteps"] == 200_000 and isinstance(hp["n_timesteps"], int)


@pytest.mark.parametrize("entry", ["n_steps", "policy_kwargs={net_arch: [64"])
def test_a_bad_params_entry_is_named_as_a_params_entry(entry, tmp_path, capsys):
    run = tmp_path / "r"
    assert main(["--algo", "ppo", "--env", "HoverChase-v0", "--out", str(run), "--params", entry]) == 2
    err = one_line_error(capsys)
    assert f"invalid --params entry {entry!r}" in err and "env kwarg" not in err, err
    assert not run.exists()
