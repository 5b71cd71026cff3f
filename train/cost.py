"""Training cost of a run: env steps and wall time until its evaluations reach a reference level.

Usage::

    python -m train.cost RUN_DIR [--reference paper train/pretrained/FixedWingChase-v0 ...] [--json out.json]

Each reference (a controller name or an agent folder, as in ``baselines.evaluate``) is scored on
the run's own model-selection episodes (its eval seeds and ``env_mix`` settings, the episode-
weighted mean over the settings, exactly as the EvalCallback averages). The run's evaluations
(``evaluations.npz``) are then searched for the first one whose mean return, and separately whose
in-view fraction (tensorboard ``eval/in_view_fraction``), reaches that level. Wall times are those
of the tensorboard events, counted from the run's first event (the start of training); they
depend on the load of the machine.
"""

from __future__ import annotations

import glob
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from baselines.cli import ArgumentParser, check_output_file
from train import rundir


def _eval_log(run_dir: Path) -> dict[str, list[tuple[int, float, float]]]:
    """``{tag: [(step, seconds since the first event, value)]}`` of the run's eval scalars."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out: dict[str, list[tuple[int, float, float]]] = {}
    files = sorted(glob.glob(str(run_dir / rundir.TENSORBOARD / "**" / "events.out.tfevents.*"),
                             recursive=True))
    if not files:
        raise ValueError(f"{run_dir / rundir.TENSORBOARD} holds no tensorboard events")
    t0 = None
    for f in files:  # one file per training block (resumes append new files)
        ea = EventAccumulator(f)
        ea.Reload()
        for tag in ("eval/mean_reward", "eval/in_view_fraction"):
            if tag in ea.Tags()["scalars"]:
                ev = ea.Scalars(tag)
                if t0 is None:
                    t0 = ea.FirstEventTimestamp()
                out.setdefault(tag, []).extend((e.step, e.wall_time - t0, e.value) for e in ev)
    return out


def reference_level(env_id: str, settings: Sequence[tuple[dict[str, Any], Sequence[int]]],
                    spec: str) -> dict[str, float]:
    """Episode-weighted mean return and in-view fraction of ``spec`` over ``settings``."""
    from train.evaluation import evaluate_with_baselines

    n, ret, fov = 0, 0.0, 0.0
    for kw, seeds in settings:
        res = evaluate_with_baselines(env_id, [spec], seeds, kw)
        p = next(iter(res["policies"].values()))
        n += len(seeds)
        ret += len(seeds) * p["mean_return"]
        fov += len(seeds) * p["in_view_fraction"]
    return {"mean_return": ret / n, "in_view_fraction": fov / n}


def first_reaching(log: list[tuple[int, float, float]], level: float) -> dict[str, float] | None:
    """The first ``(step, seconds)`` of ``log`` with a value ``>= level``, or ``None``."""
    for step, sec, value in log:
        if value >= level:
            return {"timesteps": int(step), "wall_seconds": round(float(sec), 1), "value": float(value)}
    return None


def training_cost(run_dir: str | Path, references: Sequence[str]) -> dict[str, Any]:
    """Steps and wall time of ``run_dir`` to reach each reference's level (see the module doc).

    Raises:
        ValueError: not a run folder, or it has no evaluations.
    """
    from train.evaluation import eval_settings

    d = Path(run_dir)
    cfg = rundir.read_config(d)
    log = _eval_log(d)
    if "eval/mean_reward" not in log:
        raise ValueError(f"{d} has no evaluations (train with --eval-freq)")
    settings = eval_settings(dict(cfg.get("env_kwargs") or {}), (cfg.get("hyperparams") or {}).get("env_mix"),
                             cfg["eval_episodes"])
    out: dict[str, Any] = {"run": str(d), "timesteps_done": cfg.get("timesteps_done"),
                           "wall_seconds": cfg.get("wall_seconds"), "references": {}}
    for spec in references:
        lvl = reference_level(cfg["env"], settings, spec)
        out["references"][spec] = {
            "level": lvl,
            "return": first_reaching(log["eval/mean_reward"], lvl["mean_return"]),
            "in_view": first_reaching(log.get("eval/in_view_fraction", []), lvl["in_view_fraction"]),
        }
    out["evaluations"] = [{"timesteps": s_, "wall_seconds": round(t, 1), "mean_return": v}
                          for s_, t, v in log["eval/mean_reward"]]
    return out


def _fmt(hit: dict[str, float] | None) -> str:
    return "not reached" if hit is None else f"{hit['timesteps']} steps, {hit['wall_seconds']:.0f} s"


def main(argv: Sequence[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m train.cost", description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir")
    p.add_argument("--reference", nargs="+", default=["paper"],
                   help="controller names or agent folders whose level to reach")
    p.add_argument("--json", help="write the result here")
    args = p.parse_args(argv)
    try:
        if args.json:  # now: scoring the references takes minutes, a typo in the path a moment
            check_output_file(args.json, "--json")
        res = training_cost(args.run_dir, args.reference)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2, sort_keys=True))
    for spec, r in res["references"].items():
        lvl = r["level"]
        print(f"{spec}: return {lvl['mean_return']:.1f} reached at {_fmt(r['return'])}; "
              f"in-view {lvl['in_view_fraction']:.3f} reached at {_fmt(r['in_view'])}")
    print(f"run: {res['timesteps_done']} steps, {res['wall_seconds']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
