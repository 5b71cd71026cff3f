"""The sb3 / sb3-contrib algorithms beyond PPO/SAC/TD3: train, resume, enjoy, export, evaluate.

``recurrent_ppo`` (sb3-contrib's RecurrentPPO) runs through the native vector adapter like the
others; its LSTM state must follow each sub-env's episodes in every consumer of a trained agent.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml

from baselines.evaluate import evaluate_policies
from train import enjoy, export, rundir
from train.agent import load_agent
from train.common import ALGOS, OFF_POLICY, RECURRENT
from train.evaluation import evaluate_on_seeds
from train.hyperparams import build_algo_kwargs, load_hyperparams
from train.train import main as train_main

# Tiny nets and short warm-ups: each algorithm's whole cycle stays within a few seconds.
TINY = {
    "a2c": ["n_steps=16", "policy_kwargs={net_arch: [16]}"],
    "tqc": ["learning_starts=64", "batch_size=32", "buffer_size=2000", "gradient_steps=1",
            "policy_kwargs={net_arch: [16], n_critics: 2, n_quantiles: 5}",
            "top_quantiles_to_drop_per_net=1"],
    "crossq": ["learning_starts=64", "batch_size=32", "buffer_size=2000",
               "policy_kwargs={net_arch: [16]}"],
    "recurrent_ppo": ["n_steps=32", "batch_size=32", "n_epochs=1",
                      "policy_kwargs={net_arch: [16], lstm_hidden_size: 8}"],
}
ENV_KW = ["--env-kwargs", "episode_seconds=3.0"]


def _train(algo, out, timesteps):
    return train_main(["--algo", algo, "--env", "HoverChase-v0", "--timesteps", str(timesteps),
                       "--n-envs", "2", "--out", str(out), "--params", *TINY[algo], *ENV_KW,
                       "--eval-freq", "128", "--eval-episodes", "2", "--checkpoint-freq", "0",
                       "--no-progress-bar"])


def test_the_new_algorithms_are_offered():
    assert {"a2c", "tqc", "crossq", "recurrent_ppo"} <= set(ALGOS)
    assert {"tqc", "crossq"} <= set(OFF_POLICY) and RECURRENT == ("recurrent_ppo",)


@pytest.mark.parametrize("algo", sorted(TINY))
def test_shipped_defaults_build_the_algorithm(algo):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from train.common import algo_class
    from train.vec_adapter import make_vec_env

    hp = load_hyperparams(algo, "uav_chase_env/HoverChase-v0")
    venv = make_vec_env("HoverChase-v0", 2)
    try:
        model = algo_class(algo)(hp["policy"], venv, device="cpu", **build_algo_kwargs(hp))
        assert model.n_envs == 2
    finally:
        venv.close()
    assert not isinstance(venv, DummyVecEnv)  # the native adapter


@pytest.mark.parametrize("algo", sorted(TINY))
def test_train_resume_enjoy_export_evaluate(tmp_path, algo, capsys):
    run = tmp_path / "run"
    assert _train(algo, run, 128) == 0
    assert train_main(["--resume", str(run), "--timesteps", "256", "--no-progress-bar"]) == 0
    cfg = yaml.safe_load((run / rundir.CONFIG).read_text())
    assert cfg["algo"] == algo and cfg["timesteps_done"] >= 256 and cfg["resumes"] == 1
    assert (run / rundir.REPLAY).is_file() == (algo in OFF_POLICY)

    assert enjoy.main([str(run), "--episodes", "2"]) == 0
    assert "episode 1" in capsys.readouterr().out

    dest = tmp_path / "agent"
    assert export.main([str(run), str(dest)]) == 0
    res = evaluate_policies("HoverChase-v0", [str(dest), "paper"], episodes=2, seed=1000,
                            env_kwargs={"episode_seconds": 3.0}, progress=False)
    assert set(res["policies"]) == {"learned:agent", "paper"}
    assert np.isfinite(res["policies"]["learned:agent"]["mean_return"])


def test_recurrent_state_follows_the_episodes(tmp_path):
    """The LSTM state is used (actions depend on it) and reset at each episode start, so batched
    evaluation equals one episode at a time and a replayed episode gives the same actions."""
    run = tmp_path / "run"
    assert _train("recurrent_ppo", run, 128) == 0
    pol = load_agent(run)
    assert pol.recurrent
    own = load_agent(run / "model.zip")  # a run's own model.zip keeps the run's statistics
    np.testing.assert_array_equal(own.normalize(np.ones(pol.obs_dim)), pol.normalize(np.ones(pol.obs_dim)))
    kw = {"episode_seconds": 3.0}
    batched = evaluate_on_seeds(pol, "HoverChase-v0", kw, [1000, 1001, 1002])
    single = [evaluate_on_seeds(pol, "HoverChase-v0", kw, [s])["episodes"][0] for s in (1000, 1001, 1002)]
    for b, s in zip(batched["episodes"], single, strict=True):
        assert b["return"] == pytest.approx(s["return"], rel=1e-5)

    # A stateful rollout by hand (the state carried, reset at the start) is what every consumer
    # must reproduce: train.evaluation, baselines.evaluate and train.enjoy.
    env = gym.make("uav_chase_env/HoverChase-v0", **kw)
    obs, _ = env.reset(seed=1000)
    state, start, ret, done = None, np.ones(1, dtype=bool), 0.0, False
    while not done:
        action, state = pol.predict(obs, state=state, episode_start=start)
        start[:] = False
        obs, r, term, trunc, _ = env.step(action)
        ret, done = ret + float(r), term or trunc
    env.close()
    assert batched["episodes"][0]["return"] == pytest.approx(ret, rel=1e-5)
    res = evaluate_policies("HoverChase-v0", [str(run)], episodes=3, seed=1000, env_kwargs=kw, progress=False)
    assert res["policies"]["learned:run"]["mean_return"] == pytest.approx(batched["mean_return"], rel=1e-5)
    stats = enjoy.run(enjoy.build_parser().parse_args([str(run), "--seed", "1000", "--env-kwargs",
                                                       "episode_seconds=3.0"]))
    assert stats[0]["return"] == pytest.approx(ret, rel=1e-5)

    obs = np.random.default_rng(0).normal(size=(2, pol.obs_dim))
    a0, state = pol.predict(obs, state=None, episode_start=np.ones(2, dtype=bool))
    a1, state1 = pol.predict(obs, state=state, episode_start=np.zeros(2, dtype=bool))
    a_reset, _ = pol.predict(obs, state=state1, episode_start=np.ones(2, dtype=bool))
    assert not np.allclose(state[0], state1[0])  # the state advances ...
    assert not np.allclose(a1, a0, rtol=1e-4)  # ... and moves the actions
    np.testing.assert_allclose(a_reset, a0, rtol=1e-6)  # episode_start resets it
