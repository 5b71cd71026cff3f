"""Residual policies: a learned correction on a classical controller, trained, loaded, exported."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from baselines.evaluate import evaluate_policies
from baselines.registry import make_policy
from train import rundir
from train.agent import load_run
from train.export import main as export_main
from train.residual import ESTIMATE_CLIP, ResidualPolicy, ResidualVecEnv, compose, parse_residual
from train.train import main
from train.vec_adapter import make_vec_env

ENV = "FixedWingChase-v0"
KW = {"episode_seconds": 3.0}


def _argv(out, residual: str, mix: str = "null") -> list[str]:
    return ["--algo", "ppo", "--env", ENV, "--timesteps", "128", "--n-envs", "2", "--out", str(out),
            "--params", "n_steps=64", "batch_size=64", "n_epochs=1", f"env_mix={mix}",
            "policy_kwargs={net_arch: [16]}", f"residual={residual}",
            "--env-kwargs", "episode_seconds=3.0", "--eval-freq", "128", "--eval-episodes", "2",
            "--checkpoint-freq", "128", "--no-progress-bar"]


def test_parse_residual_checks_every_entry():
    assert parse_residual(None) is None
    assert parse_residual({"base": "orbit", "scale": 1}) == {"base": "orbit", "scale": 1.0,
                                                             "observe_base": False}
    assert parse_residual({"base": "orbit", "scale": 1, "observe_base": True})["observe_base"] is True
    assert parse_residual({"base": "kalman:accel_noise=2", "scale": 0.5})["base"] == "kalman:accel_noise=2"
    assert parse_residual({"base": "kalman", "scale": [0.4, 0.4, 0]})["scale"] == [0.4, 0.4, 0.0]
    for bad, word in (({"base": "nope", "scale": 0.3}, "base"), ({"base": "runs/x", "scale": 0.3}, "base"),
                      ({"base": "orbit", "scale": [0, 0, 0]}, "scale"),
                      ({"base": "orbit", "scale": []}, "scale"),
                      ({"base": "orbit", "scale": [0.3, -0.1, 0]}, "scale"),
                      ({"base": "orbit", "scale": [0.3, 3, 0]}, "scale"),
                      ({"base": "orbit", "scale": [0.3, float("nan"), 0]}, "scale"),
                      ({"base": "orbit", "scale": [0.3, True, 0]}, "scale"),
                      ({"base": "orbit", "scale": 0}, "scale"), ({"base": "orbit", "scale": 3}, "scale"),
                      ({"base": "orbit", "scale": True}, "scale"), ({"base": "orbit"}, "scale"),
                      ({"base": "orbit", "scale": 0.3, "x": 1}, "unknown"), ("orbit", "mapping"),
                      ({"base": "orbit", "scale": 0.3, "observe_base": 1}, "observe_base")):
        with pytest.raises(ValueError, match=word):
            parse_residual(bad)


def test_zero_residual_flies_the_controller_and_a_full_one_moves_it():
    venv = ResidualVecEnv(make_vec_env(ENV, 2, seed=0, env_kwargs=KW), "standoff", 0.5)
    ref = make_policy("standoff", make_vec_env(ENV, 2, seed=0, env_kwargs=KW).venv)
    obs = venv.reset()
    sent = []
    inner_step = venv.venv.step_async
    venv.venv.step_async = lambda a: (sent.append(a), inner_step(a))[1]
    for k in range(5):
        expected, _ = ref.predict(obs, episode_start=np.full(2, k == 0))
        venv.step_async(np.zeros((2, 3), dtype=np.float32))
        obs, _, _, _ = venv.step_wait()
        np.testing.assert_allclose(sent[-1], expected, atol=1e-6)
    assert np.allclose(compose(np.zeros((1, 3)), np.ones((1, 3)), 0.5), 0.5)
    assert np.allclose(compose(np.full((1, 3), 0.8), np.ones((1, 3)), 0.5), 1.0)  # clipped


def test_a_per_entry_scale_leaves_the_zero_entries_to_the_controller():
    venv = ResidualVecEnv(make_vec_env(ENV, 2, seed=0, env_kwargs=KW), "standoff", [0.5, 0.25, 0.0])
    ref = make_policy("standoff", make_vec_env(ENV, 2, seed=0, env_kwargs=KW).venv)
    obs = venv.reset()
    sent = []
    inner_step = venv.venv.step_async
    venv.venv.step_async = lambda a: (sent.append(a), inner_step(a))[1]
    res = np.array([[1.0, -1.0, 1.0], [-0.5, 0.5, -1.0]], dtype=np.float32)
    for k in range(5):
        expected, _ = ref.predict(obs, episode_start=np.full(2, k == 0))
        venv.step_async(res)
        obs, _, _, _ = venv.step_wait()
        want = np.clip(expected + np.array([0.5, 0.25, 0.0]) * res, -1, 1)
        np.testing.assert_allclose(sent[-1], want, atol=1e-6)
        np.testing.assert_allclose(sent[-1][:, 2], expected[:, 2], atol=1e-6)  # altitude: the controller's
    with pytest.raises(ValueError, match="2 entries and the env's action has 3"):
        ResidualVecEnv(make_vec_env(ENV, 2, seed=0, env_kwargs=KW), "standoff", [0.5, 0.5])


def test_residual_run_trains_loads_evaluates_and_exports(tmp_path):
    run = tmp_path / "run"
    assert main(_argv(run, "{base: standoff, scale: 0.3}", mix="[{}, {delay: 1.0}]")) == 0
    cfg = yaml.safe_load((run / rundir.CONFIG).read_text())
    assert cfg["hyperparams"]["residual"] == {"base": "standoff", "scale": 0.3}
    pol = load_run(run)
    assert isinstance(pol, ResidualPolicy) and np.array_equal(pol.scale, [0.3, 0.3, 0.3])
    obs = make_vec_env(ENV, 3, seed=5, env_kwargs=KW).reset()
    res, _ = pol.learned.predict(obs)
    base, _ = make_policy("standoff", make_vec_env(ENV, 3, seed=5, env_kwargs=KW).venv).predict(obs)
    act, _ = pol.predict(obs, episode_start=np.ones(3, dtype=bool))
    np.testing.assert_allclose(act, np.clip(base + 0.3 * res, -1, 1), atol=1e-6)
    final = json.loads((run / rundir.EVAL).read_text())
    assert len(final["settings"]) == 2
    dest = tmp_path / "agent"
    assert export_main([str(run), str(dest)]) == 0
    out = evaluate_policies(ENV, [str(dest)], episodes=2, seed=1000, env_kwargs=KW, progress=False)
    assert np.isfinite(next(iter(out["policies"].values()))["in_view_fraction"])


def test_a_per_entry_residual_run_trains_loads_and_keeps_its_altitude_entry(tmp_path):
    run = tmp_path / "run"
    assert main(_argv(run, "{base: standoff, scale: [0.3, 0.3, 0.0]}")) == 0
    cfg = yaml.safe_load((run / rundir.CONFIG).read_text())
    assert cfg["hyperparams"]["residual"] == {"base": "standoff", "scale": [0.3, 0.3, 0.0]}
    pol = load_run(run)
    obs = make_vec_env(ENV, 3, seed=5, env_kwargs=KW).reset()
    res, _ = pol.learned.predict(obs)
    base, _ = make_policy("standoff", make_vec_env(ENV, 3, seed=5, env_kwargs=KW).venv).predict(obs)
    act, _ = pol.predict(obs, episode_start=np.ones(3, dtype=bool))
    np.testing.assert_allclose(act, np.clip(base + np.array([0.3, 0.3, 0.0]) * res, -1, 1), atol=1e-6)
    np.testing.assert_allclose(act[:, 2], base[:, 2], atol=1e-6)
    assert "scale=[0.3, 0.3, 0.0]" in repr(pol)


def test_bad_residual_exits_2_before_a_folder_exists(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(_argv(run, "{base: nope, scale: 0.3}")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: invalid residual base")
    assert not run.exists()


def test_a_per_entry_scale_of_the_wrong_length_exits_2_before_a_folder_exists(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(_argv(run, "{base: standoff, scale: [0.3, 0.3]}")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "2 entries and the env's action has 3" in err[0]
    assert not run.exists()


def test_observing_the_controller_appends_its_action_and_estimate():
    venv = ResidualVecEnv(make_vec_env(ENV, 2, seed=0, env_kwargs=KW), "standoff", 0.5, observe_base=True)
    plain = make_vec_env(ENV, 2, seed=0, env_kwargs=KW)
    ref = make_policy("standoff", plain.venv)
    d = plain.observation_space.shape[0]
    assert venv.observation_space.shape == (d + 3 + 2,)
    obs, raw = venv.reset(), plain.reset()
    ends, starts = 0, np.ones(2, dtype=bool)
    for _ in range(40):  # 3 s episodes: the fixed wing's end within 30 steps
        assert venv.observation_space.contains(obs[0])
        expected, _ = ref.predict(raw, episode_start=starts)
        np.testing.assert_allclose(obs[:, :d], raw)
        np.testing.assert_allclose(obs[:, d:d + 3], expected, atol=1e-6)
        est = np.clip(ref.last_prediction / ref.cp.max_offset, -ESTIMATE_CLIP, ESTIMATE_CLIP)
        np.testing.assert_allclose(obs[:, d + 3:], est, atol=1e-6)
        venv.step_async(np.zeros((2, 3), dtype=np.float32))
        plain.step_async(expected)
        before = obs
        obs, _, done, infos = venv.step_wait()
        raw, _, pdone, pinfos = plain.step_wait()
        assert np.array_equal(done, pdone)
        starts = done.astype(bool)
        for i in np.flatnonzero(done):  # the bootstrap sees the network's layout
            final = infos[i]["terminal_observation"]
            np.testing.assert_allclose(final[:d], pinfos[i]["terminal_observation"])
            np.testing.assert_allclose(final[d:], before[i, d:])
            ends += 1
    assert ends > 0


def test_a_run_observing_its_controller_trains_loads_and_evaluates(tmp_path):
    run = tmp_path / "run"
    assert main(_argv(run, "{base: standoff, scale: 0.3, observe_base: true}")) == 0
    pol = load_run(run)
    assert isinstance(pol, ResidualPolicy) and pol.observe_base
    env = make_vec_env(ENV, 3, seed=5, env_kwargs=KW)
    d = env.observation_space.shape[0]
    assert pol.obs_dim == d and pol.learned.obs_dim == d + 5
    obs = env.reset()
    ref = make_policy("standoff", make_vec_env(ENV, 3, seed=5, env_kwargs=KW).venv)
    base, _ = ref.predict(obs, episode_start=np.ones(3, dtype=bool))
    est = np.clip(ref.last_prediction / ref.cp.max_offset, -ESTIMATE_CLIP, ESTIMATE_CLIP)
    res, _ = pol.learned.predict(np.concatenate([obs, base, est], axis=1))
    act, _ = pol.predict(obs, episode_start=np.ones(3, dtype=bool))
    np.testing.assert_allclose(act, np.clip(base + 0.3 * res, -1, 1), atol=1e-6)
    single, _ = pol.predict(obs[0], episode_start=True)  # a single observation works too
    assert single.shape == (3,)
    out = evaluate_policies(ENV, [str(run)], episodes=2, seed=1000, env_kwargs=KW, progress=False)
    assert np.isfinite(next(iter(out["policies"].values()))["in_view_fraction"])
    with pytest.raises(ValueError, match="expects"):  # an env of another observation size
        load_run(run, make_vec_env(ENV, 1, seed=0, env_kwargs={**KW, "history_len": 10}))
