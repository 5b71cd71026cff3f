"""A trained agent as an SB3-style policy on raw observations: :func:`load_run`, :func:`load_agent`.

``baselines.evaluate`` and ``train.enjoy`` pass run folders (``RUN_DIR``, ``train/pretrained/<id>``,
an rl-baselines3-zoo ``logs/<algo>/<env>_<N>/``) or a bare ``model.zip`` here, so learned agents are
evaluated with exactly the seeds and metrics of the classical controllers. Recurrent policies
(``recurrent_ppo``) carry their LSTM state through ``predict(obs, state, episode_start)``.
"""

from __future__ import annotations

import pickle
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from train import rundir
from train.common import RECURRENT, algo_class, resolve_env_id
from uav_chase_env import ENV_IDS


class LearnedPolicy:
    """A trained SB3 model plus its frozen observation normalisation.

    ``predict`` takes raw observations ``(D,)`` or ``(N, D)`` (as the env returns them),
    normalises them with the statistics saved at training time (never updated here), and
    returns the model's action ``(3,)`` / ``(N, 3)`` in ``[-1, 1]``.

    Attributes:
        model: the SB3 / sb3-contrib algorithm (one of ``train.common.ALGOS``).
        config: the run's ``config.yml`` (for other sources, its ``algo``, ``env``, ``env_kwargs``,
            ``normalize`` and ``source``).
        run_dir: the folder (or model zip) it was loaded from.
        recurrent: whether ``predict`` carries a state (pass it back, with ``episode_start``).
        name: ``"<algo>:<folder name>"``, for tables.
    """

    def __init__(self, model, config: dict[str, Any], run_dir: Path, obs_rms=None,
                 clip_obs: float = 10.0, epsilon: float = 1e-8) -> None:
        self.model = model
        self.config = config
        self.run_dir = Path(run_dir)
        self.name = f"{config['algo']}:{self.run_dir.name}"
        self.obs_dim = int(np.prod(model.observation_space.shape))
        self.recurrent = config["algo"] in RECURRENT
        if obs_rms is not None:
            self._mean = np.asarray(obs_rms.mean, dtype=np.float64)
            self._scale = 1.0 / np.sqrt(np.asarray(obs_rms.var, dtype=np.float64) + epsilon)
        else:
            self._mean = None
            self._scale = None
        self._clip = float(clip_obs)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the network saw them in training (float32)."""
        if self._mean is None:
            return obs.astype(np.float32)
        return np.clip((obs - self._mean) * self._scale, -self._clip, self._clip).astype(np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        """SB3-style ``(action, state)`` for raw single ``(D,)`` or batched ``(N, D)`` observations."""
        x = np.asarray(obs, dtype=np.float64)
        if x.ndim not in (1, 2) or x.shape[-1] != self.obs_dim:
            raise ValueError(
                f"observation shape {x.shape} does not fit this policy (expects ({self.obs_dim},) "
                f"or (N, {self.obs_dim})); was it trained with other env kwargs?"
            )
        if not np.isfinite(x).all():  # (the network would pass it on, and torch fail unreadably)
            raise ValueError("observation contains NaN or inf")
        action, state = self.model.predict(self.normalize(x), state=state, episode_start=episode_start,
                                           deterministic=deterministic)
        return np.clip(action, -1.0, 1.0).astype(np.float32), state

    def __repr__(self) -> str:
        return f"LearnedPolicy({self.name!r}, env={self.config.get('env')!r})"


def _load_vecnormalize(path: Path):
    try:
        with open(path, "rb") as f:
            vn = pickle.load(f)
    except Exception as e:  # unpickling garbage can raise nearly anything
        if isinstance(e, (MemoryError, RecursionError)):
            raise
        raise ValueError(f"{path} is corrupt (cannot unpickle VecNormalize statistics): {e}") from None
    rms = getattr(vn, "obs_rms", None)
    if rms is None or not hasattr(rms, "mean") or not hasattr(rms, "var"):
        raise ValueError(f"{path} is corrupt: it holds no VecNormalize observation statistics")
    return vn


def _load_model(path: Path, algo: str):
    cls = algo_class(algo)
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path} is corrupt: not a zip archive (expected an SB3 {algo.upper()} model)")
    try:
        return cls.load(path, device="cpu")
    except Exception as e:  # SB3 reports a bad archive as BadZipFile, KeyError, AssertionError, ...
        if isinstance(e, (MemoryError, RecursionError)):
            raise
        raise ValueError(f"{path} is corrupt (cannot load an SB3 {algo.upper()} model): {e}") from None


def _space_dim(env) -> int | None:
    if env is None:
        return None
    space = getattr(env, "single_observation_space", None) or getattr(env, "observation_space", None)
    return None if space is None else int(space.shape[-1])


def load_run(run_dir: str | Path, env=None) -> LearnedPolicy:
    """Load a run folder (``model.zip``, ``vecnormalize.pkl``, ``config.yml``) as a policy.

    Args:
        run_dir: a run folder written by ``train.train`` (or ``train/pretrained/<id>``).
        env: optional single or vector env the policy will act in; its observation size is
            checked against the model's.

    Raises:
        ValueError: the folder or a file is missing or corrupt (the message names the file),
            or ``env`` does not match the model.
    """
    d = Path(run_dir)
    if not d.is_dir():
        raise ValueError(f"run folder {d} does not exist")
    return load_files(d / rundir.MODEL, d / rundir.VECNORM, rundir.read_config(d), d, env)


def load_files(model_path: Path, vn_path: Path, cfg: dict[str, Any], where: Path, env=None) -> LearnedPolicy:
    """A run's model and statistics files (a folder's, or one of its checkpoints) with its
    config as a policy, as :func:`load_run` returns it.

    Raises:
        ValueError: a file is missing (``vn_path`` only matters if the run normalised) or
            corrupt, or ``env`` does not match the model.
    """
    if not model_path.is_file():
        raise ValueError(f"{model_path} does not exist (the run saved no model)")
    if cfg.get("normalize", True) is False:
        vn_path = None
    elif not vn_path.is_file():
        raise ValueError(f"{vn_path} does not exist (the run was trained with VecNormalize)")
    from train.residual import wrap_loaded

    # A residual run's network only corrects a controller: the policy is the composition.
    return wrap_loaded(_policy(model_path, vn_path, cfg, where, env), env, cfg)


def load_agent(path: str | Path, env=None, env_id: str | None = None) -> LearnedPolicy:
    """Load any trained agent as a policy: a project run folder, an rl-baselines3-zoo run folder
    (``logs/<algo>/<env>_<N>/``, or a model zip inside one; :mod:`train.zoo_run`), or a bare
    SB3 ``model.zip``.

    A bare model has no normalisation statistics: it sees raw observations, and a ``warning:``
    line on stderr says so.

    Args:
        path: the folder or zip.
        env: optional env the policy will act in (observation size checked).
        env_id: the env of a bare model (it records none); ignored for folders, which record theirs.

    Raises:
        ValueError: missing or corrupt files (named), or a model that does not fit ``env``.
    """
    from train import zoo_run

    p = Path(path)
    if not p.exists():
        raise ValueError(f"{p} does not exist (expected a run folder or a model zip)")
    if p.is_dir() and (p / rundir.CONFIG).is_file() and not zoo_run.is_zoo_run(p):
        return load_run(p, env)
    if p.name == rundir.MODEL and (p.parent / rundir.CONFIG).is_file() and not zoo_run.is_zoo_run(p):
        return load_run(p.parent, env)  # a run's own model.zip: its statistics are beside it
    if zoo_run.is_zoo_run(p):
        run = zoo_run.find_zoo_run(p)
        return _policy(run.model, run.vecnormalize, run.config, p, env)
    if p.is_dir():
        raise ValueError(f"{p} is neither a train.train run ({rundir.CONFIG}) nor an rl-baselines3-zoo run")
    algo = zoo_run.detect_algo(p)
    print(f"warning: {p} is a bare model file: no VecNormalize statistics, so the model sees raw "
          "observations (right only if it was trained without normalisation)", file=sys.stderr)
    cfg = {"algo": algo, "env": resolve_env_id(env_id)[0] if env_id else None, "env_kwargs": {},
           "normalize": False, "source": "model.zip"}
    return _policy(p, None, cfg, p, env)


def _policy(model_path: Path, vn_path: Path | None, cfg: dict[str, Any], where: Path, env) -> LearnedPolicy:
    """A :class:`LearnedPolicy` from a model zip and optional statistics, checked against ``env``."""
    vn = None if vn_path is None else _load_vecnormalize(vn_path)
    model = _load_model(model_path, cfg["algo"])
    dim = int(np.prod(model.observation_space.shape))
    if vn is not None and np.shape(vn.obs_rms.mean) != (dim,):
        raise ValueError(f"{vn_path} does not match {model_path}: statistics of shape "
                         f"{np.shape(vn.obs_rms.mean)}, model observations ({dim},)")
    from train.residual import KEY, extra_obs_dim, parse_residual

    # A residual network that observes its controller sees more than the env gives.
    setting = parse_residual((cfg.get("hyperparams") or {}).get(KEY))
    env_dim = _space_dim(env)
    if env_dim is not None:
        env_dim += extra_obs_dim(setting is not None and setting["observe_base"],
                                 int(np.prod(model.action_space.shape)))
    if env_dim is not None and env_dim != dim:
        raise ValueError(f"{where}: the model expects {dim}-dim observations but the env gives {env_dim} "
                         f"(trained with env_kwargs {cfg.get('env_kwargs')})")
    if env is not None and cfg.get("env"):
        spec = getattr(getattr(env, "unwrapped", env), "spec", None) or getattr(env, "spec", None)
        if spec is not None and getattr(spec, "id", None):
            try:
                if resolve_env_id(spec.id)[0] != resolve_env_id(cfg["env"])[0]:
                    import warnings

                    warnings.warn(f"{where} was trained on {cfg['env']} but is run on {spec.id}",
                                  stacklevel=3)
            except ValueError:
                pass
    return LearnedPolicy(model, cfg, where, None if vn is None else vn.obs_rms,
                         getattr(vn, "clip_obs", 10.0), getattr(vn, "epsilon", 1e-8))


def load_for_env(path: str | Path, env=None) -> LearnedPolicy:
    """:func:`load_agent` for the env it will act in: a bare model zip records no env, so it
    takes that env's id (the loader ``train`` registers with ``baselines.registry``)."""
    spec = getattr(getattr(env, "unwrapped", env), "spec", None) or getattr(env, "spec", None)
    env_id = getattr(spec, "id", None)
    return load_agent(path, env, env_id=env_id if env_id in ENV_IDS else None)
