"""Evaluation campaigns: policies x a grid of env kwargs, one Ray task per grid cell.

Output layout of ``out_dir``::

    sweep.json          the sweep's spec (env, policies, grid, episodes, seed, fixed env kwargs)
    cells/<cell>.json   one file per finished cell: its spec and the full evaluate_policies result
    failures.json       the cells that failed in the latest invocation (empty list when none)
    results.csv         one row per policy x cell (policy order as given, cells in grid order)
    heatmaps/*.png      <policy>__<metric>[__<fixed keys>].png

A cell file is written by the driver as soon as its task returns, so an interrupted sweep keeps
every finished cell; a rerun skips a cell whose file exists and whose spec (env, policies,
episodes, seed, env kwargs, and a hash of each learned run's model files) matches, and
recomputes it otherwise. A failed cell writes no file,
so the next invocation tries it again.
"""

from __future__ import annotations

import hashlib
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from baselines.cli import check_output_dir, make_output_dir
from train.sweeps.common import (
    SweepOutcome,
    check_env_keys,
    one_line,
    read_json,
    same_spec,
    write_failures,
    write_json,
)
from train.sweeps.grid import cell_id, cells
from train.sweeps.runtime import ray_session, require_ray
from train.sweeps.tables import METRICS, format_table, write_csv, write_heatmaps

CELLS = "cells"
RESULTS = "results.csv"
HEATMAPS = "heatmaps"


def evaluate_cell(env_id: str, policies: Sequence[str], episodes: int, seed: int,
                  env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Evaluate every policy in one cell (the body of a Ray task; also callable directly)."""
    from baselines.evaluate import evaluate_policies

    t0 = time.perf_counter()
    res = evaluate_policies(env_id, list(policies), episodes, seed, dict(env_kwargs), progress=False)
    res["elapsed_seconds"] = round(time.perf_counter() - t0, 3)
    return res


def prepare_policies(specs: Sequence[str], env_id: str, env_kwargs: Mapping[str, Any]) -> list[str]:
    """Validate policy specs up front; learned runs become absolute paths (workers need them).

    Every spec is built as ``baselines.evaluate`` builds it (:func:`baselines.registry.make_policy`):
    controllers against the base config, learned runs (a ``train.train`` or rl-baselines3-zoo run
    folder, or a model zip) loaded for the base env, so a typo or an unreadable run fails before
    Ray starts.

    Raises:
        ValueError: unknown controller, bad option, missing or corrupt run, duplicate.
    """
    from baselines.evaluate import make_eval_env
    from baselines.registry import is_run_path, make_policy, policy_label
    from train.common import airframe_of
    from uav_chase_env.config import ChaseConfig

    if not specs:
        raise ValueError("no policy given (--policy paper kalman ...)")
    base = ChaseConfig.from_kwargs(airframe=airframe_of(env_id), **dict(env_kwargs))
    out, labels = [], {}
    env = None
    try:
        for spec in specs:
            if is_run_path(spec):
                if env is None and os.path.exists(spec):
                    env = make_eval_env(env_id, 1, dict(env_kwargs))
                make_policy(spec, env)
                spec = os.path.abspath(spec)
            else:
                make_policy(spec, base)
            label = policy_label(spec)
            if label in labels:
                raise ValueError(f"policy {spec!r} appears twice (as {label!r})")
            labels[label] = spec
            out.append(spec)
    finally:
        if env is not None:
            env.close()
    return out


def check_cells(env_id: str, fixed: Mapping[str, Any], grid_cells: Sequence[Mapping[str, Any]]) -> None:
    """Build every cell's env configuration, so a bad grid value (``delay=nope``) fails before Ray
    starts rather than as a failed task per cell.

    Raises:
        ValueError: naming the first cell whose configuration is invalid, and why.
    """
    from train.common import check_env_kwargs

    for c in grid_cells:
        try:
            check_env_kwargs(env_id, {**fixed, **c})
        except (ValueError, TypeError) as e:
            raise ValueError(f"grid cell {cell_id(c)}: {e}") from None


def _model_files(spec: str) -> list[Path]:
    """The files a learned run's policy is read from: ``model.zip`` + ``vecnormalize.pkl`` of a
    ``train.train`` run, the model and statistics ``train.zoo_run`` loads of a zoo run (a folder,
    or a zip in one), or a bare model zip itself."""
    from train import zoo_run

    p = Path(spec)
    if zoo_run.is_zoo_run(p):
        run = zoo_run.find_zoo_run(p)
        return [run.model] + ([run.vecnormalize] if run.vecnormalize is not None else [])
    if p.is_file():
        return [p]
    return [p / "model.zip", p / "vecnormalize.pkl"]


def run_fingerprints(policies: Sequence[str]) -> dict[str, str]:
    """SHA-1 (12 hex digits) of the model files of each learned-run policy (:func:`_model_files`).

    Part of a cell's spec, so retraining a run in place invalidates the cells that used it.
    """
    from baselines.registry import is_run_path

    out = {}
    for spec in policies:
        if not is_run_path(spec) or not os.path.exists(spec):
            continue
        h = hashlib.sha1()
        for path in _model_files(spec):
            h.update(path.name.encode())
            if path.is_file():
                h.update(path.read_bytes())
        out[spec] = h.hexdigest()[:12]
    return out


def cell_spec(env_id: str, policies: Sequence[str], episodes: int, seed: int,
              env_kwargs: Mapping[str, Any], fingerprints: Mapping[str, str] | None = None) -> dict[str, Any]:
    """What a cell's result depends on; a stored cell is reused only if this matches exactly."""
    return {"env": env_id, "policies": list(policies), "episodes": int(episodes), "seed": int(seed),
            "env_kwargs": dict(env_kwargs), "run_fingerprints": dict(fingerprints or {})}


def load_finished_cell(path: Path, spec: Mapping[str, Any]) -> dict[str, Any] | None:
    """The stored cell at ``path`` if it exists, is readable and has exactly ``spec``."""
    data = read_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("spec"), dict):
        return None
    if not same_spec(data["spec"], spec) or not isinstance(data.get("result"), dict):
        return None
    return data


def result_rows(cell: Mapping[str, Any], result: Mapping[str, Any], labels: Sequence[str],
                episodes: int, seed: int) -> list[dict[str, Any]]:
    """The ``results.csv`` rows of one cell (one per policy label)."""
    rows = []
    for label in labels:
        m = result["policies"][label]
        rows.append({"policy": label, **cell, **{k: m.get(k) for k in METRICS},
                     "episodes": episodes, "seed": seed})
    return rows


def run_eval_sweep(
    env: str,
    policies: Sequence[str],
    grid: Mapping[str, Sequence[Any]],
    episodes: int,
    seed: int,
    out_dir: str | Path,
    env_kwargs: Mapping[str, Any] | None = None,
    heatmap_metrics: Sequence[str] = METRICS,
    address: str | None = None,
    num_cpus: int | None = None,
    log: Callable[[str], None] = print,
    warn: Callable[[str], None] = print,
) -> SweepOutcome:
    """Evaluate ``policies`` on every cell of ``grid``, one Ray task per cell.

    Args:
        env: ``HoverChase-v0`` / ``FixedWingChase-v0`` (``uav_chase_env/`` prefix optional).
        policies: controller specs and/or SB3 run directories (``baselines.registry``).
        grid: env kwarg -> values (see :func:`train.sweeps.grid.parse_grid`).
        episodes: episodes per policy and cell (seeds ``seed .. seed+episodes-1``, the same in
            every cell, so cells differ only by the grid values).
        seed: base seed.
        out_dir: the sweep folder (created).
        env_kwargs: fixed env kwargs of every cell (a key may not be both fixed and in the grid).
        heatmap_metrics: metrics to draw heatmaps of (empty: none).
        address, num_cpus: where Ray runs (see :func:`train.sweeps.runtime.init_ray`).
        log, warn: progress and failure line printers.

    Returns:
        A :class:`SweepOutcome`; ``failed`` lists the cells whose task raised.

    Raises:
        ValueError: bad env, policy, grid key, counts or metric names (before anything runs).
    """
    from baselines.evaluate import resolve_env_id
    from baselines.registry import policy_label

    env_id = resolve_env_id(env)
    fixed = dict(env_kwargs or {})
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"invalid episodes={episodes!r}: must be an integer >= 1")
    check_env_keys(list(grid), "grid key")
    check_env_keys(list(fixed), "env kwarg")
    both = sorted(set(grid) & set(fixed))
    if both:
        raise ValueError(f"{both[0]!r} is both a grid key and a fixed env kwarg")
    bad = [m for m in heatmap_metrics if m not in METRICS]
    if bad:
        raise ValueError(f"unknown heatmap metric {bad[0]!r}; choose from {', '.join(METRICS)}")
    specs = prepare_policies(policies, env_id, fixed)
    labels = [policy_label(s) for s in specs]
    all_cells = cells(grid)
    check_cells(env_id, fixed, all_cells)
    check_output_dir(out_dir, "--out")
    require_ray()

    out = Path(out_dir).resolve()
    make_output_dir(out / CELLS, "--out")
    write_json(out / "sweep.json", {"kind": "eval", "env": env_id, "policies": specs,
                                    "grid": {k: list(v) for k, v in grid.items()}, "episodes": episodes,
                                    "seed": seed, "env_kwargs": fixed})
    outcome = SweepOutcome(out_dir=out)
    ids = [cell_id(c) for c in all_cells]
    if len(set(ids)) != len(ids):  # guarded by parse_grid too; keep the folder consistent anyway
        raise ValueError("two grid cells map to the same id; list each value once")
    prints = run_fingerprints(specs)
    specs_of = {cid: cell_spec(env_id, specs, episodes, seed, {**fixed, **c}, prints)
                for cid, c in zip(ids, all_cells, strict=True)}
    stored: dict[str, dict[str, Any]] = {}
    todo = []
    for cid, c in zip(ids, all_cells, strict=True):
        data = load_finished_cell(out / CELLS / f"{cid}.json", specs_of[cid])
        if data is not None:
            stored[cid] = data
            outcome.skipped.append(cid)
        else:
            todo.append((cid, c))
    log(f"eval sweep {env_id}: {len(all_cells)} cell(s) x {len(labels)} policies x {episodes} episodes; "
        f"skipped {len(outcome.skipped)} finished cells, {len(todo)} to run")

    failures: list[dict[str, Any]] = []
    if todo:
        with ray_session(address, num_cpus):
            import ray

            task = ray.remote(num_cpus=1, max_retries=1)(evaluate_cell)
            pending = {}
            for cid, c in todo:
                ref = task.remote(env_id, specs, episodes, seed, specs_of[cid]["env_kwargs"])
                pending[ref] = (cid, c)
            n_done = 0
            try:
                while pending:
                    ready, _ = ray.wait(list(pending), num_returns=1)
                    cid, c = pending.pop(ready[0])
                    n_done += 1
                    try:
                        res = ray.get(ready[0])
                    except Exception as e:  # noqa: BLE001 - any task failure is recorded, never fatal
                        msg = one_line(e)
                        outcome.failed[cid] = msg
                        failures.append({"cell_id": cid, "cell": c, "error": msg})
                        warn(f"[{n_done}/{len(todo)}] FAILED cell {cid}: {msg}")
                        continue
                    data = {"cell_id": cid, "cell": c, "spec": specs_of[cid], "result": res,
                            "finished": time.strftime("%Y-%m-%dT%H:%M:%S")}
                    write_json(out / CELLS / f"{cid}.json", data)
                    stored[cid] = data
                    outcome.ran.append(cid)
                    log(f"[{n_done}/{len(todo)}] cell {cid}: done in {res.get('elapsed_seconds', 0):.1f} s")
            except KeyboardInterrupt:
                for ref in pending:
                    ray.cancel(ref, force=True)
                raise
    write_failures(out, failures)

    rows: list[dict[str, Any]] = []
    for cid, c in zip(ids, all_cells, strict=True):
        if cid in stored:
            rows.extend(result_rows(c, stored[cid]["result"], labels, episodes, seed))
    columns = ["policy", *grid, *METRICS, "episodes", "seed"]
    table = out / RESULTS
    write_csv(table, rows, columns)
    outcome.tables.append(table)
    outcome.heatmaps = write_heatmaps(rows, grid, labels, list(heatmap_metrics), out / HEATMAPS)
    if rows:
        shown = ["in_view_fraction", "mean_norm_distance", "p95_norm_distance", "loss_rate", "mean_altitude",
                 "mean_return"]
        log(format_table(rows, ["policy", *grid, *shown], exact=list(grid)))
    log(f"wrote {table}" + (f" and {len(outcome.heatmaps)} heatmap(s) in {out / HEATMAPS}"
                            if outcome.heatmaps else ""))
    return outcome
