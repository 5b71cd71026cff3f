"""Hyperparameter files and their conversion into algorithm kwargs; CLI value parsing; seeds."""

from __future__ import annotations

import pytest
import torch.nn as nn

from train.common import ALGOS, check_env_kwargs, eval_seeds, parse_env_kwargs, training_seeds
from train.hyperparams import build_algo_kwargs, load_hyperparams, normalize_kwargs


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("env", ["HoverChase-v0", "FixedWingChase-v0"])
def test_every_shipped_file_builds(algo, env):
    hp = load_hyperparams(algo, env)
    assert hp["n_envs"] >= 1 and hp["n_timesteps"] > 0
    kw = build_algo_kwargs(hp)
    assert not {"n_envs", "n_timesteps", "policy", "normalize", "env_mix"} & set(kw)
    assert normalize_kwargs(hp) is not None


def test_zoo_strings_and_schedules():
    hp = {"policy_kwargs": "dict(net_arch=[8, 8], activation_fn=nn.ReLU, log_std_init=-2)",
          "learning_rate": "lin_1e-3", "normalize": "dict(norm_obs=True, norm_reward=False)",
          "action_noise": "normal_0.2"}
    kw = build_algo_kwargs(hp)
    assert kw["policy_kwargs"] == {"net_arch": [8, 8], "activation_fn": nn.ReLU, "log_std_init": -2}
    assert kw["learning_rate"](1.0) == pytest.approx(1e-3) and kw["learning_rate"](0.5) == pytest.approx(5e-4)
    assert kw["action_noise"]._sigma.tolist() == [0.2, 0.2, 0.2]
    assert normalize_kwargs(hp) == {"norm_obs": True, "norm_reward": False}
    tanh = build_algo_kwargs({"policy_kwargs": {"activation_fn": "tanh"}})["policy_kwargs"]["activation_fn"]
    assert tanh is nn.Tanh


@pytest.mark.parametrize("hp,words", [
    ({"policy_kwargs": "__import__('os').system('true')"}, "policy_kwargs"),
    ({"policy_kwargs": "dict(a=open('x'))"}, "unsupported"),
    ({"policy_kwargs": {"activation_fn": "nope"}}, "activation_fn"),
    ({"learning_rate": "cosine"}, "learning_rate"),
    ({"action_noise": "ou_0.1"}, "action_noise"),
])
def test_bad_hyperparameters(hp, words):
    with pytest.raises(ValueError, match=words):
        build_algo_kwargs(hp)


def test_missing_entries(tmp_path):
    with pytest.raises(ValueError, match="no hyperparameters"):
        load_hyperparams("ppo", "CartPole-v1")
    with pytest.raises(ValueError, match="unknown algorithm"):
        load_hyperparams("dqn", "HoverChase-v0")
    bad = tmp_path / "x.yml"
    bad.write_text("HoverChase-v0: [unclosed")
    with pytest.raises(ValueError, match="not valid YAML"):
        load_hyperparams("ppo", "HoverChase-v0", bad)


def test_env_kwargs_parsing():
    assert parse_env_kwargs(["delay=1.0", "fov_gated=true", "reward_weights={fov_cost: 2}"]) == {
        "delay": 1.0, "fov_gated": True, "reward_weights": {"fov_cost": 2}}
    with pytest.raises(ValueError, match="key=value"):
        parse_env_kwargs(["delay"])
    with pytest.raises(ValueError, match="airframe"):
        check_env_kwargs("HoverChase-v0", {"airframe": "fixed_wing"})


def test_seed_ranges_do_not_overlap():
    assert training_seeds(0, 4) == [0, 1, 2, 3] and training_seeds(0, 4, block=2) == [8, 9, 10, 11]
    with pytest.raises(ValueError, match="training range"):
        training_seeds(999, 2)
    with pytest.raises(ValueError, match="training range"):
        training_seeds(-1, 2)
    assert min(eval_seeds(5)) == 10_000


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("env", ["HoverChase-v0", "FixedWingChase-v0"])
def test_shipped_files_pass_the_check(algo, env):
    from train.hp_check import check_hyperparams

    check_hyperparams(algo, load_hyperparams(algo, env))


def test_every_schedule_argument_is_converted():
    from train.common import algo_class
    from train.hp_check import schedule_args
    from train.hyperparams import SCHEDULE_KEYS

    assert "clip_range" in schedule_args(algo_class("ppo"))
    for algo in ALGOS:
        assert schedule_args(algo_class(algo)) <= set(SCHEDULE_KEYS), algo


@pytest.mark.parametrize("algo,hp,words", [
    ("ppo", {"bogus_param": 1}, "unknown hyperparameter 'bogus_param' for ppo"),
    ("sac", {"n_epochs": 3}, "unknown hyperparameter 'n_epochs' for sac"),
    ("ppo", {"_init_setup_model": False}, "unknown hyperparameter '_init_setup_model'"),
    ("ppo", {"seed": 3}, "set by train.train (--seed)"),
    ("ppo", {"n_steps": -1}, "n_steps=-1: must be an integer >= 1"),
    ("ppo", {"n_steps": 6.5}, "n_steps=6.5"),
    ("ppo", {"batch_size": True}, "batch_size=True"),
    ("ppo", {"batch_size": 1}, "PPO needs >= 2"),
    ("ppo", {"n_steps": 1, "n_envs": 1}, "n_steps * n_envs >= 2"),
    ("a2c", {"n_steps": 1}, "n_steps * n_envs >= 2"),
    ("ppo", {"gamma": 1.5}, "gamma=1.5: must be a finite number > 0 and <= 1"),
    ("ppo", {"gae_lambda": -0.1}, "gae_lambda"),
    ("ppo", {"clip_range": "lin_x"}, "clip_range='lin_x'"),
    ("ppo", {"clip_range": -0.2}, "clip_range=-0.2"),
    ("ppo", {"learning_rate": "lin_0"}, "learning_rate='lin_0'"),
    ("td3", {"tau": 0}, "tau=0"),
    ("sac", {"ent_coef": -1.0}, "ent_coef=-1.0"),
    ("sac", {"buffer_size": "big"}, "buffer_size='big'"),
    ("ppo", {"policy": "CnnPolicyy"}, "policy='CnnPolicyy'"),
    ("ppo", {"policy_kwargs": {"net_archh": [8]}}, "unknown policy_kwargs key 'net_archh'"),
    ("sac", {"policy_kwargs": {"ortho_init": False}}, "unknown policy_kwargs key 'ortho_init'"),
    ("ppo", {"policy_kwargs": {"net_arch": [64, 0]}}, "net_arch"),
    ("ppo", {"policy_kwargs": "dict(net_arch=[8], squash=True)"}, "unknown policy_kwargs key 'squash'"),
])
def test_check_hyperparams_names_the_key(algo, hp, words):
    from train.hp_check import check_hyperparams

    with pytest.raises(ValueError) as err:
        check_hyperparams(algo, hp)
    assert words in str(err.value)


def test_zoo_forms_pass_the_check():
    from train.hp_check import check_hyperparams

    check_hyperparams("ppo", {"clip_range": "lin_0.2", "learning_rate": "lin_3e-4", "clip_range_vf": None,
                              "target_kl": None, "policy_kwargs": {"net_arch": {"pi": [8], "vf": [8]}}})
    check_hyperparams("sac", {"ent_coef": "auto_0.1", "train_freq": [1, "episode"], "gradient_steps": -1})
    kw = build_algo_kwargs({"clip_range": "lin_0.2"})
    assert kw["clip_range"](1.0) == pytest.approx(0.2) and kw["clip_range"](0.25) == pytest.approx(0.05)
