"""Imitation of the clairvoyant planner (train.imitate): records, fit, run folder, fine-tuning."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from baselines.evaluate import make_eval_env, run_episodes
from baselines.oracle import OraclePlanner
from train import rundir
from train.agent import load_run
from train.imitate import _Flyer, main
from train.train import main as train_main

ENV = "FixedWingChase-v0"
SHORT = ["--env-kwargs", "episode_seconds=4.0"]


def _argv(out, *params):
    return ["--env", ENV, "--out", str(out), "--iterations", "2", "--episodes", "2", "--epochs", "2",
            "--params", "env_mix=[{}, {delay: 1.0}]", "policy_kwargs={net_arch: [16]}", "n_envs=4",
            "batch_size=512", *params, *SHORT]


def test_the_flyer_records_the_oracle_and_flies_whom_it_is_told():
    env = make_eval_env(ENV, 2, {"backend": "numpy", "episode_seconds": 2.0})
    rng = np.random.default_rng(0)
    ref, _ = run_episodes(OraclePlanner(env), env, [5, 6])
    teach = _Flyer(OraclePlanner(env), None, 1.0, rng)
    eps, _ = run_episodes(teach, env, [5, 6])  # flying the oracle: its own episodes
    assert [e.in_fov.tolist() for e in eps] == [e.in_fov.tolist() for e in ref]
    assert len(teach.obs) == len(teach.labels) == 20 and teach.labels[0].shape == (2, 3)
    still = _Flyer(OraclePlanner(env), lambda obs: np.zeros((obs.shape[0], 3)), 0.0, rng)
    run_episodes(still, env, [5, 6])  # flying the "network" (hold the centre of the band)
    assert all(np.all(np.abs(lab) <= 1) for lab in still.labels)  # the oracle's labels, clipped
    env.close()


def test_imitation_writes_a_run_that_loads_evaluates_and_fine_tunes(tmp_path, capsys):
    run = tmp_path / "imit"
    assert main(_argv(run)) == 0
    out = capsys.readouterr().out
    assert "iteration 0" in out and "iteration 1" in out
    cfg = yaml.safe_load((run / rundir.CONFIG).read_text())
    rec = cfg["imitation"]
    assert rec["iterations"] == 2 and [h["oracle_share"] for h in rec["history"]] == [1.0, 0.5]
    assert rec["samples"] == rec["history"][-1]["samples"] > rec["history"][0]["samples"]
    pol = load_run(run)
    obs = make_eval_env(ENV, 3, {"episode_seconds": 4.0}).reset(seed=1)[0]
    act, _ = pol.predict(obs)
    assert act.shape == (3, 3) and np.all(np.abs(act) <= 1)
    ft = tmp_path / "ft"
    assert train_main(["--init-from", str(run), "--timesteps", "128", "--out", str(ft), "--params",
                       "n_steps=32", "batch_size=64", "n_epochs=1", "--eval-freq", "128",
                       "--eval-episodes", "2", "--no-progress-bar"]) == 0
    assert yaml.safe_load((ft / rundir.CONFIG).read_text())["init_from"] == str(run)


@pytest.mark.parametrize("extra, word", [(["--beta", "2"], "beta"),
                                         (["--params", "residual={base: nope, scale: 0.3}"], "residual")])
def test_bad_input_exits_2_before_a_folder_exists(tmp_path, capsys, extra, word):
    run = tmp_path / "imit"
    argv = ["--env", ENV, "--out", str(run), *extra]
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own errors
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and word in err[0]
    assert not run.exists()


def test_a_residual_imitation_fits_the_correction_and_loads_as_a_residual(tmp_path):
    from train.residual import ResidualPolicy

    run = tmp_path / "imit"
    assert main(_argv(run, "residual={base: orbit, scale: 0.5, observe_base: true}")) == 0
    pol = load_run(run)
    assert isinstance(pol, ResidualPolicy) and pol.observe_base and np.all(pol.scale == 0.5)
    env = make_eval_env(ENV, 2, {"episode_seconds": 4.0})
    act, _ = pol.predict(env.reset(seed=3)[0], episode_start=np.ones(2, dtype=bool))
    assert act.shape == (2, 3)
    assert pol.learned.obs_dim == env.single_observation_space.shape[0] + 5


def test_a_residual_flyer_with_a_zero_network_flies_its_controller_and_labels_the_correction():
    from baselines.registry import make_policy

    env = make_eval_env(ENV, 2, {"backend": "numpy", "episode_seconds": 2.0})
    ref, _ = run_episodes(make_policy("orbit", env), env, [5, 6])
    fly = _Flyer(OraclePlanner(env), lambda x: np.zeros((x.shape[0], 3)), 0.0, np.random.default_rng(0),
                 base=make_policy("orbit", env), scale=0.5)
    eps, _ = run_episodes(fly, env, [5, 6])
    assert [e.in_fov.tolist() for e in eps] == [e.in_fov.tolist() for e in ref]
    assert all(np.all(np.abs(lab) <= 1) for lab in fly.labels) and len(fly.labels) == 20
    env.close()


def test_a_flyer_labels_zero_where_its_per_entry_scale_is_zero():
    from baselines.registry import make_policy

    env = make_eval_env(ENV, 2, {"backend": "numpy", "episode_seconds": 2.0})
    fly = _Flyer(OraclePlanner(env), lambda x: np.zeros((x.shape[0], 3)), 0.0, np.random.default_rng(0),
                 base=make_policy("orbit", env), scale=[0.5, 0.5, 0.0])
    run_episodes(fly, env, [5, 6])
    labels = np.concatenate(fly.labels)
    assert np.all(labels[:, 2] == 0) and np.all(np.isfinite(labels)) and np.any(labels[:, :2] != 0)
    env.close()


def test_the_gimbal_camera_is_refused_before_a_folder_exists(tmp_path, capsys):
    run = tmp_path / "imit"
    assert main(["--env", ENV, "--out", str(run), "--env-kwargs", "camera=gimbal"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "camera='gimbal' is not supported by the oracle" in err[0]
    assert not run.exists()  # not even command.txt


@pytest.mark.parametrize("entry", ["n_steps", "policy_kwargs={net_arch: [64"])
def test_a_bad_params_entry_is_named_as_a_params_entry(entry, tmp_path, capsys):
    run = tmp_path / "imit"
    assert main(["--env", ENV, "--out", str(run), "--params", entry]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"invalid --params entry {entry!r}" in err[0], err
    assert not run.exists()


@pytest.mark.parametrize("params, words", [(["n_steps=-1"], "n_steps=-1"),
                                           (["gamma=5"], "gamma=5"),
                                           (["n_envs=0"], "n_envs=0"),
                                           (["bogus_param=1"], "unknown hyperparameter 'bogus_param'")])
def test_hyperparameters_are_checked_as_train_train_checks_them(tmp_path, capsys, params, words):
    run = tmp_path / "imit"
    argv = ["--env", ENV, "--out", str(run), "--iterations", "1", "--episodes", "1", "--epochs", "1",
            "--params", *params, "--env-kwargs", "episode_seconds=1.0"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and words in err[0], err
    assert not run.exists()
