"""Hyperparameters per (algorithm, env), rl-baselines3-zoo style (``train/hyperparams/<algo>.yml``).

Each file maps an env id (``HoverChase-v0``) to a dict. Keys consumed here (not passed to the
algorithm): ``n_envs``, ``n_timesteps``, ``policy``, ``normalize`` (bool, or a dict / zoo string
of ``VecNormalize`` kwargs), ``env_mix`` (a list of env-kwarg updates: the training and evaluation
sub-envs are split evenly over these settings, e.g. ``[{}, {delay: 1.0}, {fov_gated: true}]``).
Everything else goes to the algorithm's constructor after
conversion:

* ``learning_rate`` and the other :data:`SCHEDULE_KEYS` (PPO's ``clip_range``,
  ``clip_range_vf``): a number, or ``lin_<x>`` for a linear decay from ``x`` to 0 (zoo);
* ``policy_kwargs``: a dict (``activation_fn`` as ``tanh`` / ``relu`` / ``elu`` / ``nn.Tanh``),
  or a zoo string such as ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``;
* ``action_noise`` (TD3/SAC): ``normal_<sigma>``.
"""

from __future__ import annotations

import ast
import copy
from pathlib import Path
from typing import Any

import yaml

from train.common import ALGOS

HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"
META_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "env_mix")
#: Constructor arguments SB3 types ``float | Schedule`` (``train.hp_check`` checks the list).
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU", "silu": "SiLU"}


def load_hyperparams(algo: str, env_short: str, path: str | Path | None = None) -> dict[str, Any]:
    """The raw hyperparameter dict of ``(algo, env_short)`` from ``<algo>.yml`` (or ``path``)."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    file = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    try:
        table = yaml.safe_load(file.read_text())
    except FileNotFoundError:
        raise ValueError(f"hyperparameter file {file} does not exist") from None
    except yaml.YAMLError as e:
        raise ValueError(f"hyperparameter file {file} is not valid YAML: {e}") from None
    if not isinstance(table, dict) or env_short not in table:
        known = sorted(table) if isinstance(table, dict) else []
        raise ValueError(f"no hyperparameters for {env_short!r} in {file} (has: {known})")
    hp = table[env_short]
    if not isinstance(hp, dict):
        raise ValueError(f"hyperparameters of {env_short!r} in {file} must be a mapping")
    return copy.deepcopy(hp)


def _parse_zoo_dict(text: str, what: str) -> dict[str, Any]:
    """Parse ``"dict(a=1, b=[2, 3], act=nn.Tanh)"`` without ``eval``: literals plus ``nn.X`` names."""
    try:
        node = ast.parse(text.strip(), mode="eval").body
    except SyntaxError:
        raise ValueError(f"{what}: cannot parse {text!r}") from None
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict"
            and not node.args):
        raise ValueError(f"{what}: expected dict(key=value, ...), got {text!r}")
    out: dict[str, Any] = {}
    for kw in node.keywords:
        v = kw.value
        if isinstance(v, ast.Attribute) and isinstance(v.value, ast.Name) and v.value.id == "nn":
            out[kw.arg] = "nn." + v.attr
        elif isinstance(v, ast.Call) and isinstance(v.func, ast.Name) and v.func.id == "dict":
            out[kw.arg] = _parse_zoo_dict(ast.unparse(v), what)
        else:
            try:
                out[kw.arg] = ast.literal_eval(v)
            except ValueError:
                raise ValueError(f"{what}: unsupported value {ast.unparse(v)!r}") from None
    return out


def _activation(name: Any):
    import torch.nn as nn

    if not isinstance(name, str):
        raise ValueError(f"activation_fn must be a name such as 'tanh', got {name!r}")
    attr = name[3:] if name.startswith("nn.") else _ACTIVATIONS.get(name.lower(), name)
    cls = getattr(nn, attr, None)
    if not isinstance(cls, type) or not issubclass(cls, nn.Module):
        raise ValueError(f"unknown activation_fn {name!r}")
    return cls


def linear_schedule(initial: float):
    """Learning rate decaying linearly from ``initial`` (start) to 0 (end of training)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def build_algo_kwargs(hp: dict[str, Any], n_actions: int = 3) -> dict[str, Any]:
    """Algorithm constructor kwargs from a hyperparameter dict (meta keys removed, values converted)."""
    kw = {k: copy.deepcopy(v) for k, v in hp.items() if k not in META_KEYS}
    for key in SCHEDULE_KEYS:
        if isinstance(kw.get(key), str):
            from train.hp_check import parse_schedule

            kw[key] = parse_schedule(key, kw[key])
    pk = kw.get("policy_kwargs")
    if isinstance(pk, str):
        pk = _parse_zoo_dict(pk, "policy_kwargs")
    if pk is not None:
        if not isinstance(pk, dict):
            raise ValueError(f"policy_kwargs must be a mapping, got {pk!r}")
        if "activation_fn" in pk:
            pk["activation_fn"] = _activation(pk["activation_fn"])
        kw["policy_kwargs"] = pk
    noise = kw.get("action_noise")
    if isinstance(noise, str):
        import numpy as np
        from stable_baselines3.common.noise import NormalActionNoise

        if not noise.startswith("normal_"):
            raise ValueError(f"action_noise {noise!r}: use normal_<sigma>")
        sigma = float(noise[len("normal_"):])
        kw["action_noise"] = NormalActionNoise(np.zeros(n_actions), sigma * np.ones(n_actions))
    return kw


def normalize_kwargs(hp: dict[str, Any]) -> dict[str, Any] | None:
    """``VecNormalize`` kwargs, or ``None`` when ``normalize`` is false/absent."""
    norm = hp.get("normalize", False)
    if norm is False or norm is None:
        return None
    if norm is True:
        return {}
    if isinstance(norm, str):
        return _parse_zoo_dict(norm, "normalize")
    if isinstance(norm, dict):
        return dict(norm)
    raise ValueError(f"normalize must be true/false or a mapping, got {norm!r}")


def json_safe(hp: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``hp`` writable to YAML (strings stay strings; nothing executable)."""
    return yaml.safe_load(yaml.safe_dump(hp))
