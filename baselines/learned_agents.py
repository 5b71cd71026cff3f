"""Shipped learned agents and the env settings they were trained on.

A shipped agent is a folder of ``train/pretrained/`` (``model.zip``, ``vecnormalize.pkl`` and a
``config.yml`` recording ``env``, ``env_kwargs`` and, for a mixed-setting run,
``hyperparams.env_mix``). Studies that publish learned rows ask :func:`agents_for` which agents
were trained on the env they evaluate, so that no agent is scored on an env it never saw (a
gimbal agent in a nadir cell could not even act: its action has 5 entries).

This module only reads the folders' ``config.yml``; loading an agent goes through
:func:`baselines.registry.make_policy` (the loader the ``train`` package registers), so
``baselines`` still never imports ``train``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from uav_chase_env import ENV_IDS
from uav_chase_env.config import ChaseConfig

#: The shipped agents' folder, beside this package (also where an installed wheel puts it).
PRETRAINED = Path(__file__).resolve().parents[1] / "train" / "pretrained"

#: Fields that shape the training signal (the reward, where a training episode ends) but not the
#: env the agent acts in: an agent trained with other values still acts in the same world.
TRAINING_ONLY = ("reward_weights", "lost_time")
#: Fields that choose how the env is computed, not what it computes (the backends agree).
EXECUTION = ("backend", "threads")


@dataclass(frozen=True)
class ShippedAgent:
    """One agent folder and what it was trained on.

    Attributes:
        path: the folder.
        env_id: its env, ``uav_chase_env/<id>``.
        settings: the env kwargs of each training setting (``env_kwargs`` updated by each
            ``env_mix`` entry; one setting without a mix).
    """

    path: Path
    env_id: str
    settings: tuple[dict[str, Any], ...]

    @property
    def name(self) -> str:
        """The folder's name (``learned:<name>`` is its label in tables)."""
        return self.path.name


def read_agent(path: str | Path) -> ShippedAgent:
    """The :class:`ShippedAgent` of the folder ``path``.

    Raises:
        ValueError: no readable ``config.yml``, or one without a known ``env`` (named).
    """
    d = Path(path)
    cfg_path = d / "config.yml"
    try:
        cfg = yaml.safe_load(cfg_path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{cfg_path}: cannot read the agent's config ({exc})") from None
    if not isinstance(cfg, dict) or cfg.get("env") not in ENV_IDS:
        raise ValueError(f"{cfg_path}: env must be one of {', '.join(ENV_IDS)}, "
                         f"got {None if not isinstance(cfg, dict) else cfg.get('env')!r}")
    base = dict(cfg.get("env_kwargs") or {})
    mix = (cfg.get("hyperparams") or {}).get("env_mix") or [{}]
    if not isinstance(mix, list) or not all(isinstance(m, dict) for m in mix):
        raise ValueError(f"{cfg_path}: hyperparams.env_mix must be a list of mappings, got {mix!r}")
    return ShippedAgent(d, cfg["env"], tuple({**base, **m} for m in mix))


def shipped_agents(directory: str | Path = PRETRAINED) -> list[ShippedAgent]:
    """Every agent folder (one holding ``model.zip`` and ``config.yml``) in ``directory``,
    sorted by name; none if the directory does not exist."""
    d = Path(directory)
    if not d.is_dir():
        return []
    return [read_agent(p) for p in sorted(d.iterdir())
            if (p / "model.zip").is_file() and (p / "config.yml").is_file()]


def _acted_in(env_id: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """The full configuration of ``env_id`` with ``kwargs``, less the fields that do not change
    the env an agent acts in (:data:`TRAINING_ONLY`, :data:`EXECUTION`)."""
    kwargs = {k: v for k, v in kwargs.items() if k not in TRAINING_ONLY + EXECUTION}
    cfg = ChaseConfig.from_kwargs(ENV_IDS[env_id], **kwargs).to_dict()
    for key in TRAINING_ONLY + EXECUTION:
        cfg.pop(key)
    return cfg


def trained_on(agent: ShippedAgent, env_id: str, env_kwargs: dict[str, Any]) -> bool:
    """Whether one of ``agent``'s training settings is the env ``env_id`` with ``env_kwargs``
    (every field equal once defaults are filled in, except :data:`TRAINING_ONLY` and
    :data:`EXECUTION`)."""
    full = env_id if env_id.startswith("uav_chase_env/") else "uav_chase_env/" + env_id
    if agent.env_id != full:
        return False
    target = _acted_in(full, env_kwargs)
    return any(_acted_in(full, s) == target for s in agent.settings)


def agents_for(env_id: str, env_kwargs: dict[str, Any], agents: list[ShippedAgent]) -> list[ShippedAgent]:
    """The agents of ``agents`` trained on ``env_id`` with ``env_kwargs`` (:func:`trained_on`)."""
    return [a for a in agents if trained_on(a, env_id, env_kwargs)]
