"""Multi-seed training and hyperparameter search with Ray Tune (Optuna for the search).

Every trial is a normal ``train.train`` run folder (``config.yml``, ``model.zip``,
``vecnormalize.pkl``, ``eval.json``, ...) under ``out_dir/trials/<trial>/``, where ``<trial>``
is the cell id of its grid values plus its seed, e.g. ``learning_rate=0.001__seed=2``. Its
metric is read from the run's own final evaluation, ``eval.json``.

Grid keys are routed by name: an env configuration field (``delay``, ``pos_noise_var``, ...)
goes to ``--env-kwargs``, ``timesteps`` / ``n_envs`` to ``--timesteps`` / ``--n-envs``, and
anything else is a hyperparameter override for ``--params`` (validated against the algorithm's
constructor and the hyperparameter file's meta keys).

Search modes:

* ``grid`` (default): ``tune.grid_search`` over every (grid cell, seed) pair; one Tune trial per
  pair, run in parallel.
* ``optuna``: ``OptunaSearch`` (TPE, seeded) samples ``num_samples`` configurations from the
  ranges (``learning_rate=loguniform:1e-4:1e-3``, ``uniform:a:b``, ``int:a:b``, ``logint:a:b``)
  or value lists (categorical); one Tune trial per sample trains every seed in turn and reports
  the mean of ``metric`` over seeds, so Optuna optimises the seed-averaged score.

Resumability: a trial whose run folder has ``eval.json`` and a ``config.yml`` matching the
trial (algo, env, env kwargs, seed, timesteps, overridden hyperparameters, eval episodes) is not
retrained. A folder left without ``eval.json`` (an interrupted or crashed trial) is deleted and
retrained. A finished folder whose config does not match is an error (use another ``--out``):
the sweep never overwrites finished work. Optuna samples already finished
(``out_dir/samples/<sample>.json``) are given back to the new study as evaluated points, and
only the remaining samples run (with the sampler seeded ``search_seed + finished`` so the
resumed study draws new points: a study run in two invocations therefore samples differently
from one run in a single invocation, and both are reproducible).

``trials.csv`` holds one row per finished trial and seed, ``summary.csv`` the mean and sample
standard deviation over seeds of every metric, grouped by everything except the seed.
"""

from __future__ import annotations

import contextlib
import inspect
import json
import logging
import math
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from train.sweeps.common import (
    SweepOutcome,
    check_env_keys,
    config_fields,
    one_line,
    read_json,
    same_spec,
    write_failures,
    write_json,
)
from train.sweeps.grid import cell_id, cells, format_value
from train.sweeps.runtime import ray_session, require_ray
from train.sweeps.tables import (
    BETTER,
    METRICS,
    format_summary,
    seed_summary,
    summary_columns,
    write_csv,
)

TRIALS = "trials"
SAMPLES = "samples"
LOGS = "logs"
CLI_KEYS = {"timesteps": "--timesteps", "n_envs": "--n-envs"}
SEARCHES = ("grid", "optuna")


# --------------------------------------------------------------------------- routing of keys
def route(key: str) -> str:
    """Where a grid key goes: ``"env"``, ``"timesteps"``, ``"n_envs"`` or ``"hp"``."""
    if key in CLI_KEYS:
        return key
    if key in config_fields() or key == "airframe":
        return "env"
    return "hp"


def check_hyperparam_keys(algo: str, keys: Sequence[str]) -> None:
    """ValueError naming a key that is neither a constructor argument of ``algo`` nor a meta key."""
    if not keys:
        return
    from train.common import algo_class
    from train.hyperparams import META_KEYS

    params = set(inspect.signature(algo_class(algo).__init__).parameters) - {"self", "env", "seed", "device",
                                                                             "verbose", "tensorboard_log"}
    valid = params | set(META_KEYS)
    for k in keys:
        if k not in valid:
            raise ValueError(f"{k!r} is neither an env configuration field nor a {algo} hyperparameter "
                             f"(hyperparameters: {', '.join(sorted(valid))})")


def int_rule(key: str) -> tuple[str, float | None, float | None] | None:
    """The ``(kind, low, high)`` rule of an integer grid key (``timesteps``, ``n_envs``, an integer
    hyperparameter of :data:`train.hp_check.RULES`), or ``None`` for any other key."""
    if key in CLI_KEYS:
        return ("int", 1, None)
    if route(key) != "hp":
        return None
    from train.hp_check import RULES

    rule = RULES.get(key)
    return rule if rule is not None and rule[0] == "int" else None


def check_int_grid(grid: Mapping[str, Any]) -> None:
    """ValueError naming the key and value of an integer grid key whose values (or range) are not
    integers in bounds -- e.g. ``n_envs=1.5``, ``timesteps=abc``, ``n_envs=0`` -- before any trial."""
    from train.hp_check import check_value

    for key, dom in grid.items():
        rule = int_rule(key)
        if rule is None:
            continue
        if isinstance(dom, tuple):
            kind, lo, hi = dom
            if kind not in ("int", "logint"):
                raise ValueError(f"grid key {key!r}: {kind}:{lo:g}:{hi:g} is not an integer range "
                                 f"(use int:LO:HIGH or logint:LO:HIGH)")
            values = [int(lo), int(hi)]
        else:
            values = list(dom)
        for v in values:
            try:
                check_value(key, v, rule)
            except ValueError as e:
                raise ValueError(f"grid key {key!r}: {e}") from None


def _env_cells(env_grid: Mapping[str, Any], search: str) -> list[dict[str, Any]]:
    """The env values a sweep's trials can take: every cell of a grid search; for an Optuna
    search each listed value, or a range's two ends, one key at a time (what it samples lies
    between them)."""
    if search == "grid":
        return cells(env_grid)
    return [{k: v} for k, dom in env_grid.items() for v in (dom[1:] if isinstance(dom, tuple) else dom)]


def split_values(values: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """``{"env": {...}, "hp": {...}, "cli": {...}}`` of a cell's values."""
    out: dict[str, dict[str, Any]] = {"env": {}, "hp": {}, "cli": {}}
    for k, v in values.items():
        r = route(k)
        out["cli" if r in CLI_KEYS else r][k] = v
    return out


# --------------------------------------------------------------------------- trial plan
def trial_name(values: Mapping[str, Any], seed: int) -> str:
    """``<cell id of values>__seed=<seed>`` (``seed=<seed>`` without values)."""
    return f"seed={seed}" if not values else f"{cell_id(values)}__seed={seed}"


def make_trial(base: Mapping[str, Any], values: Mapping[str, Any], seed: int, out: Path) -> dict[str, Any]:
    """A trial: its name, run folder, ``train.train`` argv and the spec its folder must match."""
    parts = split_values(values)
    env_kwargs = {**base["env_kwargs"], **parts["env"]}
    params = {**base["params"], **parts["hp"]}
    timesteps = parts["cli"].get("timesteps", base["timesteps"])
    n_envs = parts["cli"].get("n_envs", base["n_envs"])
    name = trial_name(values, seed)
    run_dir = out / TRIALS / name
    argv = ["--algo", base["algo"], "--env", base["env"], "--seed", str(seed), "--out", str(run_dir),
            "--no-progress-bar", "--eval-episodes", str(base["eval_episodes"])]
    if env_kwargs:
        argv += ["--env-kwargs", *(f"{k}={json.dumps(v)}" for k, v in env_kwargs.items())]
    if params:
        argv += ["--params", *(f"{k}={json.dumps(v)}" for k, v in params.items())]
    if timesteps is not None:
        argv += ["--timesteps", str(int(timesteps))]
    if n_envs is not None:
        argv += ["--n-envs", str(int(n_envs))]
    if base.get("eval_freq") is not None:
        argv += ["--eval-freq", str(int(base["eval_freq"]))]
    spec = {"algo": base["algo"], "env": base["env"], "env_kwargs": env_kwargs, "seed": int(seed),
            "params": params, "timesteps": timesteps, "n_envs": n_envs,
            "eval_episodes": base["eval_episodes"]}
    return {"name": name, "values": dict(values), "seed": int(seed), "run_dir": str(run_dir), "argv": argv,
            "spec": spec, "log": str(out / LOGS / f"{name}.log")}


def folder_mismatch(run_dir: Path, spec: Mapping[str, Any]) -> str | None:
    """Why the run in ``run_dir`` is not the trial ``spec`` (``None`` when it is)."""
    try:
        cfg = yaml.safe_load((run_dir / "config.yml").read_text())
    except (OSError, yaml.YAMLError):
        return "config.yml is missing or unreadable"
    if not isinstance(cfg, dict):
        return "config.yml is not a mapping"
    checks = [("algo", cfg.get("algo"), spec["algo"]), ("env", cfg.get("env"), spec["env"]),
              ("env_kwargs", cfg.get("env_kwargs") or {}, spec["env_kwargs"]),
              ("seed", cfg.get("seed"), spec["seed"]), ("eval_episodes", cfg.get("eval_episodes"),
                                                         spec["eval_episodes"])]
    if spec["timesteps"] is not None:
        checks.append(("n_timesteps", cfg.get("n_timesteps"), int(spec["timesteps"])))
    if spec["n_envs"] is not None:
        checks.append(("n_envs", cfg.get("n_envs"), int(spec["n_envs"])))
    hp = cfg.get("hyperparams") or {}
    checks += [(f"hyperparams.{k}", hp.get(k), v) for k, v in spec["params"].items()]
    for what, have, want in checks:
        if not same_spec({"v": have}, {"v": want}):
            return f"{what} is {format_value(have)}, the sweep wants {format_value(want)}"
    return None


def trial_metrics(run_dir: Path) -> dict[str, Any] | None:
    """The final evaluation metrics of a finished run (``eval.json``), or ``None``."""
    data = read_json(run_dir / "eval.json")
    if not isinstance(data, dict) or not isinstance(data.get("policies"), dict):
        return None
    # eval.json may hold reference controllers beside the run (e.g. "paper"); the run's own
    # entry is the learned one ("learned:<folder>", baselines.registry.policy_label).
    pols = data["policies"]
    learned = [k for k in pols if k.startswith("learned:")]
    own = "learned:" + run_dir.name
    if own in pols:
        key = own
    elif len(learned) == 1:
        key = learned[0]
    else:
        key = next(iter(pols)) if len(pols) == 1 else None
    if key is None or not isinstance(pols[key], dict):
        return None
    m = pols[key]
    out = {k: m.get(k) for k in METRICS if k in m}
    out["timesteps"] = data.get("timesteps")
    return out


def trial_state(trial: Mapping[str, Any]) -> str:
    """``"finished"`` (skip), ``"partial"`` (delete and retrain), ``"new"``; ValueError on a clash."""
    run_dir = Path(trial["run_dir"])
    if not run_dir.exists():
        return "new"
    if not (run_dir / "eval.json").is_file():
        return "partial"
    why = folder_mismatch(run_dir, trial["spec"])
    if why is not None:
        raise ValueError(f"{run_dir} holds a finished run that is not this trial ({why}); "
                         "use another --out or remove that folder")
    return "finished" if trial_metrics(run_dir) is not None else "partial"


# --------------------------------------------------------------------------- running a trial
def run_trial(trial: Mapping[str, Any]) -> dict[str, Any]:
    """Train one trial (unless finished) and return its metrics; raises RuntimeError on failure."""
    run_dir = Path(trial["run_dir"])
    if trial_state(trial) == "finished":
        return trial_metrics(run_dir) or {}
    if run_dir.exists():
        shutil.rmtree(run_dir)  # an unfinished folder: train.train refuses to overwrite one
    log = Path(trial["log"])
    log.parent.mkdir(parents=True, exist_ok=True)
    from train.train import main as train_main

    with open(log, "w") as f, contextlib.redirect_stdout(f), contextlib.redirect_stderr(f):
        print("python -m train.train " + " ".join(trial["argv"]), flush=True)
        t0 = time.perf_counter()
        try:
            rc = train_main(list(trial["argv"]))
        except SystemExit as e:  # argparse errors
            rc = e.code if isinstance(e.code, int) else 2
        print(f"exit status {rc} after {time.perf_counter() - t0:.1f} s", flush=True)
    if rc != 0:
        lines = [ln for ln in log.read_text().splitlines() if ln.startswith("error:")]
        why = lines[-1][len("error:"):].strip() if lines else f"train.train exited with status {rc}"
        raise RuntimeError(f"{why} (log: {log})")
    metrics = trial_metrics(run_dir)
    if metrics is None:
        raise RuntimeError(f"{run_dir}/eval.json is missing or unreadable (log: {log})")
    return metrics


def _grid_trainable(config: dict[str, Any]) -> None:
    from ray import tune

    trial = config["trial"]
    metrics = run_trial(trial)
    tune.report({**{k: v for k, v in metrics.items() if v is not None}, "trial": trial["name"]})


def _optuna_trainable(config: dict[str, Any], plan: dict[str, Any]) -> None:
    from ray import tune

    values = {k: _plain(config[k]) for k in plan["keys"]}
    out = Path(plan["out"])
    sample = cell_id(values)
    rows = []
    for seed in plan["seeds"]:
        trial = make_trial(plan["base"], values, seed, out)
        rows.append(run_trial(trial))
    metric = plan["metric"]
    scores = [r[metric] for r in rows if r.get(metric) is not None]
    if len(scores) != len(rows):
        raise RuntimeError(f"sample {sample}: metric {metric!r} missing from some eval.json")
    mean = float(sum(scores) / len(scores))
    write_json(out / SAMPLES / f"{sample}.json", {"sample": sample, "values": values, "seeds": plan["seeds"],
                                                  "spec": plan["sample_spec"], metric: mean,
                                                  "finished": time.strftime("%Y-%m-%dT%H:%M:%S")})
    tune.report({metric: mean, "sample": sample})


def _plain(v: Any) -> Any:
    """numpy scalars (from Optuna) -> Python scalars, so names and JSON are stable."""
    return v.item() if hasattr(v, "item") else v


# --------------------------------------------------------------------------- the sweep
def _optuna_space(grid_items: Mapping[str, Any]):
    import optuna.distributions as od

    space = {}
    for key, dom in grid_items.items():
        if isinstance(dom, tuple):
            kind, lo, hi = dom
            if kind in ("int", "logint"):
                space[key] = od.IntDistribution(int(lo), int(hi), log=kind == "logint")
            else:
                space[key] = od.FloatDistribution(lo, hi, log=kind == "loguniform")
        else:
            space[key] = od.CategoricalDistribution(list(dom))
    return space


def run_train_sweep(
    algo: str,
    env: str,
    seeds: Sequence[int],
    out_dir: str | Path,
    grid: Mapping[str, Any] | None = None,
    timesteps: int | None = None,
    n_envs: int | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    params: Mapping[str, Any] | None = None,
    eval_episodes: int = 20,
    eval_freq: int | None = None,
    search: str = "grid",
    num_samples: int = 10,
    metric: str = "in_view_fraction",
    mode: str | None = None,
    search_seed: int = 0,
    cpus_per_trial: float = 1.0,
    max_concurrent: int | None = None,
    address: str | None = None,
    num_cpus: int | None = None,
    log: Callable[[str], None] = print,
    warn: Callable[[str], None] = print,
) -> SweepOutcome:
    """Train ``algo`` for every seed and grid cell (or Optuna sample) with Ray Tune.

    Args:
        algo: ``ppo``, ``sac`` or ``td3``.
        env: ``HoverChase-v0`` / ``FixedWingChase-v0``.
        seeds: training seeds (each trial trains with ``--seed s``).
        out_dir: the sweep folder.
        grid: key -> list of values (``grid`` and ``optuna``) or ``(kind, low, high)`` range
            (``optuna`` only); keys routed as the module docstring says.
        timesteps, n_envs: ``--timesteps`` / ``--n-envs`` of every trial (None: the YAML's).
        env_kwargs: fixed env kwargs; params: fixed hyperparameter overrides (``--params``).
        eval_episodes: episodes of each run's final evaluation (``eval.json``).
        eval_freq: ``--eval-freq`` of the runs (None: train.train's default).
        search: ``grid`` or ``optuna``; num_samples: Optuna samples in total (finished included).
        metric: the eval metric Optuna optimises (and the summary is sorted by in optuna mode).
        mode: ``max`` / ``min`` (default: the metric's better direction).
        search_seed: seed of Optuna's TPE sampler.
        cpus_per_trial: Ray CPUs reserved per Tune trial; max_concurrent: cap on parallel trials.
        address, num_cpus: where Ray runs (see :func:`train.sweeps.runtime.init_ray`).
        log, warn: progress and failure line printers.

    Returns:
        A :class:`SweepOutcome` (``ran``/``skipped``/``failed`` name trials, or samples in
        optuna mode).

    Raises:
        ValueError: bad arguments, or a finished run folder that does not match its trial.
    """
    from train.common import ALGOS, check_env_kwargs, resolve_env_id, training_seeds

    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    env_id, _ = resolve_env_id(env)
    grid = dict(grid or {})
    env_kwargs, params = dict(env_kwargs or {}), dict(params or {})
    if search not in SEARCHES:
        raise ValueError(f"unknown search {search!r}; choose one of {', '.join(SEARCHES)}")
    if not seeds:
        raise ValueError("no seeds given (--seeds 0,1,2)")
    if metric not in METRICS:
        raise ValueError(f"unknown metric {metric!r}; choose from {', '.join(METRICS)}")
    mode = mode or BETTER[metric]
    if mode not in ("max", "min"):
        raise ValueError(f"invalid mode {mode!r}: max or min")
    for name, v in (("eval_episodes", eval_episodes), ("num_samples", num_samples)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"invalid {name}={v!r}: must be an integer >= 1")
    ranges = [k for k, v in grid.items() if isinstance(v, tuple)]
    if ranges and search != "optuna":
        raise ValueError(f"grid key {ranges[0]!r} is a range: ranges need --search optuna")
    check_int_grid(grid)
    if search == "optuna" and not grid:  # (before sweep.json is written)
        raise ValueError("--search optuna needs at least one --grid key (a range or a value list)")
    # Every seed's sub-env seeds must stay training seeds for the most sub-envs any trial runs.
    most = int(n_envs or 1)
    if "n_envs" in grid:
        dom = grid["n_envs"]
        most = max(most, int(dom[2]) if isinstance(dom, tuple) else max(int(v) for v in dom))
    for seed in seeds:
        training_seeds(int(seed), most)
    for k in grid:
        if k in env_kwargs or k in params or (k == "timesteps" and timesteps is not None) or (
                k == "n_envs" and n_envs is not None):
            raise ValueError(f"{k!r} is both a grid key and a fixed setting")
    env_keys = [k for k in grid if route(k) == "env"]
    check_env_keys(env_keys + list(env_kwargs), "env kwarg")
    check_env_kwargs(env_id, env_kwargs)
    # Every cell's env configuration, as the eval sweep builds it: a bad value (delay=0.05 with
    # dt=0.1) is bad input, not trials that fail once Ray has started.
    for values in _env_cells({k: grid[k] for k in env_keys}, search):
        try:
            check_env_kwargs(env_id, {**env_kwargs, **values})
        except ValueError as e:
            raise ValueError(f"grid cell {cell_id(values)}: {e}") from None
    check_hyperparam_keys(algo, [k for k in grid if route(k) == "hp"] + list(params))
    require_ray(optuna=search == "optuna")

    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    base = {"algo": algo, "env": env_id, "env_kwargs": env_kwargs, "params": params, "timesteps": timesteps,
            "n_envs": n_envs, "eval_episodes": eval_episodes, "eval_freq": eval_freq}
    write_json(out / "sweep.json", {"kind": "train", "search": search, **base, "seeds": list(seeds),
                                    "grid": {k: list(v) for k, v in grid.items()},
                                    "metric": metric, "mode": mode, "num_samples": num_samples})
    outcome = SweepOutcome(out_dir=out)
    ray_args = {"address": address, "num_cpus": num_cpus, "cpus_per_trial": cpus_per_trial,
                "max_concurrent": max_concurrent}
    if search == "grid":
        trials = _run_grid(base, grid, seeds, out, ray_args, outcome, log, warn)
    else:
        trials = _run_optuna(base, grid, seeds, out, metric, mode, num_samples, search_seed, ray_args,
                             outcome, log, warn)
    _write_tables(trials, list(grid), out, outcome, metric, mode, search, log)
    return outcome


def _tune_dirname(trial) -> str:
    # Tune's default folder name repeats the whole config; ours is the trial (or sample) id.
    t = trial.config.get("trial")
    return f"{t['name']}_{trial.trial_id}" if isinstance(t, dict) else f"sample_{trial.trial_id}"


def _tune_run(trainable, param_space, out: Path, ray_args: Mapping[str, Any], search_alg=None,
              num_samples: int = 1, metric: str | None = None, mode: str | None = None,
              constants: Mapping[str, Any] | None = None):
    """``Tuner.fit`` on a local or joined Ray (started only now: a sweep with nothing left to do
    never starts Ray). ``constants`` go to the trainable through ``tune.with_parameters``."""
    from ray import tune

    with ray_session(ray_args["address"], ray_args["num_cpus"]), _quiet_tune():
        if constants:
            trainable = tune.with_parameters(trainable, **constants)  # ray.put: needs the session
        return _fit(trainable, param_space, out, ray_args["cpus_per_trial"], ray_args["max_concurrent"],
                    search_alg, num_samples, metric, mode)


@contextlib.contextmanager
def _quiet_tune():
    # Tune logs every failed trial's full traceback; the sweep prints one line per failure and
    # the traceback stays in the trial's error.txt under out_dir/tune/.
    logger = logging.getLogger("ray.tune")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def _fit(trainable, param_space, out, cpus_per_trial, max_concurrent, search_alg, num_samples, metric, mode):
    from ray import tune

    trainable = tune.with_resources(trainable, {"cpu": cpus_per_trial})
    tuner = tune.Tuner(
        trainable,
        param_space=param_space,
        tune_config=tune.TuneConfig(num_samples=num_samples, search_alg=search_alg, metric=metric, mode=mode,
                                    max_concurrent_trials=max_concurrent,
                                    trial_dirname_creator=_tune_dirname),
        run_config=tune.RunConfig(name=time.strftime("tune-%Y%m%d-%H%M%S"), storage_path=str(out / "tune"),
                                  verbose=0, failure_config=tune.FailureConfig(max_failures=0)),
    )
    return tuner.fit()


def _run_grid(base, grid, seeds, out, ray_args, outcome, log, warn) -> list[dict]:
    from ray import tune

    trials = [make_trial(base, values, s, out) for values in cells(grid) for s in seeds]
    names = [t["name"] for t in trials]
    if len(set(names)) != len(names):
        raise ValueError("two trials map to the same run folder; list each value once")
    todo = []
    for t in trials:
        # trial_state raises on a finished folder of another spec: before any training starts
        if trial_state(t) == "finished":
            outcome.skipped.append(t["name"])
        else:
            todo.append(t)
    log(f"train sweep {base['algo']} {base['env']}: {len(trials)} trial(s) ({len(cells(grid))} cell(s) x "
        f"{len(seeds)} seed(s)); skipped {len(outcome.skipped)} finished trials, {len(todo)} to run")
    failures = []
    if todo:
        results = _tune_run(_grid_trainable, {"trial": tune.grid_search(todo)}, out, ray_args)
        for r in results:
            name = r.config["trial"]["name"]
            if r.error is not None:
                msg = one_line(r.error)
                outcome.failed[name] = msg
                failures.append({"trial": name, "values": r.config["trial"]["values"],
                                 "seed": r.config["trial"]["seed"], "error": msg,
                                 "log": r.config["trial"]["log"]})
                warn(f"FAILED trial {name}: {msg}")
            else:
                outcome.ran.append(name)
                log(f"trial {name}: done ({_metric_text(r.metrics)})")
    write_failures(out, failures)
    return trials


def _metric_text(metrics: Mapping[str, Any] | None) -> str:
    m = metrics or {}
    return ", ".join(f"{k} {m[k]:.4g}" for k in ("in_view_fraction", "mean_return")
                     if isinstance(m.get(k), (int, float)))


def _run_optuna(base, grid, seeds, out, metric, mode, num_samples, search_seed, ray_args, outcome, log,
                warn) -> list[dict]:
    import optuna
    from ray.tune.search.optuna import OptunaSearch

    if not grid:
        raise ValueError("--search optuna needs at least one --grid key (a range or a value list)")
    keys = list(grid)
    sample_spec = {"base": base, "seeds": list(seeds), "space": {k: list(v) for k, v in grid.items()},
                   "metric": metric}
    done: dict[str, dict] = {}
    for path in sorted((out / SAMPLES).glob("*.json")):
        d = read_json(path)
        if isinstance(d, dict) and same_spec(d.get("spec") or {}, sample_spec) and d.get(metric) is not None:
            trials = [make_trial(base, d["values"], s, out) for s in seeds]
            if all(trial_state(t) == "finished" for t in trials):
                done[d["sample"]] = d
    outcome.skipped.extend(done)
    remaining = num_samples - len(done)
    log(f"optuna sweep {base['algo']} {base['env']}: {num_samples} sample(s) x {len(seeds)} seed(s), "
        f"{metric} ({mode}); skipped {len(done)} finished samples, {max(remaining, 0)} to run")
    failures = []
    if remaining > 0:
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        points = [d["values"] for d in done.values()]
        searcher = OptunaSearch(space=_optuna_space(grid), metric=metric, mode=mode,
                                # A resumed study must not replay the first run's random start-up
                                # draws (TPE's start-up phase ignores the warm-start points).
                                sampler=optuna.samplers.TPESampler(seed=search_seed + len(done)),
                                points_to_evaluate=points or None,
                                evaluated_rewards=[d[metric] for d in done.values()] or None)
        plan = {"keys": keys, "seeds": list(seeds), "base": base, "out": str(out), "metric": metric,
                "sample_spec": sample_spec}
        results = _tune_run(_optuna_trainable, {}, out, ray_args, search_alg=searcher, num_samples=remaining,
                            metric=metric, mode=mode, constants={"plan": plan})
        for r in results:
            values = {k: _plain(r.config.get(k)) for k in keys}
            name = cell_id(values)
            if r.error is not None:
                msg = one_line(r.error)
                outcome.failed[name] = msg
                failures.append({"sample": name, "values": values, "error": msg})
                warn(f"FAILED sample {name}: {msg}")
            else:
                outcome.ran.append(name)
                log(f"sample {name}: {metric} = {r.metrics.get(metric)}")
    write_failures(out, failures)
    sample_values = [d["values"] for d in done.values()]
    for path in sorted((out / SAMPLES).glob("*.json")):
        d = read_json(path)
        if isinstance(d, dict) and same_spec(d.get("spec") or {}, sample_spec) and d["sample"] not in done:
            sample_values.append(d["values"])
    return [make_trial(base, v, s, out) for v in sample_values for s in seeds]


def _write_tables(trials, keys, out, outcome, metric, mode, search, log) -> None:
    rows = []
    for t in trials:
        m = trial_metrics(Path(t["run_dir"]))
        if m is None:
            continue
        rows.append({"trial": t["name"], **t["values"], "seed": t["seed"], **m,
                     "run_dir": str(Path(t["run_dir"]).relative_to(out))})
    trial_table = out / "trials.csv"
    write_csv(trial_table, rows, ["trial", *keys, "seed", *METRICS, "timesteps", "run_dir"])
    summary = seed_summary(rows, keys)
    if search == "optuna":
        sign = -1.0 if mode == "max" else 1.0
        def rank(s: dict[str, Any]) -> float:
            v = s[f"{metric}_mean"]
            return math.inf if math.isnan(v) else sign * v

        summary.sort(key=rank)
    summary_table = out / "summary.csv"
    write_csv(summary_table, summary, summary_columns(keys))
    outcome.tables += [trial_table, summary_table]
    if summary:
        shown = ["in_view_fraction", "mean_norm_distance", "loss_rate", "mean_return"]
        log(format_summary(summary, keys, shown))
    log(f"wrote {trial_table} and {summary_table}")

