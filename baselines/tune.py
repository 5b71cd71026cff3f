"""Grid search of a classical controller's options on training seeds.

Usage::

    python -m baselines.tune --env FixedWingChase-v0 --policy standoff \\
        --grid radius_factor=0.5,0.75,1.0 lead=0,1.5 --settings default lost_time=.inf \\
        --episodes 60 --seed 0 [--baseline orbit ...] [--top N]

Every grid point (the product of the ``--grid`` value lists, each value parsed as YAML like a
``NAME:key=value`` option) and every ``--baseline`` runs the same episodes of
:func:`baselines.evaluate.evaluate_policies` in each ``--settings`` entry (``default``, or env
kwargs ``key=value[,key=value...]``). The table is sorted by the mean over the settings of the
in-view fraction. The seeds ``S .. S + N - 1`` must be training seeds (below
``baselines.seeds.TRAIN_SEED_END``): the held-out seeds stay unseen until the final comparison.

Bad input exits with status 2 and one ``error: ...`` line on stderr.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.cli import ArgumentParser, one_line_errors, positive_int
from baselines.evaluate import evaluate_policies
from baselines.registry import parse_assignments
from baselines.seeds import TRAIN_SEED_END

DEFAULT_SETTING = "default"


def parse_grid(items: list[str]) -> dict[str, list[str]]:
    """``["key=v1,v2", ...]`` -> ``{key: ["v1", "v2"]}`` (values kept as text for the spec).

    Raises:
        ValueError: on an item without ``=``, an empty key or value list, a repeated key, or a
            value YAML cannot parse.
    """
    grid: dict[str, list[str]] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        values = [v.strip() for v in raw.split(",") if v.strip()]
        if not sep or not key or not values:
            raise ValueError(f"bad --grid entry {item!r}: expected key=value[,value...]")
        if key in grid:
            raise ValueError(f"bad --grid entry {item!r}: {key!r} appears twice")
        for v in values:
            parse_assignments([f"{key}={v}"], "--grid value")
        grid[key] = values
    return grid


def grid_specs(policy: str, grid: dict[str, list[str]]) -> list[str]:
    """Policy specs of every grid point, ``policy`` with its own options kept first."""
    name, _, own = policy.partition(":")
    specs = []
    for values in itertools.product(*grid.values()):
        opts = [own] if own else []
        opts += [f"{k}={v}" for k, v in zip(grid, values, strict=True)]
        specs.append(f"{name}:{','.join(opts)}" if opts else name)
    return specs


def parse_setting(text: str) -> dict[str, Any]:
    """Env kwargs of a ``--settings`` entry: ``{}`` for ``default``."""
    return {} if text == DEFAULT_SETTING else parse_assignments(text, "--settings entry")


def tune(
    env_id: str, specs: list[str], settings: list[str], episodes: int, seed: int
) -> list[dict[str, Any]]:
    """In-view fractions of every spec in every setting, best mean first.

    Returns:
        ``[{"policy", "in_view": [one per setting], "mean"}]`` sorted by ``mean`` (descending,
        ties in the given order).

    Raises:
        ValueError: seeds outside the training range, or what ``evaluate_policies`` raises.
    """
    if seed < 0 or seed + episodes > TRAIN_SEED_END:
        raise ValueError(
            f"seeds {seed}..{seed + episodes - 1} leave the training range [0, {TRAIN_SEED_END}): "
            "tune on training seeds, keep the held-out ones for the final comparison"
        )
    fractions = {s: [] for s in specs}
    for text in settings:
        res = evaluate_policies(env_id, specs, episodes, seed, parse_setting(text), progress=False)
        for s in specs:
            fractions[s].append(res["policies"][s]["in_view_fraction"])
    rows = [{"policy": s, "in_view": v, "mean": float(np.mean(v))} for s, v in fractions.items()]
    return sorted(rows, key=lambda r: -r["mean"])


def format_rows(rows: list[dict[str, Any]], settings: list[str]) -> str:
    """The ranking as a fixed-width table (in-view fraction per setting and their mean)."""
    width = max(len("policy"), *(len(r["policy"]) for r in rows))
    cols = [max(len(s), 7) for s in settings]
    head = f"{'policy':<{width}}  " + "  ".join(f"{s:>{c}}" for s, c in zip(settings, cols, strict=True))
    lines = [head + "     mean"]
    for r in rows:
        vals = "  ".join(f"{v:>{c}.3f}" for v, c in zip(r["in_view"], cols, strict=True))
        lines.append(f"{r['policy']:<{width}}  {vals}  {r['mean']:7.3f}")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="python -m baselines.tune",
                       description="Grid search of a classical controller's options on training seeds.")
    p.add_argument("--env", required=True, help="HoverChase-v0 or FixedWingChase-v0")
    p.add_argument("--policy", required=True, help="controller name (NAME:key=value,... for fixed options)")
    p.add_argument("--grid", nargs="+", required=True, metavar="KEY=V1,V2",
                   help="option values to try (YAML values, comma-separated)")
    p.add_argument("--settings", nargs="+", default=[DEFAULT_SETTING], metavar="SETTING",
                   help="'default' or env kwargs key=value[,key=value...] (default: default)")
    p.add_argument("--baseline", nargs="*", default=[], metavar="SPEC", help="policies ranked alongside")
    p.add_argument("--episodes", type=positive_int, default=60, help="episodes per setting (default 60)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0; must be a training seed)")
    p.add_argument("--top", type=positive_int, help="print only the best N rows")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    def run() -> int:
        specs = args.baseline + grid_specs(args.policy, parse_grid(args.grid))
        rows = tune(args.env, specs, args.settings, args.episodes, args.seed)
        print(f"{args.env}  seeds={args.seed}..{args.seed + args.episodes - 1}  in-view fraction")
        print(format_rows(rows[: args.top] if args.top else rows, args.settings))
        return 0

    return one_line_errors(run, (ValueError, TypeError, gym.error.Error))


if __name__ == "__main__":
    sys.exit(main())
