"""Train a waypoint policy with Stable-Baselines3 on the project's batched vector env.

Usage::

    python -m train.train --algo ppo --env HoverChase-v0 [--env-kwargs delay=1.0 ...]
        [--timesteps N] [--n-envs K] [--seed S] [--out RUN_DIR] [--resume RUN_DIR]
        [--vec-env {native,dummy,subproc}] [--params key=value ...]

Hyperparameters come from ``train/hyperparams/<algo>.yml``, in rl-baselines3-zoo's format
(:mod:`train.hyperparams`; ``--params`` and the ``--timesteps`` / ``--n-envs`` flags override
them), and are checked against the algorithm (:mod:`train.hp_check`) before anything is
created. Algorithms: :data:`train.common.ALGOS` (SB3's and sb3-contrib's). The run folder layout
is in :mod:`train.rundir`. Ctrl-C saves the model, the normalisation statistics (and the replay
buffer) and exits with status 130 (so do ``kill -INT`` and ``kill -TERM``, also of a background
job); ``--resume RUN_DIR`` continues to the target timesteps. Interrupted during set-up (before
the first timestep), a new run's folder is removed and a resumed one is left resumable.

An exported agent (``train.export``, e.g. ``train/pretrained/<id>``) or a run's ``best/`` is not
a run: ``--resume`` refuses it; ``--init-from DIR --timesteps N [--out NEW_DIR]`` fine-tunes
from its weights and normalisation statistics into a new run, with its algorithm, env kwargs
and hyperparameters (``--env-kwargs`` / ``--params`` override all but the network).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from baselines.cli import (
    ArgumentParser,
    check_output_dir,
    make_output_dir,
    nonnegative_int,
    one_line_errors,
    positive_int,
)
from train import rundir
from train.common import (
    ALGOS,
    OFF_POLICY,
    PARAMS_ENTRY,
    airframe_of,
    algo_class,
    check_env_kwargs,
    eval_seeds,
    parse_env_kwargs,
    resolve_env_id,
    training_seeds,
)
from train.hp_check import check_counts, check_hyperparams
from train.hyperparams import (
    build_algo_kwargs,
    build_callbacks,
    json_safe,
    load_hyperparams,
    normalize_kwargs,
    yaml_env_kwargs,
)
from train.residual import KEY as RESIDUAL
from train.residual import ResidualVecEnv, parse_residual, scale_vector
from train.vec_adapter import mix_groups
from train.warmup import KEY as WARMUP
from train.warmup import CriticWarmup, parse_warmup

EXIT_INTERRUPTED = 130
DEFAULTS = {"eval_freq": 50_000, "eval_episodes": 20, "checkpoint_freq": 250_000}


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="python -m train.train", description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=ALGOS, help="algorithm (required unless --resume)")
    p.add_argument("--env", help="HoverChase-v0 or FixedWingChase-v0 (required unless --resume)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env config fields, e.g. delay=1.0 fov_gated=true")
    p.add_argument("--timesteps", type=positive_int, help="total timesteps (default: the YAML's n_timesteps)")
    p.add_argument("--n-envs", type=positive_int, help="parallel sub-envs (default: the YAML's n_envs)")
    p.add_argument("--seed", type=nonnegative_int, default=0,
                   help="training seed S: sub-env i gets S+i (default 0)")
    p.add_argument("--out", help="run folder (default runs/<algo>_<env>_<seed>_<timestamp>)")
    p.add_argument("--resume", metavar="RUN_DIR", help="continue a run (timesteps, normalisation, buffer)")
    p.add_argument("--init-from", metavar="EXPORT_DIR",
                   help="fine-tune from an exported agent (or a run's best/) into a new run folder; "
                        "needs --timesteps")
    p.add_argument("--vec-env", choices=("native", "dummy", "subproc"), default="native",
                   help="native batched adapter (default) or SB3's DummyVecEnv/SubprocVecEnv")
    p.add_argument("--params", nargs="*", default=[], metavar="KEY=VALUE",
                   help="hyperparameter overrides (YAML values), e.g. n_steps=64 "
                        "'policy_kwargs={net_arch: [32]}'")
    p.add_argument("--hyperparams", metavar="YML",
                   help="hyperparameter file (default train/hyperparams/<algo>.yml)")
    p.add_argument("--eval-freq", type=nonnegative_int,
                   help=f"evaluate every this many timesteps (0: never; default "
                   f"{DEFAULTS['eval_freq']}, or the resumed run's)")
    p.add_argument("--eval-episodes", type=positive_int,
                   help=f"episodes per evaluation, seeds 10000+j (default "
                   f"{DEFAULTS['eval_episodes']}; fixed for a resumed run)")
    p.add_argument("--checkpoint-freq", type=nonnegative_int,
                   help=f"checkpoint every this many timesteps (default "
                   f"{DEFAULTS['checkpoint_freq']}, or the resumed run's)")
    p.add_argument("--threads", type=positive_int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--no-progress-bar", action="store_true", help="disable SB3's progress bar")
    p.add_argument("--verbose", type=int, choices=(0, 1, 2), default=0, help="SB3 verbosity")
    return p


# --------------------------------------------------------------------------- setup
def _resolve_settings(args: argparse.Namespace) -> dict[str, Any]:
    """Everything that defines the run, from the CLI (fresh) or config.yml (resume)."""
    if args.resume and args.init_from:
        raise ValueError("--resume and --init-from exclude each other: --resume continues a run in "
                         "place, --init-from starts a new run from an exported agent")
    if args.resume:
        cfg = rundir.read_config(args.resume)
        marker = rundir.snapshot_marker(cfg)
        if marker is not None:
            raise ValueError(f"{args.resume} is an exported or selected model (its config.yml has "
                             f"{marker!r}), not a resumable run; fine-tune from it into a new folder "
                             f"with --init-from {args.resume} --timesteps N --out NEW_DIR")
        for flag, key in (("algo", "algo"), ("env", "env")):
            given = getattr(args, flag)
            if given is not None and (resolve_env_id(given)[0] if flag == "env" else given) != cfg[key]:
                raise ValueError(f"--{flag} {given} does not match the resumed run's {key} {cfg[key]}")
        if args.env_kwargs or args.params or args.n_envs is not None or args.hyperparams or (
                args.eval_episodes is not None and args.eval_episodes != cfg.get("eval_episodes")):
            raise ValueError("--resume takes its env kwargs, hyperparameters and eval seeds from the run's "
                             "config.yml; only --timesteps, --eval-freq and --checkpoint-freq may change")
        s = {k: cfg[k] for k in ("algo", "env", "seed", "hyperparams", "n_envs", "eval_episodes")}
        s["mix"] = s["hyperparams"].get("env_mix")
        for k in ("eval_freq", "checkpoint_freq"):
            given = getattr(args, k)
            s[k] = int(given if given is not None else cfg.get(k, DEFAULTS[k]))
        s["env_kwargs"] = dict(cfg.get("env_kwargs") or {})
        s["n_timesteps"] = int(args.timesteps if args.timesteps is not None else cfg["n_timesteps"])
        s["run_dir"] = Path(args.resume)
        s["block"] = int(cfg.get("resumes", 0)) + 1
        s["config"] = cfg
        s["init_from"] = cfg.get("init_from")
        done = int(cfg.get("timesteps_done", 0))
        if done >= s["n_timesteps"]:
            raise ValueError(f"{args.resume} already trained {done} >= {s['n_timesteps']} timesteps; "
                             "pass a larger --timesteps to continue")
        return s
    if args.init_from:
        algo, full, env_kwargs, hp = _init_from_settings(args)
    else:
        if args.algo is None or args.env is None:
            raise ValueError("--algo and --env are required (or --resume RUN_DIR, or --init-from DIR)")
        algo = args.algo
        full, short = resolve_env_id(args.env)
        cli_env_kwargs = parse_env_kwargs(args.env_kwargs)
        hp = load_hyperparams(algo, full, args.hyperparams)
        hp.update(parse_env_kwargs(args.params, PARAMS_ENTRY))
        env_kwargs = {**yaml_env_kwargs(hp), **cli_env_kwargs}  # the command line wins over the file
        check_env_kwargs(full, env_kwargs)
    short = resolve_env_id(full)[1]
    # The file's and --params' values are checked even where a flag replaces them: a typo there
    # would otherwise surface only in a later run without the flag.
    check_counts(hp)
    if args.n_envs is not None:
        hp["n_envs"] = args.n_envs
    if args.timesteps is not None:
        hp["n_timesteps"] = args.timesteps
    if "n_timesteps" not in hp:
        raise ValueError("no n_timesteps in the hyperparameters: pass --timesteps N")
    n_envs = hp.get("n_envs", 1)
    freqs = {k: int(getattr(args, k) if getattr(args, k) is not None else v) for k, v in DEFAULTS.items()}
    if freqs["eval_episodes"] < 1:
        raise ValueError(f"invalid --eval-episodes={freqs['eval_episodes']}: must be >= 1")
    check_hyperparams(algo, hp)  # validate early, before a folder is created
    build_algo_kwargs(hp)
    normalize_kwargs(hp)
    build_callbacks(hp)
    res = parse_residual(hp.get(RESIDUAL))
    parse_warmup(hp.get(WARMUP), algo, hp["n_timesteps"])
    groups = mix_groups(env_kwargs, hp.get("env_mix"))
    from uav_chase_env.core.camera import ACTION_SIZES

    for g in groups:
        cfg = check_env_kwargs(full, g)
        if res is not None:  # a per-entry scale fits the env's action
            scale_vector(res["scale"], ACTION_SIZES[cfg.camera])
    if len(groups) > min(n_envs, freqs["eval_episodes"]):
        raise ValueError(f"env_mix has {len(groups)} settings: use at least as many --n-envs and "
                         "--eval-episodes, or train on one setting with --params env_mix=null")
    if len(groups) > 1 and args.vec_env != "native":
        raise ValueError("env_mix needs --vec-env native")
    training_seeds(args.seed, n_envs)
    run_dir = Path(args.out) if args.out else rundir.default_run_dir(algo, short, args.seed)
    check_output_dir(run_dir, "--out")
    if (run_dir / rundir.MODEL).exists() or (run_dir / rundir.CONFIG).exists():
        if (run_dir / rundir.CONFIG).is_file() and _is_snapshot(run_dir):
            raise ValueError(f"{run_dir} holds an exported or selected model, never written into: "
                             "pick a new --out")
        raise ValueError(f"{run_dir} already holds a run; use --resume {run_dir} or another --out")
    return {"algo": algo, "env": full, "env_kwargs": env_kwargs, "seed": args.seed,
            "hyperparams": json_safe(hp), "n_envs": n_envs, "mix": hp.get("env_mix"),
            "n_timesteps": hp["n_timesteps"], "init_from": args.init_from,
            **freqs, "run_dir": run_dir, "block": 0, "config": None}


def _is_snapshot(folder: Path) -> bool:
    try:
        return rundir.snapshot_marker(rundir.read_config(folder)) is not None
    except ValueError:
        return False


def _init_from_settings(args: argparse.Namespace) -> tuple[str, str, dict[str, Any], dict[str, Any]]:
    """``(algo, env id, env kwargs, hyperparameters)`` of a run fine-tuned from ``--init-from``.

    The source's own settings, with ``--env-kwargs`` / ``--params`` on top; the network
    (``policy``, ``policy_kwargs``) is the source's, and the model must fit the new env.
    """
    from train.agent import load_run

    src = Path(args.init_from)
    policy = load_run(src)  # every file present and loadable (ValueError naming it otherwise)
    cfg = policy.config
    for flag, key in (("algo", "algo"), ("env", "env")):
        given = getattr(args, flag)
        if given is not None and (resolve_env_id(given)[0] if flag == "env" else given) != cfg[key]:
            raise ValueError(f"--{flag} {given} does not match --init-from's {key} {cfg[key]}")
    if args.timesteps is None:
        raise ValueError("--init-from needs --timesteps (the fine-tuning budget; the source's own "
                         f"target was {cfg.get('n_timesteps')})")
    if args.hyperparams:
        raise ValueError("--init-from takes the source's hyperparameters: use --params to change some")
    overrides = parse_env_kwargs(args.params, PARAMS_ENTRY)
    fixed = sorted({"policy", "policy_kwargs"} & set(overrides))
    if fixed:
        raise ValueError(f"--init-from keeps the source's network: drop {', '.join(fixed)} from --params")
    full = resolve_env_id(cfg["env"])[0]
    env_kwargs = dict(cfg.get("env_kwargs") or {})
    env_kwargs.update(parse_env_kwargs(args.env_kwargs))
    check_env_kwargs(full, env_kwargs)
    from uav_chase_env.config import ChaseConfig
    from uav_chase_env.core.observation import obs_size

    env_cfg = ChaseConfig.from_kwargs(airframe_of(full), **env_kwargs)
    dim = obs_size(env_cfg.history_len, env_cfg.camera)
    if dim != policy.obs_dim:
        raise ValueError(f"--init-from {src}: its model takes {policy.obs_dim}-dim observations, the env "
                         f"kwargs give {dim} (history_len and camera must stay those of the source)")
    hp = dict(cfg.get("hyperparams") or {})
    hp.update(overrides)
    return cfg["algo"], full, env_kwargs, hp


def _make_envs(s: dict[str, Any], vec_kind: str):
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from train.vec_adapter import make_vec_env

    hp = s["hyperparams"]
    seeds = training_seeds(s["seed"], s["n_envs"], s["block"])
    venv = make_vec_env(s["env"], s["n_envs"], seed=seeds, env_kwargs=s["env_kwargs"], kind=vec_kind,
                        mix=s["mix"])
    ev = make_vec_env(s["env"], s["eval_episodes"], env_kwargs=s["env_kwargs"], kind="native",
                      info_keys=("in_fov", "norm_distance"), fixed_seeds=eval_seeds(s["eval_episodes"]),
                      mix=s["mix"])
    res = parse_residual(hp.get(RESIDUAL))
    if res is not None:  # below VecNormalize: the controller sees raw observations
        venv, ev = (ResidualVecEnv(v, res["base"], res["scale"], res["observe_base"]) for v in (venv, ev))
    venv, ev = VecMonitor(venv), VecMonitor(ev)
    nk = normalize_kwargs(hp)
    if nk is not None:
        nk.setdefault("gamma", hp.get("gamma", 0.99))
        # Statistics carried over: the run's own (resume) or the fine-tuned source's.
        source = s["run_dir"] if s["block"] > 0 else s.get("init_from")
        if source is not None:
            vn_path = Path(source) / rundir.VECNORM
            if not vn_path.is_file():
                raise ValueError(f"{vn_path} does not exist: cannot carry over the normalisation statistics")
            venv = VecNormalize.load(str(vn_path), venv)
            venv.training = True
        else:
            venv = VecNormalize(venv, **nk)
        ev = VecNormalize(ev, training=False, norm_obs=nk.get("norm_obs", True), norm_reward=False,
                          clip_obs=nk.get("clip_obs", 10.0))
    return venv, ev, seeds


def _load_history(run_dir: Path) -> dict[str, np.ndarray] | None:
    path = run_dir / rundir.EVALUATIONS
    if not path.is_file():
        return None
    with np.load(path) as data:
        return {k: data[k] for k in ("timesteps", "results", "ep_lengths")}


# --------------------------------------------------------------------------- saving
class _Saver:
    """Writes model.zip / vecnormalize.pkl / replay buffer / config.yml of a run folder."""

    def __init__(self, s: dict[str, Any], model, venv, seeds: list[int], t_start: float) -> None:
        self.s, self.model, self.venv, self.t_start = s, model, venv, t_start
        prev = s["config"] or {}
        self.wall_before = float(prev.get("wall_seconds", 0.0))
        self.history = list(prev.get("history", []))
        self.history.append({"block": s["block"], "training_seeds": [seeds[0], seeds[-1]],
                             "started": time.strftime("%Y-%m-%dT%H:%M:%S")})

    def config(self, interrupted: bool, extra: dict[str, Any] | None = None) -> dict[str, Any]:
        s = self.s
        wall = self.wall_before + (time.perf_counter() - self.t_start)
        cfg = {
            "algo": s["algo"], "env": s["env"], "env_kwargs": s["env_kwargs"], "seed": s["seed"],
            "n_envs": s["n_envs"], "n_timesteps": s["n_timesteps"],
            "timesteps_done": int(self.model.num_timesteps), "wall_seconds": round(wall, 1),
            "interrupted": bool(interrupted), "resumes": s["block"],
            "normalize": normalize_kwargs(s["hyperparams"]) is not None,
            "eval_episodes": s["eval_episodes"], "eval_freq": s["eval_freq"],
            "checkpoint_freq": s["checkpoint_freq"],
            "eval_seeds": [eval_seeds(1)[0], eval_seeds(s["eval_episodes"])[-1]],
            "hyperparams": s["hyperparams"], "history": self.history, "versions": rundir.versions(),
        }
        if s.get("init_from"):
            cfg["init_from"] = str(s["init_from"])
        cfg.update(extra or {})
        return cfg

    def save(self, folder: Path, interrupted: bool = False, extra: dict[str, Any] | None = None,
             replay: bool = True) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.model.save(folder / rundir.MODEL)
        vn = self.model.get_vec_normalize_env()
        if vn is not None:
            vn.save(str(folder / rundir.VECNORM))
        if replay and self.s["algo"] in OFF_POLICY:
            self.model.save_replay_buffer(folder / rundir.REPLAY)
        rundir.write_yaml(folder / rundir.CONFIG, self.config(interrupted, extra))

    def save_best(self, folder: Path, extra: dict[str, Any]) -> None:
        self.save(folder, extra=extra, replay=False)


# --------------------------------------------------------------------------- main loop
def run_training(args: argparse.Namespace, argv: Sequence[str],
                 callbacks: Sequence[Any] = ()) -> tuple[Path, bool]:
    """Train (or resume) as the parsed ``args`` say. Returns ``(run_dir, interrupted)``."""
    import torch

    torch.set_num_threads(args.threads)
    # From here on SIGINT/SIGTERM raise KeyboardInterrupt: during set-up that removes a new run's
    # folder (a resumed one stays resumable), during `learn` it saves the run.
    previous = _graceful_signals()
    try:
        s = _resolve_settings(args)
        run_dir: Path = s["run_dir"]
        before = set(run_dir.iterdir()) if run_dir.is_dir() else None
        try:
            setup = _set_up(s, args, argv, callbacks)
        except BaseException as e:
            if s["block"] == 0:
                _remove_new(run_dir, before)
            if not isinstance(e, KeyboardInterrupt):
                raise
            where = (f"removed the new run folder {run_dir}" if s["block"] == 0 else
                     f"{run_dir} is still resumable (python -m train.train --resume {run_dir})")
            print(f"interrupted during set-up: {where}", file=sys.stderr)
            _restore_signals(previous)
            return run_dir, True
    except BaseException:
        _restore_signals(previous)
        raise
    return _learn_and_save(s, args, *setup, previous)


def _remove_new(run_dir: Path, before: set[Path] | None) -> None:
    """Remove what a new run's set-up wrote into ``run_dir`` (all of it if it created it)."""
    import shutil

    if before is None:
        shutil.rmtree(run_dir, ignore_errors=True)
        return
    for path in set(run_dir.iterdir()) - before if run_dir.is_dir() else ():
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


def _set_up(s: dict[str, Any], args: argparse.Namespace, argv: Sequence[str], callbacks: Sequence[Any]):
    """The run folder, envs, model and callbacks: everything before the first timestep."""
    from stable_baselines3.common.callbacks import CheckpointCallback

    from train.callbacks import ChaseEvalCallback, SaveBestCallback
    from train.evaluation import eval_settings, paper_reference

    run_dir: Path = s["run_dir"]
    hp, algo = s["hyperparams"], s["algo"]
    cls = algo_class(algo)
    make_output_dir(run_dir, "--out")
    rundir.append_command(run_dir, ["python", "-m", "train.train", *argv])
    venv, eval_env, seeds = _make_envs(s, args.vec_env)
    t_start = time.perf_counter()

    if s["block"] == 0:
        kwargs = build_algo_kwargs(hp)
        model = cls(hp.get("policy", "MlpPolicy"), venv, seed=s["seed"], device="cpu", verbose=args.verbose,
                    tensorboard_log=str(run_dir / rundir.TENSORBOARD), **kwargs)
        if s.get("init_from"):
            _load_weights(model, Path(s["init_from"]))
        venv.seed(seeds[0])  # sub-env i: seed + i (the constructor seeded the same way)
    else:
        model = _load_for_resume(cls, run_dir, venv, algo, args.verbose)
        model.env.seed(seeds[0])

    ref_path = run_dir / rundir.REFERENCE
    if ref_path.is_file():
        import json

        reference = json.loads(ref_path.read_text())
    else:
        reference = paper_reference(s["env"], eval_settings(s["env_kwargs"], s["mix"], s["eval_episodes"]))
        if reference is not None:
            rundir.write_json(ref_path, reference)

    saver = _Saver(s, model, venv, seeds, t_start)
    n = s["n_envs"]
    cbs: list[Any] = []
    if s["checkpoint_freq"] > 0:
        cbs.append(CheckpointCallback(max(s["checkpoint_freq"] // n, 1), str(run_dir / rundir.CHECKPOINTS),
                                      name_prefix="model", save_replay_buffer=algo in OFF_POLICY,
                                      save_vecnormalize=True))
    if s["eval_freq"] > 0:
        prev = s["config"] or {}
        cbs.append(ChaseEvalCallback(
            eval_env, n_eval_episodes=s["eval_episodes"], eval_freq=max(s["eval_freq"] // n, 1),
            log_path=str(run_dir), deterministic=True, verbose=args.verbose, warn=False,
            callback_on_new_best=SaveBestCallback(run_dir / rundir.BEST, saver.save_best),
            reference=reference, history=_load_history(run_dir),
            best_mean_reward=float(prev.get("best_mean_reward", -np.inf) or -np.inf),
        ))
    warmup = parse_warmup(hp.get(WARMUP), algo)
    if warmup:
        cbs.append(CriticWarmup(warmup, verbose=args.verbose))
    cbs.extend(build_callbacks(hp))  # the file's `callback` entries (zoo format)
    cbs.extend(callbacks)
    # The last step of set-up: from here on the folder is a resumable run (until proven done).
    rundir.write_yaml(run_dir / rundir.CONFIG, saver.config(interrupted=True))
    return model, venv, eval_env, saver, cbs, reference


def _learn_and_save(s: dict[str, Any], args: argparse.Namespace, model, venv, eval_env, saver, cbs,
                    reference: dict[str, Any] | None, previous: dict[int, Any]) -> tuple[Path, bool]:
    """Train for the remaining timesteps, save the run, evaluate it (unless interrupted)."""
    from train.callbacks import ChaseEvalCallback

    run_dir: Path = s["run_dir"]
    remaining = s["n_timesteps"] - model.num_timesteps
    interrupted = False
    try:
        model.learn(total_timesteps=remaining, callback=cbs, reset_num_timesteps=s["block"] == 0,
                    progress_bar=not args.no_progress_bar, tb_log_name="run")
    except KeyboardInterrupt:
        interrupted = True
    finally:
        _restore_signals(previous)  # a signal while saving must not leave half a model.zip
    extra = {}
    for cb in cbs:
        if isinstance(cb, ChaseEvalCallback) and np.isfinite(cb.best_mean_reward):
            extra["best_mean_reward"] = float(cb.best_mean_reward)
    saver.save(run_dir, interrupted=interrupted, extra=extra)
    if interrupted:
        print(f"interrupted at {model.num_timesteps} timesteps: saved {run_dir / rundir.MODEL} "
              f"(resume with: python -m train.train --resume {run_dir})", file=sys.stderr)
    else:
        _final_eval(run_dir, s, reference)
    venv.close()
    eval_env.close()
    return run_dir, interrupted


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def _graceful_signals() -> dict[int, Any]:
    """Make SIGINT and SIGTERM interrupt training (so the run is saved), even in a background job.

    A shell starts background jobs with SIGINT ignored, and Python then never raises
    KeyboardInterrupt; ``kill -INT`` / ``kill -TERM`` of a training job must still save it.
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, _raise_interrupt)
    return previous


def _restore_signals(previous: dict[int, Any]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def _load_weights(model, source: Path) -> None:
    """Start ``model`` from the weights (and optimiser state) of ``source/model.zip``."""
    try:
        model.set_parameters(str(source / rundir.MODEL), exact_match=True, device="cpu")
    except (RuntimeError, ValueError, KeyError) as e:  # torch reports a shape mismatch as RuntimeError
        raise ValueError(f"--init-from {source}: its model does not fit this run's network: "
                         f"{str(e).splitlines()[0]}") from None


def _load_for_resume(cls, run_dir: Path, venv, algo: str, verbose: int):
    from train.agent import _load_model

    model_path = run_dir / rundir.MODEL
    if not model_path.is_file():
        raise ValueError(f"{model_path} does not exist: nothing to resume")
    _load_model(model_path, algo)  # clear error on a corrupt file
    model = cls.load(model_path, env=venv, device="cpu", verbose=verbose,
                     tensorboard_log=str(run_dir / rundir.TENSORBOARD))
    if algo in OFF_POLICY:
        rb = run_dir / rundir.REPLAY
        if not rb.is_file():
            raise ValueError(f"{rb} does not exist: cannot resume the replay buffer")
        model.load_replay_buffer(rb)
    return model


def _final_eval(run_dir: Path, s: dict[str, Any], reference: dict[str, Any] | None) -> None:
    """``eval.json``: the final model (and the paper controller) on the eval seeds.

    The top level is ``baselines.evaluate``'s structure for the first setting; ``settings``
    lists every setting of an ``env_mix``.
    """
    from train.agent import load_run
    from train.evaluation import eval_settings, evaluate_on_seeds, evaluate_with_baselines

    settings = []
    for kw, seeds in eval_settings(s["env_kwargs"], s["mix"], s["eval_episodes"]):
        res = None
        try:
            res = evaluate_with_baselines(s["env"], [str(run_dir), "paper"], seeds, kw)
        except Exception as e:  # keep the trained model even if the paper controller cannot fly it
            print(f"warning: the comparison with the paper controller failed ({e}); the agent alone",
                  file=sys.stderr)
        if res is None:
            pol = load_run(run_dir)
            res = {"env": s["env"], "env_kwargs": kw, "seeds": seeds,
                   "policies": {str(run_dir): evaluate_on_seeds(pol, s["env"], kw, seeds)}}
        settings.append(res)
    res = dict(settings[0])
    if len(settings) > 1:
        res["settings"] = settings
    res["reference"] = reference
    res["timesteps"] = int(yaml.safe_load((run_dir / rundir.CONFIG).read_text())["timesteps_done"])
    rundir.write_json(run_dir / rundir.EVAL, res)


def main(argv: Sequence[str] | None = None, callbacks: Sequence[Any] = ()) -> int:
    """CLI entry point; ``callbacks`` are extra SB3 callbacks (tests use one to simulate Ctrl-C)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)

    def body() -> int:
        # A KeyboardInterrupt reaching one_line_errors came before the run folder was chosen:
        # nothing to save or remove (status 130 as well).
        run_dir, interrupted = run_training(args, argv, callbacks)
        if interrupted:
            return EXIT_INTERRUPTED
        print(f"run saved in {run_dir}")
        return 0

    return one_line_errors(body, (ValueError, OSError))


if __name__ == "__main__":
    sys.exit(main())
