"""The run folder: file names, ``config.yml`` / ``command.txt`` / JSON I/O, library versions.

Layout of ``RUN_DIR``::

    config.yml          algo, env id, env kwargs, hyperparameters, seeds, timesteps done, versions
    command.txt         the exact argv of every invocation (train, then each resume)
    model.zip           the latest model (also written on Ctrl-C)
    vecnormalize.pkl    VecNormalize statistics beside it
    replay_buffer.pkl   off-policy algorithms only (for --resume)
    reference.json      the paper controller's score on the eval seeds (reference line)
    evaluations.npz     SB3 EvalCallback's file (timesteps, results, ep_lengths)
    eval.json           the final evaluation on the eval seeds
    best/               model.zip + vecnormalize.pkl + config.yml of the best evaluation
    checkpoints/        CheckpointCallback's periodic saves
    tb/                 tensorboard logs
"""

from __future__ import annotations

import json
import platform
import shlex
import time
from pathlib import Path
from typing import Any

import yaml

CONFIG = "config.yml"
COMMAND = "command.txt"
MODEL = "model.zip"
VECNORM = "vecnormalize.pkl"
REPLAY = "replay_buffer.pkl"
REFERENCE = "reference.json"
EVALUATIONS = "evaluations.npz"
EVAL = "eval.json"
BEST = "best"
CHECKPOINTS = "checkpoints"
TENSORBOARD = "tb"


def default_run_dir(algo: str, env_short: str, seed: int, root: str | Path = "runs") -> Path:
    """``runs/<algo>_<env>_<seed>_<timestamp>``."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path(root) / f"{algo}_{env_short}_{seed}_{stamp}"


def versions() -> dict[str, str]:
    """Versions of the libraries a run depends on."""
    import gymnasium
    import numpy
    import stable_baselines3
    import torch

    import uav_chase_env

    return {
        "python": platform.python_version(),
        "uav_chase_env": str(uav_chase_env.__version__),
        "stable_baselines3": str(stable_baselines3.__version__),
        "torch": str(torch.__version__),  # a str subclass that YAML cannot represent
        "gymnasium": str(gymnasium.__version__),
        "numpy": str(numpy.__version__),
    }


def write_yaml(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(yaml.safe_dump(data, sort_keys=False))
    tmp.replace(path)  # atomic: a Ctrl-C never leaves half a config


def read_config(run_dir: str | Path) -> dict[str, Any]:
    """``config.yml`` of a run, validated (ValueError naming the file if missing or corrupt)."""
    path = Path(run_dir) / CONFIG
    if not path.is_file():
        raise ValueError(f"{path} does not exist (not a training run folder?)")
    try:
        cfg = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as e:
        raise ValueError(f"{path} is corrupt (not valid YAML): {str(e).splitlines()[0]}") from None
    if not isinstance(cfg, dict):
        raise ValueError(f"{path} is corrupt: expected a mapping, got {type(cfg).__name__}")
    from train.common import ALGOS

    if cfg.get("algo") not in ALGOS:
        raise ValueError(f"{path} is corrupt: 'algo' must be one of {ALGOS}, got {cfg.get('algo')!r}")
    if not isinstance(cfg.get("env"), str):
        raise ValueError(f"{path} is corrupt: missing 'env'")
    if not isinstance(cfg.get("env_kwargs", {}) or {}, dict):
        raise ValueError(f"{path} is corrupt: 'env_kwargs' must be a mapping")
    return cfg


def append_command(run_dir: Path, argv: list[str]) -> None:
    with open(run_dir / COMMAND, "a") as f:
        f.write(shlex.join(argv) + "\n")


def write_json(path: Path, data: Any) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2))
    tmp.replace(path)
