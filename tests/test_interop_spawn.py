"""Spawned workers: the ``uav_chase_env:<id>`` form and ``train.train --vec-env subproc`` under spawn.

A spawned (or forkserver, Ray) worker starts a fresh interpreter that never imported the
package, so the bare ids are not registered there; ``"uav_chase_env:uav_chase_env/HoverChase-v0"``
makes Gymnasium import it first. This module imports nothing of the project at top level, so the
worker below really starts without it.
"""

from __future__ import annotations

import multiprocessing as mp
import sys

import pytest

PREFIXED = "uav_chase_env:uav_chase_env/HoverChase-v0"


def _worker(env_id: str, queue) -> None:
    """Runs in the spawned child: make the env by ``env_id`` and report what happened."""
    import gymnasium as gym
    import numpy as np

    before = "uav_chase_env" in sys.modules
    try:
        env = gym.make(env_id)
        obs, _ = env.reset(seed=0)
        obs, *_ = env.step(np.zeros(3, dtype=np.float32))
        env.close()
        queue.put((before, obs.shape, None))
    except Exception as e:  # report the failure to the parent, whatever it is
        queue.put((before, None, f"{type(e).__name__}: {e}"))


def _in_spawned_child(env_id: str):
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_worker, args=(env_id, queue))
    proc.start()
    try:
        return queue.get(timeout=120)
    finally:
        proc.join(timeout=30)


def test_the_module_prefixed_id_registers_the_envs_in_a_spawned_process():
    before, shape, error = _in_spawned_child(PREFIXED)
    assert before is False  # the child had not imported the package
    assert error is None and shape is not None and shape[0] > 0
    # The bare id is what fails there (the reason for the prefixed form).
    _, _, error = _in_spawned_child("uav_chase_env/HoverChase-v0")
    assert error is not None and "uav_chase_env" in error


def test_importable_id():
    from train.common import importable_id

    assert importable_id("HoverChase-v0") == PREFIXED
    with pytest.raises(ValueError, match="unknown env"):
        importable_id("CartPole-v1")


def test_train_with_subproc_workers_under_spawn(tmp_path):
    import yaml
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from train import rundir
    from train.train import main
    from train.vec_adapter import make_vec_env

    venv = make_vec_env("HoverChase-v0", 2, seed=0, kind="subproc")
    try:
        assert isinstance(venv, SubprocVecEnv)
        assert venv.reset().shape[0] == 2
    finally:
        venv.close()
    run = tmp_path / "run"
    assert main(["--algo", "ppo", "--env", "HoverChase-v0", "--timesteps", "128", "--n-envs", "2",
                 "--vec-env", "subproc", "--out", str(run), "--params", "n_steps=64", "batch_size=64",
                 "n_epochs=1", "policy_kwargs={net_arch: [16]}", "--env-kwargs", "episode_seconds=3.0",
                 "--eval-freq", "0", "--eval-episodes", "2", "--checkpoint-freq", "0",
                 "--no-progress-bar"]) == 0
    assert yaml.safe_load((run / rundir.CONFIG).read_text())["timesteps_done"] >= 128
