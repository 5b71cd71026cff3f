"""Figures of chases and experiments (matplotlib, imported lazily; needs the ``render`` extra).

Every function draws on a fresh :class:`matplotlib.figure.Figure` rendered by the Agg canvas
(no pyplot, no global backend switch, no display), writes one PNG to ``path`` (parent folders
are created) and returns ``path``. Bad input raises ``ValueError`` naming the argument.

* :func:`plot_chase`: top-down trajectories like the paper's Figs. 2 and 4;
* :func:`plot_altitude`: altitude over time like Figs. 3 and 5;
* :func:`plot_heatmap`: an annotated grid of values (the robustness sweeps);
* :func:`plot_training_curves`: evaluation returns of a training run against the paper
  controller's score.
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: Times [s] at which the paper's trajectory figures mark prey and chaser.
PAPER_MARKER_TIMES = (1, 2, 3, 7, 14, 21, 28)

_INSTALL_HINT = "pip install 'uav-chase-env[render]'"


def _figure(size: tuple[float, float]):
    try:
        from matplotlib.figure import Figure
    except ImportError as e:
        raise ImportError(f"plotting needs matplotlib, which is not installed: run {_INSTALL_HINT}") from e
    return Figure(figsize=size, dpi=120, layout="constrained")


def _save(fig, path: str | os.PathLike) -> str:
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fig.savefig(path, format="png")
    return path


def _array(value: Any, name: str, ndim: int, last: int | None = None) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric array, got {type(value).__name__}") from None
    if a.ndim != ndim or (last is not None and a.shape[-1] != last):
        want = f"(K, {last})" if last is not None else ("(K,)" if ndim == 1 else f"{ndim}-D")
        raise ValueError(f"{name} must have shape {want}, got {a.shape}")
    if a.shape[0] == 0:
        raise ValueError(f"{name} is empty")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} contains NaN or inf")
    return a


# --------------------------------------------------------------------------- trajectories
def _draw_roads(ax, road: Mapping[str, Any], x_max: float) -> None:
    """Light-grey streets of the paper grid (``scenario_options`` of ``scenario="paper"``)."""
    try:
        block, n_rows = float(road["block"]), int(road["n_rows"])
    except (KeyError, TypeError, ValueError):
        raise ValueError(
            "road must be the paper scenario's options (a mapping with 'block' and 'n_rows'), "
            f"got {road!r}"
        ) from None
    if not (block > 0 and n_rows >= 1):
        raise ValueError(f"road: need block > 0 and n_rows >= 1, got block={block}, n_rows={n_rows}")
    style = {"color": "0.86", "linewidth": 6, "solid_capstyle": "butt", "zorder": 0}
    x_end = block * math.ceil(max(x_max, block) / block)
    for i in range(n_rows):
        ax.plot([0.0, x_end], [i * block, i * block], **style)
    if n_rows > 1:
        for j in range(int(round(x_end / block)) + 1):
            ax.plot([j * block, j * block], [0.0, (n_rows - 1) * block], **style)


def plot_chase(
    prey_xy: Any,
    chaser_xyz: Any,
    dt: float,
    path: str | os.PathLike,
    marker_times: Sequence[float] = PAPER_MARKER_TIMES,
    road: Mapping[str, Any] | None = None,
    title: str = "",
) -> str:
    """Top-down chase like the paper's Figs. 2/4.

    Thick black prey path, thin chaser path; filled circles mark the prey and unfilled circles
    the chaser at ``marker_times`` (labelled in seconds; times past the end are skipped).

    Args:
        prey_xy: ``(K, 2)`` prey positions [m], sample ``k`` at time ``k * dt``.
        chaser_xyz: ``(K, 3)`` (or ``(K, 2)``) chaser positions [m], same sampling.
        dt: sampling time [s].
        path: PNG to write.
        marker_times: times [s] of the markers.
        road: ``scenario_options`` of the paper road grid (``block``, ``n_rows``) to draw the
            streets underneath, or ``None``.
        title: figure title.

    Returns:
        ``path``.
    """
    prey = _array(prey_xy, "prey_xy", 2, 2)
    ch = _array(chaser_xyz, "chaser_xyz", 2)
    if ch.shape[1] not in (2, 3):
        raise ValueError(f"chaser_xyz must have shape (K, 3) or (K, 2), got {ch.shape}")
    if ch.shape[0] != prey.shape[0]:
        raise ValueError(
            f"prey_xy and chaser_xyz must have the same length, got {prey.shape[0]} and {ch.shape[0]}"
        )
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
    times = _array(list(marker_times), "marker_times", 1) if len(marker_times) else np.zeros(0)

    fig = _figure((8.0, 4.6))
    ax = fig.add_subplot()
    if road is not None:
        _draw_roads(ax, road, float(max(prey[:, 0].max(), ch[:, 0].max())))
    ax.plot(prey[:, 0], prey[:, 1], color="black", linewidth=2.6, label="prey (ground vehicle)", zorder=2)
    ax.plot(ch[:, 0], ch[:, 1], color="tab:blue", linewidth=0.9, label="chaser (UAV)", zorder=3)
    k_end = prey.shape[0] - 1
    for tm in times:
        k = int(round(tm / dt))
        if k < 0 or k > k_end:
            continue
        ax.plot(*prey[k], "o", color="black", markersize=7, zorder=4)
        ax.plot(*ch[k, :2], "o", markerfacecolor="white", markeredgecolor="tab:blue",
                markeredgewidth=1.4, markersize=9, zorder=5)
        ax.annotate(f"{tm:g} s", prey[k], xytext=(6, -12), textcoords="offset points", fontsize=8)
    ax.plot([], [], "o", color="black", label="prey at marked times")
    ax.plot([], [], "o", markerfacecolor="white", markeredgecolor="tab:blue", label="chaser at marked times")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, color="0.93", zorder=-1)
    ax.legend(loc="best", fontsize=8, framealpha=0.9)
    if title:
        ax.set_title(title)
    return _save(fig, path)


def plot_altitude(
    t: Any,
    z: Any,
    path: str | os.PathLike,
    title: str = "",
    paper_band: tuple[float, float] | None = None,
) -> str:
    """Chaser altitude over time like the paper's Figs. 3/5.

    Args:
        t: ``(K,)`` times [s].
        z: ``(K,)`` altitudes [m].
        path: PNG to write.
        title: figure title.
        paper_band: ``(low, high)`` altitude range the paper reports [m] (e.g. ``(30.0, 30.7)``
            for the hover chaser), drawn as a shaded band; ``None`` for none.

    Returns:
        ``path``.
    """
    tt = _array(t, "t", 1)
    zz = _array(z, "z", 1)
    if tt.shape != zz.shape:
        raise ValueError(f"t and z must have the same length, got {tt.shape[0]} and {zz.shape[0]}")
    fig = _figure((7.0, 3.4))
    ax = fig.add_subplot()
    if paper_band is not None:
        band = _array(paper_band, "paper_band", 1)
        if band.shape != (2,) or band[0] > band[1]:
            raise ValueError(f"paper_band must be (low, high) with low <= high, got {tuple(paper_band)}")
        ax.axhspan(band[0], band[1], color="tab:orange", alpha=0.25, linewidth=0,
                   label=f"paper: {band[0]:g} to {band[1]:g} m")
    ax.plot(tt, zz, color="tab:blue", linewidth=1.4, label="chaser altitude")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("altitude [m]")
    lo, hi = float(zz.min()), float(zz.max())
    if paper_band is not None:
        lo, hi = min(lo, float(band[0])), max(hi, float(band[1]))
    pad = max(0.5, 0.1 * (hi - lo))
    ax.set_ylim(lo - pad, hi + pad)
    ax.grid(True, color="0.9")
    ax.legend(loc="best", fontsize=8)
    if title:
        ax.set_title(title)
    return _save(fig, path)


# --------------------------------------------------------------------------- heatmaps
def plot_heatmap(
    values: Any,
    row_labels: Sequence[Any],
    col_labels: Sequence[Any],
    path: str | os.PathLike,
    title: str = "",
    cbar_label: str = "",
    fmt: str = ".2f",
) -> str:
    """An annotated heatmap (e.g. a robustness sweep: rows = one parameter, columns = another).

    Args:
        values: ``(R, C)`` numbers; NaN cells are drawn blank and annotated ``n/a``.
        row_labels: ``R`` labels (top to bottom).
        col_labels: ``C`` labels (left to right).
        path: PNG to write.
        title: figure title.
        cbar_label: colour bar label.
        fmt: format spec of the cell annotations (``format(value, fmt)``).

    Returns:
        ``path``.
    """
    try:
        v = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"values must be a numeric 2-D array, got {type(values).__name__}") from None
    if v.ndim != 2 or v.size == 0:
        raise ValueError(f"values must be a non-empty 2-D array, got shape {v.shape}")
    if len(row_labels) != v.shape[0] or len(col_labels) != v.shape[1]:
        raise ValueError(
            f"labels do not match values {v.shape}: {len(row_labels)} row labels, "
            f"{len(col_labels)} column labels"
        )
    try:
        format(1.0, fmt)
    except ValueError:
        raise ValueError(f"fmt {fmt!r} is not a valid format spec for a float") from None
    finite = v[np.isfinite(v)]
    if np.isinf(v).any():
        raise ValueError("values contains inf")
    r, c = v.shape
    fig = _figure((max(4.0, 1.0 + 0.9 * c), max(3.0, 1.0 + 0.55 * r)))
    ax = fig.add_subplot()
    masked = np.ma.masked_invalid(v)
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if lo == hi:
        lo, hi = lo - 0.5, hi + 0.5
    im = ax.imshow(masked, cmap="viridis", vmin=lo, vmax=hi, aspect="auto")
    cmap = im.get_cmap()
    for i in range(r):
        for j in range(c):
            x = v[i, j]
            if not np.isfinite(x):
                ax.text(j, i, "n/a", ha="center", va="center", fontsize=8, color="0.3")
                continue
            rgb = cmap((x - lo) / (hi - lo))[:3]
            lum = 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]
            ax.text(j, i, format(x, fmt), ha="center", va="center", fontsize=8,
                    color="black" if lum > 0.5 else "white")
    ax.set_xticks(range(c), [str(s) for s in col_labels])
    ax.set_yticks(range(r), [str(s) for s in row_labels])
    cb = fig.colorbar(im, ax=ax)
    if cbar_label:
        cb.set_label(cbar_label)
    if title:
        ax.set_title(title)
    return _save(fig, path)


# --------------------------------------------------------------------------- training curves
REFERENCE_FILES = ("reference.json", "eval.json")


def read_reference(run_dir: str | os.PathLike) -> float | None:
    """The paper controller's mean return recorded in a run folder, or ``None``.

    Looks in ``RUN_DIR/reference.json`` then ``RUN_DIR/eval.json`` for a top-level
    ``"paper_mean_return"`` number; the first file that has one wins.

    Raises:
        ValueError: if one of these files exists but is not valid JSON, or holds a
            ``paper_mean_return`` that is not a finite number.
    """
    for name in REFERENCE_FILES:
        p = os.path.join(os.fspath(run_dir), name)
        if not os.path.isfile(p):
            continue
        try:
            with open(p, encoding="utf-8") as fh:
                data = json.load(fh)
        except (OSError, json.JSONDecodeError) as e:
            raise ValueError(f"{p}: not readable JSON ({e})") from None
        if isinstance(data, dict) and "paper_mean_return" in data:
            val = data["paper_mean_return"]
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
                raise ValueError(f"{p}: paper_mean_return must be a finite number, got {val!r}")
            return float(val)
    return None


def load_evaluations(run_dir: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """``(timesteps (n,), results (n, n_episodes))`` from ``RUN_DIR/evaluations.npz``.

    Raises:
        ValueError: if the file is missing, unreadable, or lacks consistent ``timesteps`` /
            ``results`` arrays.
    """
    p = os.path.join(os.fspath(run_dir), "evaluations.npz")
    if not os.path.isfile(p):
        raise ValueError(
            f"no evaluations.npz in {os.fspath(run_dir)!r}: train with an EvalCallback "
            "(log_path=RUN_DIR) to record the evaluation returns"
        )
    try:
        with np.load(p) as data:
            if "timesteps" not in data or "results" not in data:
                found = sorted(data.files)
                raise ValueError(f"{p}: expected arrays 'timesteps' and 'results', found {found}")
            steps = np.asarray(data["timesteps"], dtype=np.float64).reshape(-1)
            res = np.asarray(data["results"], dtype=np.float64)
    except (OSError, EOFError, zipfile.BadZipFile) as e:
        raise ValueError(f"{p}: not a readable .npz file ({e})") from None
    except ValueError as e:  # numpy's own (pickled data, a bad array header): name the file
        if str(e).startswith(p):
            raise
        raise ValueError(f"{p}: not a readable .npz file ({e})") from None
    if res.ndim == 1:
        res = res[:, None]
    if res.ndim != 2 or res.shape[0] != steps.shape[0] or steps.shape[0] == 0:
        raise ValueError(
            f"{p}: results must be (n_evals, n_episodes) with n_evals = len(timesteps) >= 1, got "
            f"timesteps {steps.shape} and results {res.shape}"
        )
    return steps, res


def plot_training_curves(run_dir: str | os.PathLike, path: str | os.PathLike, title: str = "") -> str:
    """Evaluation return over training steps, with the paper controller as a reference line.

    File format (the contract with the training code):

    * ``RUN_DIR/evaluations.npz`` (required): Stable-Baselines3 ``EvalCallback`` output,
      ``timesteps`` ``(n_evals,)`` and ``results`` ``(n_evals, n_episodes)`` episode returns
      (other arrays such as ``ep_lengths`` are ignored);
    * ``RUN_DIR/reference.json`` or ``RUN_DIR/eval.json`` (optional): a JSON object with
      ``"paper_mean_return": float``, the paper controller's mean return on the same
      evaluation episodes; drawn as a dashed horizontal line. Missing file or key: no line.

    The curve is the mean over episodes with a band of +- one standard deviation.

    Args:
        run_dir: the run folder.
        path: PNG to write.
        title: figure title (default: the run folder's name).

    Returns:
        ``path``.

    Raises:
        ValueError: see :func:`load_evaluations` and :func:`read_reference`.
    """
    steps, res = load_evaluations(run_dir)
    ref = read_reference(run_dir)
    mean, std = res.mean(axis=1), res.std(axis=1)
    fig = _figure((7.0, 3.8))
    ax = fig.add_subplot()
    ax.fill_between(steps, mean - std, mean + std, color="tab:blue", alpha=0.2, linewidth=0,
                    label="+- 1 std over episodes")
    ax.plot(steps, mean, color="tab:blue", marker="o" if steps.size < 30 else None, markersize=3,
            linewidth=1.5, label=f"learned policy (mean of {res.shape[1]} episodes)")
    if ref is not None:
        ax.axhline(ref, color="black", linestyle="--", linewidth=1.2, label=f"paper controller ({ref:.1f})")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("evaluation return")
    ax.grid(True, color="0.9")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or os.path.basename(os.path.normpath(os.fspath(run_dir))))
    return _save(fig, path)
