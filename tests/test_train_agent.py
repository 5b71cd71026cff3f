"""``train.agent.load_run``: identical predictions after save/load, clear errors on bad folders."""

from __future__ import annotations

import shutil

import gymnasium as gym
import numpy as np
import pytest

from train import rundir
from train.agent import LearnedPolicy, load_run
from train.train import main

HOVER = "uav_chase_env/HoverChase-v0"


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("agent") / "run"
    argv = ["--algo", "ppo", "--env", "HoverChase-v0", "--timesteps", "128", "--n-envs", "2",
            "--out", str(run), "--params", "n_steps=64", "batch_size=64", "n_epochs=1", "env_mix=null",
            "policy_kwargs={net_arch: [16]}", "--env-kwargs", "episode_seconds=3.0",
            "--eval-freq", "0", "--eval-episodes", "2", "--checkpoint-freq", "0", "--no-progress-bar"]
    assert main(argv) == 0
    return run


@pytest.fixture
def obs_batch():
    env = gym.make_vec(HOVER, num_envs=4, vectorization_mode="vector_entry_point")
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        obs, *_ = env.step(np.full((4, 3), 0.3, np.float32))
    return obs


def _copy(run, dst):
    shutil.copytree(run, dst)
    return dst


def test_predict_single_and_batched(tiny_run, obs_batch):
    pol = load_run(tiny_run)
    assert isinstance(pol, LearnedPolicy) and pol.name.startswith("ppo:")
    act, state = pol.predict(obs_batch)
    assert act.shape == (4, 3) and act.dtype == np.float32 and state is None
    assert np.all(np.abs(act) <= 1)
    single, _ = pol.predict(obs_batch[1])
    assert single.shape == (3,)
    np.testing.assert_allclose(single, act[1], atol=1e-6)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_observation_is_named(tiny_run, obs_batch, bad):
    obs = obs_batch.copy()
    obs[2, 5] = bad
    with pytest.raises(ValueError, match="observation contains NaN or inf"):
        load_run(tiny_run).predict(obs)


def test_save_load_gives_identical_predict(tiny_run, obs_batch, tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    pol = load_run(tiny_run)
    act, _ = pol.predict(obs_batch)
    # Saved again and reloaded through load_run ...
    copy = _copy(tiny_run, tmp_path / "copy")
    pol.model.save(copy / rundir.MODEL)
    np.testing.assert_array_equal(load_run(copy).predict(obs_batch)[0], act)
    # ... and the standard SB3 way (VecNormalize.load + model.predict on normalised obs).
    venv = VecNormalize.load(str(tiny_run / rundir.VECNORM), DummyVecEnv([lambda: gym.make(HOVER)]))
    venv.training = False
    model = PPO.load(tiny_run / rundir.MODEL, device="cpu")
    ref, _ = model.predict(venv.normalize_obs(obs_batch), deterministic=True)
    np.testing.assert_allclose(act, np.clip(ref, -1, 1), atol=1e-6)


def test_normalisation_is_frozen(tiny_run, obs_batch):
    pol = load_run(tiny_run)
    before = pol.predict(obs_batch)[0]
    for _ in range(3):
        pol.predict(obs_batch * 3.0)
    np.testing.assert_array_equal(pol.predict(obs_batch)[0], before)


def test_env_checks(tiny_run):
    with pytest.raises(ValueError, match="56-dim"):
        load_run(tiny_run, gym.make(HOVER, history_len=6))
    pol = load_run(tiny_run, gym.make(HOVER))
    with pytest.raises(ValueError, match="observation shape"):
        pol.predict(np.zeros(10))


@pytest.mark.parametrize("name,content,words", [
    (rundir.MODEL, b"not a zip at all", "model.zip is corrupt"),
    (rundir.MODEL, "truncate", "model.zip is corrupt"),
    (rundir.VECNORM, b"\x80\x04garbage", "vecnormalize.pkl is corrupt"),
    (rundir.VECNORM, b"", "vecnormalize.pkl is corrupt"),
    (rundir.CONFIG, b"algo: [unclosed", "config.yml is corrupt"),
    (rundir.CONFIG, b"algo: dqn\nenv: x\n", "config.yml is corrupt"),
    (rundir.CONFIG, b"- a list\n", "config.yml is corrupt"),
])
def test_corrupt_files_give_a_clear_error(tiny_run, tmp_path, name, content, words):
    run = _copy(tiny_run, tmp_path / "bad")
    path = run / name
    if content == "truncate":
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
    else:
        path.write_bytes(content)
    with pytest.raises(ValueError, match=words):
        load_run(run)


@pytest.mark.parametrize("name", [rundir.MODEL, rundir.VECNORM, rundir.CONFIG])
def test_missing_files_are_named(tiny_run, tmp_path, name):
    run = _copy(tiny_run, tmp_path / "missing")
    (run / name).unlink()
    with pytest.raises(ValueError, match=name.replace(".", r"\.")):
        load_run(run)


def test_missing_folder(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_run(tmp_path / "nope")
