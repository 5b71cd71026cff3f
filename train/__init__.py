"""Learned waypoint policies for uav_chase_env with Stable-Baselines3.

* ``python -m train.train``: train PPO / SAC / TD3 / A2C / TQC / CrossQ / RecurrentPPO
  (hyperparameters in ``train/hyperparams``, rl-baselines3-zoo's format);
* ``python -m train.enjoy``: watch or record a trained agent;
* :func:`train.agent.load_run`: a run folder as an SB3-style policy; :func:`train.agent.load_agent`:
  also an rl-baselines3-zoo run or a bare model zip (used by ``baselines.evaluate``);
* ``python -m train.zoo_cli``: rl-baselines3-zoo commands with the env ids registered.

Importing this package is cheap: Stable-Baselines3 and torch are imported by the submodules
that need them.
"""

from __future__ import annotations

from typing import Any

__all__ = ["load_run", "load_agent", "LearnedPolicy"]


def __getattr__(name: str) -> Any:
    # Lazy: ``import train`` must not pull in torch.
    if name in __all__:
        from train import agent

        return getattr(agent, name)
    raise AttributeError(f"module 'train' has no attribute {name!r}")
