"""rl-baselines3-zoo: our hyperparameter files in the zoo, and zoo runs in our tools.

The in-process tests drive the zoo's own ``ExperimentManager`` (its YAML lookup, preprocessing
and model construction); the round trip runs ``python -m rl_zoo3.train`` / ``rl_zoo3.enjoy`` as a
user would, then evaluates the zoo's run folder with ``baselines.evaluate`` and ``train.enjoy``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch.nn as nn
import yaml

from baselines.evaluate import main as evaluate_main
from train.common import ALGOS, ZOO_NAMES
from train.enjoy import main as enjoy_main
from train.hyperparams import HYPERPARAMS_DIR, build_algo_kwargs, load_hyperparams
from train.zoo_cli import main as zoo_main

from .conftest import one_line_error

exp_manager = pytest.importorskip("rl_zoo3.exp_manager", reason="rl_zoo3 is in the zoo extra")

ROOT = Path(__file__).resolve().parents[1]
ENVS = ("uav_chase_env/HoverChase-v0", "uav_chase_env/FixedWingChase-v0")


def _zoo_model(algo: str, env_id: str, tmp_path, conf: Path | None = None):
    """The model the zoo builds from our file (one sub-env), and the hyperparameters it saved."""
    zoo_algo = ZOO_NAMES.get(algo, algo)
    exp = exp_manager.ExperimentManager(
        argparse.Namespace(), zoo_algo, env_id, str(tmp_path), n_timesteps=64, eval_freq=-1,
        hyperparams={"n_envs": 1}, config=str(conf or HYPERPARAMS_DIR / f"{algo}.yml"), verbose=0,
        device="cpu")
    model, saved = exp.setup_experiment()
    model.env.close()
    return model, saved


@pytest.mark.parametrize("env_id", ENVS, ids=["hover", "fixed_wing"])
@pytest.mark.parametrize("algo", ALGOS)
def test_every_shipped_file_loads_unchanged_in_the_zoo(tmp_path, algo, env_id, capsys):
    model, saved = _zoo_model(algo, env_id, tmp_path)
    ours = build_algo_kwargs(load_hyperparams(algo, env_id))
    # The same network in both trainers (the zoo evaluated our policy_kwargs string itself).
    pk = dict(model.policy_kwargs)
    for key, value in ours.get("policy_kwargs", {}).items():
        assert pk[key] == value, key
    assert model.gamma == ours["gamma"]
    if "activation_fn" in ours.get("policy_kwargs", {}):
        assert pk["activation_fn"] is nn.Tanh


def test_project_keys_live_in_a_section_the_zoo_ignores(tmp_path, capsys):
    table = yaml.safe_load((HYPERPARAMS_DIR / "ppo.yml").read_text())
    table["extensions"] = {ENVS[0]: {"env_mix": [{}, {"delay": 1.0}]}}
    conf = tmp_path / "ppo.yml"
    conf.write_text(yaml.safe_dump(table))
    _, saved = _zoo_model("ppo", ENVS[0], tmp_path / "logs", conf)
    assert "env_mix" not in saved
    assert load_hyperparams("ppo", ENVS[0], conf)["env_mix"] == [{}, {"delay": 1.0}]
    # In the env's own section the zoo would hand it to PPO(): the reason for the section.
    table[ENVS[0]]["env_mix"] = [{}]
    conf.write_text(yaml.safe_dump(table))
    with pytest.raises(TypeError, match="env_mix"):
        _zoo_model("ppo", ENVS[0], tmp_path / "logs2", conf)


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)


def test_zoo_train_enjoy_round_trip_and_our_tools_read_the_run(tmp_path, capsys, monkeypatch):
    conf = str(ROOT / "train" / "hyperparams" / "ppo.yml")
    common = ["--algo", "ppo", "--env", ENVS[0], "--gym-packages", "uav_chase_env", "-f", "logs",
              "--env-kwargs", "episode_seconds:3.0"]
    tiny = ["n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1", "policy_kwargs:'dict(net_arch=[16])'"]
    r = _run(["rl_zoo3.train", *common, "-n", "2048", "--conf-file", conf, "--eval-freq", "512",
              "--eval-episodes", "2", "--hyperparams", *tiny], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    run = tmp_path / "logs" / "ppo" / "uav_chase_env-HoverChase-v0_1"
    params = run / "uav_chase_env-HoverChase-v0"
    for f in (run / "uav_chase_env-HoverChase-v0.zip", run / "best_model.zip", params / "vecnormalize.pkl",
              params / "config.yml", params / "args.yml"):
        assert f.is_file(), f

    r = _run(["rl_zoo3.enjoy", *common, "-n", "60", "--no-render"], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Mean reward" in r.stdout

    # Our tools, in-process (their CLIs are tested elsewhere; subprocesses cost seconds each).
    capsys.readouterr()
    assert evaluate_main(["--env", "HoverChase-v0", "--policy", str(run), str(run / "best_model.zip"),
                          "paper", "--episodes", "2", "--env-kwargs", "episode_seconds=3.0",
                          "--no-progress"]) == 0
    out, err = capsys.readouterr()
    assert "learned:uav_chase_env-HoverChase-v0_1" in out and "learned:best_model.zip" in out
    assert "warning" not in err  # the zoo folder's statistics were found

    assert enjoy_main([str(run), "--episodes", "1"]) == 0  # the env kwargs come from args.yml
    assert "30 steps" in capsys.readouterr().out

    bare = tmp_path / "model.zip"
    bare.write_bytes((run / "uav_chase_env-HoverChase-v0.zip").read_bytes())
    assert enjoy_main([str(bare), "--env-kwargs", "episode_seconds=3.0"]) == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1].startswith("error: ") and "--env" in err
    assert enjoy_main([str(bare), "--env", "HoverChase-v0", "--env-kwargs", "episode_seconds=3.0"]) == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "no VecNormalize statistics" in err

    # record_video has no --gym-packages: train.zoo_cli registers the ids, then runs it.
    monkeypatch.chdir(tmp_path)
    assert zoo_main(["record_video", "--algo", "ppo", "--env", ENVS[0], "-f", "logs", "-n", "8",
                     "-o", "videos"]) == 0
    assert list((tmp_path / "videos").glob("*.mp4"))


def test_zoo_cli_refuses_an_unknown_command(capsys):
    assert zoo_main(["fly"]) == 2
    assert capsys.readouterr().err.startswith("error: expected a zoo command")


def _fake_zoo_run(root: Path, config: dict, args: dict | None = None) -> Path:
    """A zoo run folder with the zoo's own YAML dumps (OrderedDict tags) and a placeholder model."""
    from collections import OrderedDict

    run = root / "ppo" / "uav_chase_env-HoverChase-v0_1"
    params = run / "uav_chase_env-HoverChase-v0"
    params.mkdir(parents=True)
    args = args or {"algo": "ppo", "env": ENVS[0], "env_kwargs": {"delay": 1.0}}
    (params / "args.yml").write_text(yaml.dump(OrderedDict(args)))
    (params / "config.yml").write_text(yaml.dump(OrderedDict(config)))
    (run / "uav_chase_env-HoverChase-v0.zip").write_bytes(b"not a zip")
    return run


def test_zoo_run_folders_are_read_safely_and_refused_clearly(tmp_path):
    from train.agent import load_agent
    from train.zoo_run import detect_algo, find_zoo_run

    run = _fake_zoo_run(tmp_path / "a", {"policy": "MlpPolicy"})
    found = find_zoo_run(run)
    assert found.config["algo"] == "ppo" and found.config["env_kwargs"] == {"delay": 1.0}
    assert found.vecnormalize is None and found.model.name == "uav_chase_env-HoverChase-v0.zip"
    with pytest.raises(ValueError, match="corrupt: not a zip archive"):
        load_agent(run)
    with pytest.raises(ValueError, match="not an SB3 model zip"):
        detect_algo(run / "uav_chase_env-HoverChase-v0.zip")

    stacked = _fake_zoo_run(tmp_path / "b", {"frame_stack": 4})
    with pytest.raises(ValueError, match="frame_stack=4"):
        find_zoo_run(stacked)
    lstm = _fake_zoo_run(tmp_path / "c", {}, {"algo": "ppo_lstm", "env": ENVS[0]})
    assert find_zoo_run(lstm).config["algo"] == "recurrent_ppo"
    odd = _fake_zoo_run(tmp_path / "d", {}, {"algo": "dqn", "env": ENVS[0]})
    with pytest.raises(ValueError, match="unsupported algorithm 'dqn'"):
        find_zoo_run(odd)
    # Only the OrderedDict tag is understood: anything else executable is refused.
    evil = _fake_zoo_run(tmp_path / "e", {})
    evil_args = evil / "uav_chase_env-HoverChase-v0" / "args.yml"
    evil_args.write_text("!!python/object/apply:os.system ['true']\n")
    with pytest.raises(ValueError, match="corrupt"):
        find_zoo_run(evil)


def test_zoo_cli_help_is_not_an_error(capsys):
    assert zoo_main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "python -m train.zoo_cli COMMAND" in out


def test_zoo_cli_turns_the_zoos_argument_checks_into_one_line(tmp_path, capsys):
    logs = tmp_path / "logs"
    assert zoo_main(["enjoy", "--algo", "ppo", "--env", "uav_chase_env/HoverChase-v0", "-f", str(logs)]) == 2
    err = one_line_error(capsys)  # the zoo's `assert os.path.isdir(log_path), "..."`
    assert err.startswith("error: rl_zoo3.enjoy:") and f"{logs / 'ppo'} folder was not found" in err
