"""Critic warm-up: the actor stays put while only the value function trains, then moves.

Tiny runs: 2 sub-envs x 64 steps = 128 timesteps per rollout, so ``critic_warmup=128`` freezes
the actor for exactly the first update.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
import yaml
from stable_baselines3.common.callbacks import BaseCallback

from train import rundir
from train.agent import load_run
from train.export import main as export_main
from train.train import EXIT_INTERRUPTED, main
from train.warmup import actor_parameters, parse_warmup

ENV = "FixedWingChase-v0"


def _argv(algo: str, out, timesteps: int, warmup: int | str, *extra: str) -> list[str]:
    net = ("policy_kwargs={net_arch: [16], lstm_hidden_size: 8}" if algo == "recurrent_ppo"
           else "policy_kwargs={net_arch: [16]}")
    return ["--algo", algo, "--env", ENV, "--timesteps", str(timesteps), "--n-envs", "2", "--out", str(out),
            "--params", "n_steps=64", "batch_size=64", "n_epochs=2", "env_mix=null", net,
            f"critic_warmup={warmup}", *extra, "--env-kwargs", "episode_seconds=3.0",
            "--eval-freq", "0", "--checkpoint-freq", "0", "--no-progress-bar"]


def _split(policy) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
    """``(actor, critic)`` parameter copies of a policy, by name."""
    actor_ids = {id(p) for p in actor_parameters(policy)}
    actor, critic = {}, {}
    for name, p in policy.named_parameters():
        (actor if id(p) in actor_ids else critic)[name] = p.detach().clone()
    return actor, critic


class _Snapshots(BaseCallback):
    """Actor and critic parameters at training start and after every update.

    Args:
        stop_after_updates: raise ``KeyboardInterrupt`` (Ctrl-C) once that many updates are done.
    """

    def __init__(self, stop_after_updates: int | None = None) -> None:
        super().__init__()
        self.snaps: list[tuple[dict, dict]] = []
        self.stop_after_updates = stop_after_updates
        self._first = True

    def _on_training_start(self) -> None:
        self.snaps.append(_split(self.model.policy))

    def _on_rollout_start(self) -> None:
        if self._first:  # no update before the first rollout
            self._first = False
            return
        self.snaps.append(_split(self.model.policy))
        if self.stop_after_updates is not None and len(self.snaps) > self.stop_after_updates:
            raise KeyboardInterrupt

    def _on_step(self) -> bool:
        return True


def _same(a: dict, b: dict) -> bool:
    return all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("algo", ["ppo", "recurrent_ppo"])
def test_actor_frozen_during_warmup_then_trains(tmp_path, algo):
    snaps = _Snapshots()
    run = tmp_path / "run"
    assert main(_argv(algo, run, 384, 128), callbacks=[snaps]) == 0
    (a0, c0), (a1, c1), (a2, c2) = snaps.snaps[:3]
    assert _same(a0, a1), "the actor moved during the warm-up"
    assert not _same(c0, c1), "the critic did not train during the warm-up"
    assert not _same(a1, a2), "the actor did not train after the warm-up"
    final = load_run(run).model.policy
    assert all(p.requires_grad for p in final.parameters())
    cfg = yaml.safe_load((run / rundir.CONFIG).read_text())
    assert cfg["hyperparams"]["critic_warmup"] == 128


def test_without_warmup_the_first_update_moves_the_actor(tmp_path):
    snaps = _Snapshots()
    assert main(_argv("ppo", tmp_path / "run", 256, 0), callbacks=[snaps]) == 0
    (a0, _), (a1, _) = snaps.snaps[:2]
    assert not _same(a0, a1)


def test_resume_continues_the_warmup_and_exports(tmp_path):
    run = tmp_path / "run"
    # Stopped after the first update (frozen); the resumed run's first update is still inside
    # the 256-step warm-up, its second is not.
    assert main(_argv("ppo", run, 512, 256), callbacks=[_Snapshots(stop_after_updates=1)]) == EXIT_INTERRUPTED
    saved = _split(load_run(run).model.policy)
    assert yaml.safe_load((run / rundir.CONFIG).read_text())["timesteps_done"] == 128
    snaps = _Snapshots()
    assert main(["--resume", str(run), "--no-progress-bar"], callbacks=[snaps]) == 0
    (a0, c0), (a1, c1), (a2, _) = snaps.snaps[:3]
    assert _same(saved[0], a0) and _same(a0, a1) and not _same(c0, c1)
    assert not _same(a1, a2)
    dest = tmp_path / "agent"
    assert export_main([str(run), str(dest)]) == 0
    pol = load_run(dest)
    assert pol.config["hyperparams"]["critic_warmup"] == 256
    assert pol.predict(np.zeros((1, pol.obs_dim)))[0].shape == (1, 3)


def test_parse_warmup_checks_the_value():
    assert parse_warmup(None, "ppo") == 0
    assert parse_warmup(1.0e6, "recurrent_ppo", 2_000_000) == 1_000_000
    assert parse_warmup(0, "sac") == 0
    for value, algo, words in ((-1, "ppo", "critic_warmup"), (1.5, "ppo", "whole number"),
                               (True, "ppo", "whole number"), ("1e6", "ppo", "whole number"),
                               (100, "sac", "on-policy"), (200, "ppo", "below")):
        with pytest.raises(ValueError, match=words):
            parse_warmup(value, algo, 200)


@pytest.mark.parametrize("value, words",
                         [("-5", "critic_warmup"), ("400", "below"), ("abc", "critic_warmup")])
def test_bad_warmup_exits_2_before_a_folder_exists(tmp_path, capsys, value, words):
    out = tmp_path / "run"
    assert main(_argv("ppo", out, 384, value)) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and words in err and "Traceback" not in err
    assert not out.exists()


def test_off_policy_warmup_refused(tmp_path, capsys):
    argv = ["--algo", "sac", "--env", ENV, "--timesteps", "200", "--out", str(tmp_path / "r"),
            "--params", "critic_warmup=100", "env_mix=null", "--no-progress-bar"]
    assert main(argv) == 2
    assert "on-policy" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
