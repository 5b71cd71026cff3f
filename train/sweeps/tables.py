"""Sweep tables: CSV files, a plain-text rendering, seed summaries and heatmaps.

Numbers are written as they come from the evaluation (already rounded to 6 decimals by
``baselines.metrics``); a missing value (a failed cell, a metric a run did not record) is an
empty CSV field and NaN in a heatmap.
"""

from __future__ import annotations

import csv
import math
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from train.sweeps.grid import cell_id, cells, format_value

#: Evaluation metrics of a policy, in table order (``baselines.evaluate`` summary keys).
METRICS = (
    "in_view_fraction",
    "mean_norm_distance",
    "p95_norm_distance",
    "loss_rate",
    "mean_altitude",
    "max_altitude",
    "mean_return",
)

#: Direction in which each metric is better (used for Tune / Optuna defaults).
BETTER = {
    "in_view_fraction": "max",
    "mean_norm_distance": "min",
    "p95_norm_distance": "min",
    "loss_rate": "min",
    "mean_altitude": "min",
    "max_altitude": "min",
    "mean_return": "max",
}


#: Annotation format of each metric in the heatmaps.
HEATMAP_FMT = {
    "in_view_fraction": ".3f",
    "mean_norm_distance": ".3f",
    "p95_norm_distance": ".3f",
    "loss_rate": ".2f",
    "mean_altitude": ".2f",
    "max_altitude": ".2f",
    "mean_return": ".1f",
}


def _csv_value(v: Any) -> Any:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, (bool, dict, list)):
        return format_value(v)
    return v


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    """Write ``rows`` (dicts) with ``columns`` to ``path`` atomically (missing keys left empty)."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow([_csv_value(r.get(c)) for c in columns])
    tmp.replace(path)


def format_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str],
                 exact: Sequence[str] = ()) -> str:
    """A plain-text, column-aligned rendering of ``rows``.

    Floats get 4 significant digits, except in the ``exact`` columns (grid values), which are
    shown as in cell ids (``1.0`` stays ``1.0``).
    """

    def cell(v: Any, col: str) -> str:
        if v is None or v == "":
            return "-"
        if col in exact:
            return format_value(v)
        if isinstance(v, float):
            if math.isnan(v):
                return "nan"
            return f"{v:.4g}"
        return format_value(v) if not isinstance(v, str) else v

    body = [[cell(r.get(c), c) for c in columns] for r in rows]
    widths = [max(len(x) for x in col) for col in zip(list(columns), *body, strict=True)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip()
             for row in [list(columns), *body]]
    return "\n".join([lines[0], "-" * len(lines[0]), *lines[1:]])


def seed_summary(rows: Sequence[Mapping[str, Any]], keys: Sequence[str],
                 metrics: Sequence[str] = METRICS) -> list[dict[str, Any]]:
    """Group ``rows`` by ``keys`` (everything but the seed) and give mean and spread over seeds.

    Returns one dict per group (in first-seen order) with the ``keys``, ``n_seeds``, ``seeds``
    (``"0,1,2"``), and ``<metric>_mean`` / ``<metric>_std`` (sample standard deviation,
    ``ddof=1``; NaN with a single seed), rounded to 6 decimals, for every metric.
    """
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(cell_id({k: r[k] for k in keys}), []).append(r)
    out = []
    for members in groups.values():
        s: dict[str, Any] = {k: members[0][k] for k in keys}
        s["n_seeds"] = len(members)
        s["seeds"] = ",".join(str(m["seed"]) for m in members)
        for m in metrics:
            vals = np.array([float(r[m]) for r in members if r.get(m) is not None], dtype=float)
            # 6 decimals, like the per-run metrics they summarise (baselines.metrics.clean)
            s[f"{m}_mean"] = round(float(vals.mean()), 6) if vals.size else math.nan
            s[f"{m}_std"] = round(float(vals.std(ddof=1)), 6) if vals.size > 1 else math.nan
        out.append(s)
    return out


def summary_columns(keys: Sequence[str], metrics: Sequence[str] = METRICS) -> list[str]:
    """Columns of :func:`seed_summary` rows."""
    return [*keys, "n_seeds", "seeds", *(f"{m}_{s}" for m in metrics for s in ("mean", "std"))]


def format_summary(summary: Sequence[Mapping[str, Any]], keys: Sequence[str],
                   metrics: Sequence[str] = METRICS) -> str:
    """The seed summary as text, one ``mean ± std`` column per metric."""
    rows = []
    for s in summary:
        r: dict[str, Any] = {k: s[k] for k in keys}
        r["seeds"] = s["seeds"]
        for m in metrics:
            mean, std = s[f"{m}_mean"], s[f"{m}_std"]
            r[m] = "-" if math.isnan(mean) else f"{mean:.4g}" + ("" if math.isnan(std) else f" ± {std:.2g}")
        rows.append(r)
    return format_table(rows, [*keys, "seeds", *metrics], exact=keys)


# --------------------------------------------------------------------------- heatmaps
def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "._=-" else "_" for ch in text)


def heatmap_slices(grid: Mapping[str, Sequence[Any]]) -> list[tuple[str, str | None, dict[str, Any]]]:
    """The heatmaps of a grid: ``(row_key, col_key or None, fixed values of the other keys)``.

    One key: a single-row map (the key's values as columns). Two keys: rows = first key, columns
    = second. More keys: one map of the first two keys per combination of the others (fixed,
    never averaged, so every number in a map comes from exactly one cell).
    """
    keys = list(grid)
    if not keys:
        return []
    if len(keys) == 1:
        return [(keys[0], None, {})]
    rest = {k: grid[k] for k in keys[2:]}
    return [(keys[0], keys[1], fixed) for fixed in cells(rest)]


def write_heatmaps(rows: Sequence[Mapping[str, Any]], grid: Mapping[str, Sequence[Any]],
                   policies: Sequence[str], metrics: Sequence[str], out_dir: Path) -> list[Path]:
    """One heatmap per policy x metric x slice (see :func:`heatmap_slices`); returns the paths.

    Uses ``uav_chase_env.plotting.plot_heatmap``; if that is not importable the maps are
    skipped with a warning (the CSV is the result, the maps are a view of it).
    """
    slices = heatmap_slices(grid)
    if not slices or not metrics:
        return []
    try:
        from uav_chase_env.plotting import plot_heatmap
    except ImportError as e:
        warnings.warn(f"heatmaps skipped: uav_chase_env.plotting.plot_heatmap is not available ({e})",
                      stacklevel=2)
        return []
    index = {(r["policy"], cell_id({k: r[k] for k in grid})): r for r in rows}
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for policy in policies:
        for metric in metrics:
            for row_key, col_key, fixed in slices:
                row_vals = list(grid[row_key])
                col_vals = list(grid[col_key]) if col_key else [None]
                shape = (len(row_vals), len(col_vals)) if col_key else (1, len(row_vals))
                values = np.full(shape, np.nan)
                for i, rv in enumerate(row_vals):
                    for j, cv in enumerate(col_vals):
                        c = {row_key: rv, **({col_key: cv} if col_key else {}), **fixed}
                        r = index.get((policy, cell_id(c)))
                        v = None if r is None else r.get(metric)
                        if v is not None:
                            values[(i, j) if col_key else (0, i)] = float(v)
                if col_key:
                    rlabels = [f"{row_key}={format_value(v)}" for v in row_vals]
                    clabels = [f"{col_key}\n{format_value(v)}" for v in col_vals]
                else:
                    rlabels = [policy]
                    clabels = [f"{row_key}\n{format_value(v)}" for v in row_vals]
                suffix = "".join(f"__{k}={format_value(v)}" for k, v in fixed.items())
                path = out_dir / f"{_slug(policy)}__{metric}{_slug(suffix)}.png"
                title = f"{policy}: {metric}" + "".join(f", {k}={format_value(v)}" for k, v in fixed.items())
                plot_heatmap(values, rlabels, clabels, path, title=title, cbar_label=metric,
                             fmt=HEATMAP_FMT.get(metric, ".3g"))
                paths.append(path)
    return paths
