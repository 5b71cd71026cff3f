"""Agents trained elsewhere: rl-baselines3-zoo run folders and bare SB3 ``model.zip`` files.

An rl-baselines3-zoo run (``python -m rl_zoo3.train ... -f logs``) is the folder
``logs/<algo>/<env name>_<N>/``, where ``<env name>`` is the env id with ``/`` replaced by ``-``
(``uav_chase_env-HoverChase-v0``)::

    <env name>.zip          the final model
    best_model.zip          the EvalCallback's best model (when it evaluated)
    rl_model_<k>_steps.zip  checkpoints (with --save-freq)
    <env name>/args.yml     the command-line arguments: algo, env, env_kwargs, ...
    <env name>/config.yml   the hyperparameters as used (normalize, frame_stack, ...)
    <env name>/vecnormalize.pkl   the normalisation statistics (when it normalised)

Both YAML files are ``yaml.dump``-ed ``OrderedDict`` objects; :func:`read_zoo_yaml` reads that tag
(and nothing else executable). :func:`find_zoo_run` accepts the folder (final model) or any model
zip inside it; :func:`detect_algo` names the algorithm of a bare model zip from its policy class.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from train.common import from_zoo_algo

ARGS = "args.yml"
CONFIG = "config.yml"
VECNORM = "vecnormalize.pkl"

# Module of the saved policy class -> algorithm (ActorCriticPolicy is PPO's and A2C's).
_POLICY_MODULES = {
    "stable_baselines3.sac.policies": "sac",
    "stable_baselines3.td3.policies": "td3",
    "sb3_contrib.tqc.policies": "tqc",
    "sb3_contrib.crossq.policies": "crossq",
    "sb3_contrib.common.recurrent.policies": "recurrent_ppo",
}


class _ZooLoader(yaml.SafeLoader):
    """``SafeLoader`` plus the ``OrderedDict`` tag of the zoo's saved YAML (as a plain dict)."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
    (pairs,) = loader.construct_sequence(node, deep=True)
    return {k: v for k, v in pairs}


_ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)


def read_zoo_yaml(path: Path) -> dict[str, Any]:
    """A zoo ``args.yml`` / ``config.yml`` as a dict (ValueError naming the file if unreadable)."""
    try:
        data = yaml.load(path.read_text(), Loader=_ZooLoader)  # noqa: S506 (a SafeLoader subclass)
    except (OSError, yaml.YAMLError, ValueError, TypeError) as e:
        raise ValueError(f"{path} is corrupt (not an rl-baselines3-zoo YAML file): "
                         f"{str(e).splitlines()[0] if str(e) else type(e).__name__}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path} is corrupt: expected a mapping")
    return data


@dataclass(frozen=True)
class ZooRun:
    """The files of one zoo-trained agent and its settings in the project's ``config.yml`` terms.

    Attributes:
        model: the model zip.
        vecnormalize: ``<env name>/vecnormalize.pkl``, or ``None`` if the run did not normalise.
        config: ``{"algo", "env", "env_kwargs", "normalize", "hyperparams", "source"}``.
    """

    model: Path
    vecnormalize: Path | None
    config: dict[str, Any]


def _params_dir(folder: Path) -> Path | None:
    subs = sorted(d for d in folder.iterdir() if d.is_dir() and (d / ARGS).is_file())
    if len(subs) > 1:
        raise ValueError(f"{folder} holds several rl-baselines3-zoo runs ({[d.name for d in subs]}); "
                         "give the model zip")
    return subs[0] if subs else None


def is_zoo_run(path: str | Path) -> bool:
    """Whether ``path`` is a zoo run folder, or a model zip inside one."""
    p = Path(path)
    folder = p.parent if p.is_file() else p
    return folder.is_dir() and any(d.is_dir() and (d / ARGS).is_file() for d in folder.iterdir())


def find_zoo_run(path: str | Path) -> ZooRun:
    """The zoo run of ``path``: a run folder (its final ``<env name>.zip``) or a zip inside it.

    Raises:
        ValueError: not a zoo run, the model is missing, or the run stacked frames (its
            observations are not the env's).
    """
    p = Path(path)
    folder = p.parent if p.is_file() else p
    params = _params_dir(folder) if folder.is_dir() else None
    if params is None:
        raise ValueError(f"{p} is not an rl-baselines3-zoo run folder (no <env>/{ARGS} inside)")
    model = p if p.is_file() else folder / f"{params.name}.zip"
    if not model.is_file():
        raise ValueError(f"{model} does not exist (the zoo run saved no final model; give best_model.zip "
                         "or a checkpoint zip)")
    args = read_zoo_yaml(params / ARGS)
    hyper = read_zoo_yaml(params / CONFIG) if (params / CONFIG).is_file() else {}
    if hyper.get("frame_stack"):
        raise ValueError(f"{params / CONFIG}: frame_stack={hyper['frame_stack']} runs see stacked "
                         "observations; evaluate them with rl_zoo3.enjoy")
    if not isinstance(args.get("algo"), str) or not isinstance(args.get("env"), str):
        raise ValueError(f"{params / ARGS} is corrupt: missing 'algo' or 'env'")
    vn = params / VECNORM
    env_kwargs = args.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{params / ARGS} is corrupt: 'env_kwargs' must be a mapping")
    cfg = {"algo": from_zoo_algo(args["algo"]), "env": args["env"].split(":")[-1], "env_kwargs": env_kwargs,
           "normalize": vn.is_file(), "hyperparams": hyper, "source": "rl_zoo3"}
    return ZooRun(model, vn if vn.is_file() else None, cfg)


def detect_algo(model_zip: str | Path) -> str:
    """The algorithm (one of ``train.common.ALGOS``) of an SB3 model zip, from its saved policy class."""
    path = Path(model_zip)
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
        module = data["policy_class"]["__module__"]
    except (zipfile.BadZipFile, KeyError, TypeError, ValueError, OSError):
        raise ValueError(f"{path} is corrupt: not an SB3 model zip (no readable 'data' entry)") from None
    if module in _POLICY_MODULES:
        return _POLICY_MODULES[module]
    if module == "stable_baselines3.common.policies":
        return "ppo" if "clip_range" in data else "a2c"
    raise ValueError(f"{path}: unsupported policy class from {module!r}")
