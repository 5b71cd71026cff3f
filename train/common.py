"""Shared constants and small helpers: algorithms, env ids, env kwargs, seed ranges.

Seed ranges (kept disjoint so held-out results are never seen in training or model selection):

* training: sub-env ``i`` of a run with ``--seed S`` is seeded ``S + i`` (a resumed run takes the
  next block, ``S + k * n_envs + i``); all training seeds must lie in ``[0, TRAIN_SEED_END)``;
* model selection (EvalCallback, ``eval.json``): seeds ``EVAL_SEED_START + j``, j < episodes;
* held-out comparison (docs/results.md): ``baselines.evaluate --seed HELDOUT_SEED_START``, i.e.
  seeds in ``[HELDOUT_SEED_START, EVAL_SEED_START)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import yaml

# The seed ranges live with the evaluation code (re-exported here for train's modules).
from baselines.registry import yaml_value
from baselines.seeds import EVAL_SEED_START, HELDOUT_SEED_START, TRAIN_SEED_END  # noqa: F401

ALGOS = ("ppo", "sac", "td3", "a2c", "tqc", "crossq", "recurrent_ppo")
OFF_POLICY = ("sac", "td3", "tqc", "crossq")
#: Algorithms whose policy carries a recurrent state (``predict(obs, state, episode_start)``).
RECURRENT = ("recurrent_ppo",)
#: rl-baselines3-zoo's names where they differ from ours (``--algo ppo_lstm``).
ZOO_NAMES = {"recurrent_ppo": "ppo_lstm"}
NAMESPACE = "uav_chase_env/"


def algo_class(algo: str):
    """The Stable-Baselines3 (or sb3-contrib) class of ``algo``, one of :data:`ALGOS`."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    import stable_baselines3 as sb3

    if algo in ("tqc", "crossq", "recurrent_ppo"):
        import sb3_contrib

        return {"tqc": sb3_contrib.TQC, "crossq": sb3_contrib.CrossQ,
                "recurrent_ppo": sb3_contrib.RecurrentPPO}[algo]
    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3, "a2c": sb3.A2C}[algo]


def from_zoo_algo(name: str) -> str:
    """Our name of rl-baselines3-zoo's algorithm ``name`` (``ppo_lstm`` -> ``recurrent_ppo``)."""
    ours = {v: k for k, v in ZOO_NAMES.items()}.get(name, name)
    if ours not in ALGOS:
        raise ValueError(f"unsupported algorithm {name!r}; choose one of {', '.join(ALGOS)}")
    return ours


def resolve_env_id(env: str) -> tuple[str, str]:
    """``(full_id, short_id)`` of an env given as ``HoverChase-v0`` or ``uav_chase_env/HoverChase-v0``."""
    import uav_chase_env

    short = env[len(NAMESPACE):] if env.startswith(NAMESPACE) else env
    full = NAMESPACE + short
    if full not in uav_chase_env.ENV_IDS:
        known = ", ".join(k[len(NAMESPACE):] for k in uav_chase_env.ENV_IDS)
        raise ValueError(f"unknown env {env!r}; choose one of {known}")
    return full, short


def importable_id(env_id: str) -> str:
    """``uav_chase_env:uav_chase_env/HoverChase-v0``: the id in Gymnasium's ``module:id`` form, which
    imports the package (registering the ids) in processes that never did: spawned or forkserver
    workers, Ray workers, ``record_video`` subprocesses."""
    return f"{NAMESPACE[:-1]}:{resolve_env_id(env_id)[0]}"


def airframe_of(env_id: str) -> str:
    """The airframe (``hover`` / ``fixed_wing``) an env id stands for."""
    import uav_chase_env

    return uav_chase_env.ENV_IDS[resolve_env_id(env_id)[0]]


#: How :func:`parse_env_kwargs` names an entry of ``--params`` in its errors.
PARAMS_ENTRY = "--params entry"


def parse_env_kwargs(items: Sequence[str] | None, what: str = "env kwarg") -> dict[str, Any]:
    """``["delay=1.0", "fov_gated=true"]`` -> ``{"delay": 1.0, "fov_gated": True}``.

    Values are parsed as YAML scalars/flow collections (``true``, ``1e-3``, ``{a: 1}``).

    Args:
        items: the ``key=value`` strings.
        what: what an entry is called in the error, e.g. ``"--params entry"`` for
            hyperparameters (the same syntax), so the message names the flag at fault.

    Raises:
        ValueError: an entry without ``=`` or a key, or with a value YAML cannot parse.
    """
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"invalid {what} {item!r}: expected key=value")
        try:
            out[key] = yaml_value(raw)
        except yaml.YAMLError:
            raise ValueError(f"invalid {what} {item!r}: cannot parse the value {raw!r}") from None
    return out


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any]):
    """Validate env kwargs against the config (ValueError naming the bad field); returns the
    validated :class:`uav_chase_env.config.ChaseConfig`."""
    from uav_chase_env.config import ChaseConfig

    if "airframe" in env_kwargs:
        raise ValueError("env kwarg 'airframe' is set by the env id; pick the id instead")
    return ChaseConfig.from_kwargs(airframe=airframe_of(env_id), **env_kwargs)


def training_seeds(seed: int, n_envs: int, block: int = 0) -> list[int]:
    """Seeds of the training sub-envs for resume block ``block`` (0 for a fresh run)."""
    start = seed + block * n_envs
    seeds = list(range(start, start + n_envs))
    if seed < 0 or seeds[-1] >= TRAIN_SEED_END:
        raise ValueError(
            f"training seeds {seeds[0]}..{seeds[-1]} leave the training range [0, {TRAIN_SEED_END}): "
            f"seeds >= {TRAIN_SEED_END} are reserved for held-out and model-selection evaluation"
        )
    return seeds


def eval_seeds(n: int) -> list[int]:
    """The fixed model-selection seeds (never used for training or the held-out tables)."""
    return [EVAL_SEED_START + j for j in range(n)]
