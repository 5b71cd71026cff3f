"""Sweeps and evaluation campaigns on Ray.

Usage::

    python -m train.sweep eval --env HoverChase-v0 --policy paper kalman [RUN_DIR ...]
        --grid delay=0,0.5,1.0 pos_noise_var=0,5 --episodes N --seed S --out DIR
    python -m train.sweep train --algo ppo --env HoverChase-v0 --seeds 0,1,2
        [--grid key=v1,v2 ...] --timesteps N --out DIR [--search optuna --num-samples K]

``eval`` runs one Ray task per grid cell (all policies on the same seeded episodes) and writes
``DIR/results.csv`` and heatmaps; ``train`` runs one Ray Tune trial per (grid cell, seed) -- or
per Optuna sample -- each a normal ``train.train`` run folder, and writes ``DIR/summary.csv``
(mean and spread over seeds). Both run on a local Ray by default (``--address`` joins a
cluster) and are resumable: finished cells / trials are skipped on a rerun. See
``docs/sweeps.md``.

Exit status: 0 when everything finished, 1 when some cell or trial failed (the others still
ran; see ``DIR/failures.json``), 2 on bad arguments, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from baselines.cli import ArgumentParser, nonnegative_int, positive_float, positive_int

EXIT_FAILED_CELLS = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130

_EPILOG = ("exit status: 0 all done; 1 some cells/trials failed (others still ran, see DIR/failures.json); "
           "2 bad arguments; 130 interrupted (finished work is kept: rerun to continue)")


_Parser = ArgumentParser  # one-line errors, exit status 2


_positive = positive_int  # the integer >= 1 type of baselines.evaluate


def _add_ray_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("Ray")
    g.add_argument("--address", help="join this Ray cluster (e.g. auto, ray://head:10001) instead of "
                                     "starting a local Ray")
    g.add_argument("--num-cpus", type=_positive, help="CPUs of the local Ray (default: all of this machine)")


def build_parser() -> argparse.ArgumentParser:
    from train.sweeps.tables import METRICS

    p = _Parser(prog="python -m train.sweep", description=__doc__.split("\n\n")[0], epilog=_EPILOG)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    e = sub.add_parser("eval", help="evaluate policies over a grid of env kwargs (one Ray task per cell)",
                       epilog=_EPILOG)
    e.add_argument("--env", required=True,
                   help="HoverChase-v0 or FixedWingChase-v0 (uav_chase_env/ optional)")
    e.add_argument("--policy", nargs="+", required=True, metavar="SPEC",
                   help="controller names (paper, naive, kalman, orbit; NAME:key=value,... for options) "
                        "and/or learned runs (train.train or rl-baselines3-zoo run folders, model zips)")
    e.add_argument("--grid", nargs="+", default=[], metavar="KEY=V1,V2",
                   help="env kwargs to sweep, values parsed as YAML (e.g. delay=0,0.5,1.0 "
                        "pos_noise_var=0,5); cells are the cartesian product")
    e.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY=VALUE",
                   help="fixed env kwargs of every cell (e.g. episode_seconds=20)")
    e.add_argument("--episodes", type=_positive, default=20, help="episodes per policy and cell (default 20)")
    e.add_argument("--seed", type=nonnegative_int, default=0,
                   help="base seed S: episode i uses seed S+i in every cell (default 0)")
    e.add_argument("--out", required=True, metavar="DIR", help="sweep folder (created; reused to resume)")
    e.add_argument("--heatmap-metrics", nargs="*", default=list(METRICS), metavar="METRIC",
                   help=f"metrics to draw heatmaps of (default all: {', '.join(METRICS)}; none: no maps)")
    _add_ray_args(e)

    t = sub.add_parser("train", help="multi-seed training / hyperparameter search with Ray Tune",
                       epilog=_EPILOG)
    t.add_argument("--algo", required=True, help="ppo, sac or td3")
    t.add_argument("--env", required=True, help="HoverChase-v0 or FixedWingChase-v0")
    t.add_argument("--seeds", default="0", help="training seeds, comma separated (default 0)")
    t.add_argument("--grid", nargs="+", default=[], metavar="KEY=SPEC",
                   help="KEY=v1,v2 value lists (env fields, hyperparameters, timesteps, n_envs); with "
                        "--search optuna also KEY=loguniform:LO:HI, uniform:LO:HI, int:LO:HI, logint:LO:HI")
    t.add_argument("--timesteps", type=_positive, help="timesteps per trial (default: the YAML's)")
    t.add_argument("--n-envs", type=_positive, help="sub-envs per trial (default: the YAML's)")
    t.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY=VALUE", help="fixed env kwargs")
    t.add_argument("--params", nargs="+", default=[], metavar="KEY=VALUE",
                   help="fixed hyperparameter overrides (train.train --params)")
    t.add_argument("--eval-episodes", type=_positive, default=20,
                   help="episodes of each run's final evaluation, eval.json (default 20)")
    t.add_argument("--eval-freq", type=nonnegative_int, help="train.train --eval-freq (default: its own)")
    t.add_argument("--search", choices=("grid", "optuna"), default="grid",
                   help="grid: every cell x seed (default); optuna: OptunaSearch over the --grid ranges")
    t.add_argument("--num-samples", type=_positive, default=10,
                   help="Optuna samples in total, finished ones included (default 10)")
    t.add_argument("--metric", default="in_view_fraction", choices=METRICS,
                   help="eval metric optimised by Optuna (mean over seeds; default in_view_fraction)")
    t.add_argument("--mode", choices=("max", "min"), help="default: the metric's better direction")
    t.add_argument("--search-seed", type=nonnegative_int, default=0,
                   help="seed of Optuna's TPE sampler (default 0)")
    t.add_argument("--cpus-per-trial", type=positive_float, default=1.0,
                   help="Ray CPUs per trial (default 1)")
    t.add_argument("--max-concurrent", type=_positive, help="cap on trials running at once")
    t.add_argument("--out", required=True, metavar="DIR", help="sweep folder (created; reused to resume)")
    _add_ray_args(t)
    return p


def parse_train_grid(items: Sequence[str]) -> dict[str, Any]:
    """``--grid`` of ``train``: value lists (lists) and ranges (``(kind, low, high)`` tuples)."""
    from train.sweeps.grid import is_range, parse_grid, parse_range

    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if sep and is_range(raw):
            k, dom = parse_range(item)
        else:
            ((k, dom),) = parse_grid([item]).items()
        if k in out:
            raise ValueError(f"grid key {k!r} is given twice")
        out[k] = dom
    return out


def _run(args: argparse.Namespace) -> int:
    from train.common import PARAMS_ENTRY, parse_env_kwargs
    from train.sweeps.grid import parse_grid, parse_int_list

    def warn(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    def log(msg: str) -> None:
        print(msg, flush=True)

    if args.command == "eval":
        from train.sweeps.eval_sweep import run_eval_sweep

        outcome = run_eval_sweep(
            args.env, args.policy, parse_grid(args.grid), args.episodes, args.seed, args.out,
            env_kwargs=parse_env_kwargs(args.env_kwargs),
            heatmap_metrics=[] if args.heatmap_metrics in ([], ["none"]) else args.heatmap_metrics,
            address=args.address, num_cpus=args.num_cpus, log=log, warn=warn)
    else:
        from train.sweeps.train_sweep import run_train_sweep

        outcome = run_train_sweep(
            args.algo, args.env, parse_int_list(args.seeds, "--seeds"), args.out,
            grid=parse_train_grid(args.grid), timesteps=args.timesteps, n_envs=args.n_envs,
            env_kwargs=parse_env_kwargs(args.env_kwargs), params=parse_env_kwargs(args.params, PARAMS_ENTRY),
            eval_episodes=args.eval_episodes, eval_freq=args.eval_freq, search=args.search,
            num_samples=args.num_samples, metric=args.metric, mode=args.mode, search_seed=args.search_seed,
            cpus_per_trial=args.cpus_per_trial, max_concurrent=args.max_concurrent,
            address=args.address, num_cpus=args.num_cpus, log=log, warn=warn)
    if not outcome.ok:
        warn(f"error: {len(outcome.failed)} of {len(outcome.failed) + len(outcome.ran)} run(s) failed "
             f"(see {outcome.out_dir / 'failures.json'}); rerun the same command to retry them")
        return EXIT_FAILED_CELLS
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status (see the module docstring)."""
    args = build_parser().parse_args(None if argv is None else list(argv))
    try:
        return _run(args)
    except KeyboardInterrupt:
        print("error: interrupted; finished cells/trials are saved, rerun the same command to continue",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ValueError, OSError) as e:  # OSError: an --out the sweep cannot write in
        print(f"error: {' '.join(str(e).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
