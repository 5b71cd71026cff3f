"""Hyperparameters per (algorithm, env) in rl-baselines3-zoo's format (``train/hyperparams/<algo>.yml``).

The same file loads unchanged in ``python -m rl_zoo3.train --conf-file`` and in ``train.train``.
Each file maps a full env id (``uav_chase_env/HoverChase-v0``; ``train.train`` also still reads
the bare ``HoverChase-v0`` of older files) to a dict in the zoo's value formats:

* ``n_envs``, ``n_timesteps``, ``policy``: consumed by the trainer;
* ``normalize``: ``true``/``false``, a mapping, or a zoo string of ``VecNormalize`` kwargs,
  ``"dict(norm_obs=True, norm_reward=False)"`` (or ``"{'norm_obs': True}"``);
* ``policy_kwargs``: a zoo string such as ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``
  (parsed here without ``eval``: literals plus ``nn.<Module>`` names); ``train.train`` also takes
  a mapping with ``activation_fn`` as a name (``tanh``), which the zoo cannot;
* schedules (:data:`SCHEDULE_KEYS`): a number, or ``lin_<x>`` for a linear decay from ``x`` to 0;
* ``noise_type`` (``normal`` / ``ornstein-uhlenbeck``) with ``noise_std``: the action noise of the
  off-policy algorithms (``action_noise: normal_<sigma>`` of older files is still read);
* ``env_kwargs``: env config fields (``--env-kwargs`` overrides them);
* ``callback``: an import path, a list of them, or ``{path: kwargs}`` entries (extra SB3 callbacks);
* ``train_freq``: a number or a ``[n, unit]`` list; ``replay_buffer_kwargs``: a mapping or a zoo
  ``"dict(...)"`` string; ``replay_buffer_class``: an import path;
* ``frame_stack``, ``env_wrapper``, ``vec_env_wrapper``, ``monitor_kwargs``: understood by the zoo
  only; ``train.train`` refuses them (:func:`check_supported`), because the native batched vector
  env has no per-env wrappers and the observation already carries the measurement history.

Everything else goes to the algorithm's constructor. The zoo passes every key it does not know to
the constructor too, so a project-only key (``env_mix``, ``residual``, ``critic_warmup``) in an
env's section would break ``rl_zoo3.train``; such keys live in the top-level :data:`EXTENSIONS`
section instead, which the zoo never reads (it looks up only the env id, or ``default``)::

    extensions:
      uav_chase_env/HoverChase-v0:
        env_mix: [{}, {delay: 1.0}, {fov_gated: true}]
"""

from __future__ import annotations

import ast
import copy
import importlib
from pathlib import Path
from typing import Any

import yaml

from train.common import ALGOS, NAMESPACE

HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"
#: Top-level section of project-only keys per env id (ignored by rl-baselines3-zoo).
EXTENSIONS = "extensions"
#: Keys only ``train.train`` knows; allowed in :data:`EXTENSIONS` (and in ``--params``).
PROJECT_KEYS = ("env_mix", "residual", "critic_warmup")
#: Keys consumed by the trainer, never passed to the algorithm.
META_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "callback", "noise_type",
             "noise_std", *PROJECT_KEYS)
#: The zoo's schedule keys: ``lin_<x>`` strings become linear schedules.
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
#: Zoo keys ``train.train`` refuses, with the reason.
REFUSED = {
    "frame_stack": "the observation already carries the delayed measurement history (history_len)",
    "env_wrapper": "the native batched vector env has no per-env wrappers",
    "vec_env_wrapper": "train.train builds its own vector env stack",
    "monitor_kwargs": "train.train monitors episodes with VecMonitor",
}
_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU", "silu": "SiLU"}


def _read_table(file: Path) -> dict[str, Any]:
    try:
        table = yaml.safe_load(file.read_text())
    except FileNotFoundError:
        raise ValueError(f"hyperparameter file {file} does not exist") from None
    except IsADirectoryError:
        raise ValueError(f"hyperparameter file {file} is a folder, not a YAML file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"hyperparameter file {file} cannot be read: {e}") from None
    except yaml.YAMLError as e:
        raise ValueError(f"hyperparameter file {file} is not valid YAML: {e}") from None
    if not isinstance(table, dict):
        raise ValueError(f"hyperparameter file {file} must map env ids to hyperparameters")
    return table


def load_hyperparams(algo: str, env: str, path: str | Path | None = None) -> dict[str, Any]:
    """The hyperparameter dict of ``(algo, env)`` from ``<algo>.yml`` (or ``path``).

    Args:
        algo: one of :data:`train.common.ALGOS`.
        env: ``uav_chase_env/HoverChase-v0`` or ``HoverChase-v0``; the file's entry under the full
            id is used, else the one under the bare id (older files).
        path: another file in the same format.

    Returns:
        A copy of the env's entry, updated by its :data:`EXTENSIONS` entry.

    Raises:
        ValueError: unknown algorithm, missing/invalid file, no entry for ``env``, or a key other
            than :data:`PROJECT_KEYS` in the extensions.
    """
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    file = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    table = _read_table(file)
    short = env[len(NAMESPACE):] if env.startswith(NAMESPACE) else env
    full = NAMESPACE + short
    key = full if full in table else short
    if key not in table:
        known = sorted(k for k in table if k != EXTENSIONS)
        raise ValueError(f"no hyperparameters for {full!r} in {file} (has: {known})")
    hp = table[key]
    if not isinstance(hp, dict):
        raise ValueError(f"hyperparameters of {key!r} in {file} must be a mapping")
    hp = copy.deepcopy(hp)
    ext = (table.get(EXTENSIONS) or {})
    if not isinstance(ext, dict):
        raise ValueError(f"{EXTENSIONS!r} in {file} must map env ids to project-only keys")
    extra = ext.get(full, ext.get(short)) or {}
    if not isinstance(extra, dict):
        raise ValueError(f"{EXTENSIONS}.{full} in {file} must be a mapping")
    bad = sorted(set(extra) - set(PROJECT_KEYS))
    if bad:
        raise ValueError(f"{EXTENSIONS}.{full} in {file}: unknown key(s) {bad}; it holds only "
                         f"{list(PROJECT_KEYS)} (other keys belong in the env's own section)")
    hp.update(copy.deepcopy(extra))
    return hp


def check_supported(hp: dict[str, Any]) -> None:
    """Refuse the zoo keys ``train.train`` cannot honour (:data:`REFUSED`), one clear line each."""
    for key, why in REFUSED.items():
        if hp.get(key) is not None:
            raise ValueError(f"hyperparameter {key}={hp[key]!r} is not supported by train.train ({why}); "
                             f"remove it, or train with rl_zoo3")


def _literal(node: ast.AST, what: str) -> Any:
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "nn":
        return "nn." + node.attr
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        return _parse_zoo_dict(ast.unparse(node), what)
    if isinstance(node, ast.Dict) and all(k is not None for k in node.keys):
        return {_literal(k, what): _literal(v, what) for k, v in zip(node.keys, node.values, strict=True)}
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_literal(e, what) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    try:
        return ast.literal_eval(node)
    except ValueError:
        raise ValueError(f"{what}: unsupported value {ast.unparse(node)!r}") from None


def _parse_zoo_dict(text: str, what: str) -> dict[str, Any]:
    """Parse ``"dict(a=1, act=nn.Tanh)"`` or ``"{'a': 1}"`` without ``eval``: literals plus ``nn.X``."""
    try:
        node = ast.parse(text.strip(), mode="eval").body
    except SyntaxError:
        raise ValueError(f"{what}: cannot parse {text!r}") from None
    if isinstance(node, ast.Dict):
        out = _literal(node, what)
        if not all(isinstance(k, str) for k in out):
            raise ValueError(f"{what}: keys must be strings, got {text!r}")
        return out
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict"
            and not node.args and all(kw.arg is not None for kw in node.keywords)):
        raise ValueError(f"{what}: expected dict(key=value, ...), got {text!r}")
    return {kw.arg: _literal(kw.value, what) for kw in node.keywords}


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
    """A value decaying linearly from ``initial`` (start) to 0 (end of training)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def _action_noise(kw: dict[str, Any], n_actions: int) -> None:
    """Turn ``noise_type``/``noise_std`` (zoo) or ``action_noise: normal_<sigma>`` into an object."""
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kinds = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
    noise_type, noise_std = kw.pop("noise_type", None), kw.pop("noise_std", None)
    legacy = kw.get("action_noise")
    if isinstance(legacy, str):
        if not legacy.startswith("normal_"):
            raise ValueError(f"action_noise {legacy!r}: use noise_type/noise_std (or normal_<sigma>)")
        noise_type, noise_std = "normal", legacy[len("normal_"):]
    if noise_type is None:
        return
    if noise_type not in kinds:
        raise ValueError(f"noise_type {noise_type!r}: choose one of {', '.join(kinds)}")
    try:
        sigma = float(noise_std)
    except (TypeError, ValueError):
        raise ValueError(f"noise_std {noise_std!r}: must be a number (noise_type {noise_type!r})") from None
    kw["action_noise"] = kinds[noise_type](mean=np.zeros(n_actions), sigma=sigma * np.ones(n_actions))


def build_algo_kwargs(hp: dict[str, Any], n_actions: int = 3) -> dict[str, Any]:
    """Algorithm constructor kwargs from a hyperparameter dict (meta keys removed, values converted)."""
    check_supported(hp)
    noise = ("noise_type", "noise_std")  # meta keys, but turned into action_noise below
    kw = {k: copy.deepcopy(v) for k, v in hp.items() if k not in META_KEYS or k in noise}
    for key in REFUSED:
        kw.pop(key, None)
    for key in SCHEDULE_KEYS:
        if key in kw:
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
    if isinstance(kw.get("replay_buffer_kwargs"), str):
        kw["replay_buffer_kwargs"] = _parse_zoo_dict(kw["replay_buffer_kwargs"], "replay_buffer_kwargs")
    if isinstance(kw.get("replay_buffer_class"), str):
        kw["replay_buffer_class"] = _import(kw["replay_buffer_class"], "replay_buffer_class")
    if isinstance(kw.get("train_freq"), list):
        kw["train_freq"] = tuple(kw["train_freq"])
    _action_noise(kw, n_actions)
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
    raise ValueError(f"normalize must be true/false, a mapping or a zoo string such as "
                     f"\"dict(norm_obs=True, norm_reward=False)\", got {norm!r}")


def yaml_env_kwargs(hp: dict[str, Any]) -> dict[str, Any]:
    """The ``env_kwargs`` entry of a hyperparameter dict (a mapping, possibly empty)."""
    ek = hp.get("env_kwargs") or {}
    if isinstance(ek, str):
        ek = _parse_zoo_dict(ek, "env_kwargs")
    if not isinstance(ek, dict):
        raise ValueError(f"env_kwargs must be a mapping of env config fields, got {ek!r}")
    return dict(ek)


def _import(path: str, what: str):
    module, _, name = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError):
        raise ValueError(f"{what} {path!r}: cannot import it (expected module.Class)") from None


def build_callbacks(hp: dict[str, Any]) -> list[Any]:
    """The SB3 callbacks of ``callback`` (the zoo's format: a path, a list, ``{path: kwargs}``)."""
    spec = hp.get("callback")
    if spec is None:
        return []
    out = []
    for item in spec if isinstance(spec, list) else [spec]:
        if isinstance(item, dict) and len(item) == 1:
            path, kwargs = next(iter(item.items()))
        elif isinstance(item, str):
            path, kwargs = item, {}
        else:
            raise ValueError(f"callback {item!r}: expected module.Class or {{module.Class: {{kwargs}}}}")
        try:
            out.append(_import(path, "callback")(**(kwargs or {})))
        except TypeError as e:
            raise ValueError(f"callback {path!r}: {e}") from None
    return out


def json_safe(hp: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``hp`` writable to YAML (strings stay strings; nothing executable)."""
    return yaml.safe_load(yaml.safe_dump(hp))
