"""The zoo value formats in ``train.train``: full-id keys, schedules, noise, callbacks, refusals."""

from __future__ import annotations

import pytest
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

from train.hyperparams import (
    HYPERPARAMS_DIR,
    build_algo_kwargs,
    build_callbacks,
    load_hyperparams,
    normalize_kwargs,
    yaml_env_kwargs,
)
from train.train import main as train_main


class CountingCallback(BaseCallback):
    """Counts env steps (a ``callback:`` entry for the test below)."""

    calls = 0

    def __init__(self, label: str = "x") -> None:
        super().__init__()
        self.label = label

    def _on_step(self) -> bool:
        CountingCallback.calls += 1
        return True


def test_shipped_files_are_keyed_by_full_ids_with_zoo_values():
    for path in sorted(HYPERPARAMS_DIR.glob("*.yml")):
        table = yaml.safe_load(path.read_text())
        assert set(table) == {"uav_chase_env/HoverChase-v0", "uav_chase_env/FixedWingChase-v0"}, path
        for hp in table.values():
            assert isinstance(hp["policy_kwargs"], str) and isinstance(hp["normalize"], str), path
            assert "env_mix" not in hp and "action_noise" not in hp, path


def test_old_bare_id_files_still_load(tmp_path):
    old = tmp_path / "old.yml"
    old.write_text("HoverChase-v0: {n_envs: 2, n_timesteps: 10, policy: MlpPolicy}\n")
    assert load_hyperparams("ppo", "uav_chase_env/HoverChase-v0", old)["n_envs"] == 2
    assert load_hyperparams("ppo", "HoverChase-v0", old)["n_timesteps"] == 10


def test_extensions_are_merged_and_checked(tmp_path):
    f = tmp_path / "h.yml"
    f.write_text("uav_chase_env/HoverChase-v0: {n_envs: 2}\n"
                 "extensions: {uav_chase_env/HoverChase-v0: {env_mix: [{}, {delay: 1.0}]}}\n")
    assert load_hyperparams("ppo", "HoverChase-v0", f)["env_mix"] == [{}, {"delay": 1.0}]
    f.write_text("uav_chase_env/HoverChase-v0: {n_envs: 2}\n"
                 "extensions: {uav_chase_env/HoverChase-v0: {gamma: 0.5}}\n")
    with pytest.raises(ValueError, match=r"extensions.*unknown key\(s\) \['gamma'\]"):
        load_hyperparams("ppo", "HoverChase-v0", f)


def test_zoo_value_formats():
    kw = build_algo_kwargs({"clip_range": "lin_0.2", "clip_range_vf": 0.5, "learning_rate": "lin_3e-4",
                            "noise_type": "ornstein-uhlenbeck", "noise_std": 0.3,
                            "train_freq": [1, "episode"], "env_kwargs": {"delay": 1.0}, "callback": None})
    assert kw["clip_range"](0.5) == pytest.approx(0.1) and kw["clip_range_vf"] == 0.5
    assert kw["learning_rate"](1.0) == pytest.approx(3e-4)
    assert isinstance(kw["action_noise"], OrnsteinUhlenbeckActionNoise)
    assert kw["action_noise"]._sigma.tolist() == pytest.approx([0.3] * 3)
    assert kw["train_freq"] == (1, "episode")
    assert not {"noise_type", "noise_std", "env_kwargs", "callback"} & set(kw)
    assert isinstance(build_algo_kwargs({"noise_type": "normal", "noise_std": 0.1})["action_noise"],
                      NormalActionNoise)
    assert normalize_kwargs({"normalize": "{'norm_obs': True, 'norm_reward': False}"}) == {
        "norm_obs": True, "norm_reward": False}
    assert yaml_env_kwargs({"env_kwargs": "dict(delay=1.0)"}) == {"delay": 1.0}
    rb = build_algo_kwargs({"replay_buffer_kwargs": "dict(handle_timeout_termination=True)",
                            "replay_buffer_class": "stable_baselines3.common.buffers.ReplayBuffer"})
    assert rb["replay_buffer_kwargs"] == {"handle_timeout_termination": True}
    assert rb["replay_buffer_class"].__name__ == "ReplayBuffer"


@pytest.mark.parametrize("hp,words", [
    ({"clip_range": "cos_0.2"}, "invalid clip_range='cos_0.2'"),
    ({"noise_type": "pink", "noise_std": 0.1}, "noise_type 'pink'"),
    ({"noise_type": "normal"}, "noise_std None"),
    ({"frame_stack": 4}, "frame_stack=4 is not supported by train.train"),
    ({"env_wrapper": "gymnasium.wrappers.TimeAwareObservation"}, "env_wrapper"),
    ({"normalize": "dict(norm_obs=open('x'))"}, None),
])
def test_bad_zoo_values_are_one_clear_error(hp, words):
    with pytest.raises(ValueError, match=words):
        build_algo_kwargs(hp)
        normalize_kwargs(hp)


def test_callbacks_in_the_zoo_format():
    path = f"{__name__}.CountingCallback"
    cbs = build_callbacks({"callback": [path, {path: {"label": "y"}}]})
    assert [type(c).__name__ for c in cbs] == ["CountingCallback"] * 2 and cbs[1].label == "y"
    with pytest.raises(ValueError, match="cannot import"):
        build_callbacks({"callback": "no.such.Callback"})
    with pytest.raises(ValueError, match="unexpected keyword"):
        build_callbacks({"callback": {path: {"nope": 1}}})


def _argv(out, *params):
    return ["--algo", "ppo", "--env", "HoverChase-v0", "--timesteps", "64", "--n-envs", "2",
            "--out", str(out), "--params", "n_steps=32", "batch_size=32", "n_epochs=1",
            "policy_kwargs={net_arch: [8]}", *params,
            "--eval-freq", "0", "--checkpoint-freq", "0", "--no-progress-bar"]


def test_train_uses_the_callback_and_env_kwargs_entries(tmp_path):
    CountingCallback.calls = 0
    out = tmp_path / "run"
    assert train_main(_argv(out, f"callback={__name__}.CountingCallback",
                            "env_kwargs={episode_seconds: 3.0}")) == 0
    assert CountingCallback.calls >= 32
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["env_kwargs"] == {"episode_seconds": 3.0}


def test_train_refuses_zoo_only_keys_in_one_line(tmp_path, capsys):
    assert train_main(_argv(tmp_path / "r", "frame_stack=4")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: hyperparameter frame_stack=4 is not supported")
    assert not (tmp_path / "r").exists()
