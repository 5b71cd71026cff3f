"""Learned waypoint policies for uav_chase_env with Stable-Baselines3.

* ``python -m train.train``: train PPO / SAC / TD3 / A2C / TQC / CrossQ / RecurrentPPO
  (hyperparameters in ``train/hyperparams``, rl-baselines3-zoo's format);
* ``python -m train.enjoy``: watch or record a trained agent;
* :func:`train.agent.load_run`: a run folder as an SB3-style policy; :func:`train.agent.load_agent`:
  also an rl-baselines3-zoo run or a bare model zip. Importing ``train`` registers the loader
  with :func:`baselines.registry.register_loader`, and the entry point
  ``uav_chase_env.run_loaders: sb3`` (``pyproject.toml``) makes ``baselines.evaluate`` do the same
  without importing ``train`` itself;
* ``python -m train.zoo_cli``: rl-baselines3-zoo commands with the env ids registered.

Importing this package is cheap: Stable-Baselines3 and torch are imported by the submodules
that need them.
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["load_run", "load_agent", "LearnedPolicy", "register_run_loader"]


def register_run_loader() -> None:
    """Register :func:`train.agent.load_for_env` for learned agents with ``baselines.registry``
    (idempotent; also the ``uav_chase_env.run_loaders`` entry point).

    It takes any existing path: a project run or export, an rl-baselines3-zoo run folder or a
    bare model zip; its errors name what a folder lacks (``config.yml``, ``model.zip``, ...).
    """
    from baselines import registry
    from train import agent

    registry.register_loader(os.path.exists, agent.load_for_env)


def __getattr__(name: str) -> Any:
    # Lazy: ``import train`` must not pull in torch.
    if name in ("load_run", "LearnedPolicy"):
        from train import agent

        return getattr(agent, name)
    raise AttributeError(f"module 'train' has no attribute {name!r}")


register_run_loader()
