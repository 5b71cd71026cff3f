"""Buildings that hide the prey: the road grid's blocks as boxes, and the line-of-sight test.

With ``occlusion=True`` the ``paper`` scenario's road grid (``core.scenarios``) gets one
axis-aligned box per block between its streets: east-west streets at ``y = i * block`` for
``i < n_rows``, north-south streets at ``x = j * block`` for ``j >= 0``, the box of block
``(i, j)`` (row ``i < n_rows - 1``, column ``j < cols``) set back ``setback`` m from the four
street centre lines, for every block the prey can reach in an episode (``cols = ceil(L dt v_max
/ block) + 1`` columns east of the west edge). The setback is ``BUILDING_SETBACK`` or, for wide
turns, enough to clear the prey's quarter-circle turns (which cut a corner by ``R (1 -
1/sqrt 2)``, ``R = v_turn^2 / accel``) by ``TURN_CLEARANCE``: the streets stay open. Box ``k =
i cols + j``. Footprints are fixed by the config; heights are drawn per episode, uniform on
``building_height_range``, from their own random stream (``rng.Stream.BUILDINGS``), so adding
buildings shifts no other draw. Other scenarios have no road grid and get no buildings.

The prey is in line of sight when the segment from the camera to the prey (on the ground)
enters no box: :func:`segment_hits_box_cols` is the slab test of one segment against one box,
and :func:`line_of_sight_cols` runs it over the boxes of the grid cells that the part of the
segment below the tallest roof can cross (a handful), in column form (``core.ops``) for both
drivers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

#: Distance from a street's centre line to the buildings of a block [m] (a two-lane street
#: and its sidewalks).
BUILDING_SETBACK = 9.0

#: Least gap between a building and the prey's turning path [m] (the prey is a car, not a point).
TURN_CLEARANCE = 1.0

#: Smallest |direction| of a segment axis in the slab test [m]: a segment parallel to a slab
#: gets parameter bounds of +-1e12 or so instead of a division by zero.
_TINY = 1e-12

#: Columns of a box: x_min, y_min, x_max, y_max [m], height [m].
BOX_COLS = 5


class Grid(NamedTuple):
    """The blocks that carry buildings (``rows = cols = 0``: none)."""

    block: float  # block pitch [m]
    setback: float  # [m]
    rows: int
    cols: int


def grid_setback(options: Mapping[str, Any]) -> float:
    """Setback [m] of the buildings from the street centre lines of a ``paper`` grid."""
    radius = options["v_turn"] ** 2 / options["accel"]
    return max(BUILDING_SETBACK, radius * (1.0 - 1.0 / math.sqrt(2.0)) + TURN_CLEARANCE)


def grid_of(cfg) -> Grid:
    """The config's building grid (empty without ``occlusion`` or outside ``"paper"``)."""
    if not cfg.occlusion or cfg.scenario != "paper":
        return Grid(1.0, 0.0, 0, 0)
    opt = cfg.scenario_options
    block, setback = float(opt["block"]), grid_setback(opt)
    if block <= 2 * setback:  # the streets fill the blocks
        return Grid(1.0, 0.0, 0, 0)
    cols = math.ceil(cfg.n_samples * cfg.dt * opt["v_max"] / block) + 1
    return Grid(block, setback, int(opt["n_rows"]) - 1, cols)


def block_footprints(block: float, n_rows: int, setback: float, j0: int, j1: int, i0: int = 0,
                     i1: int | None = None) -> np.ndarray:
    """Footprints ``(K, 4)`` ``[x_min, y_min, x_max, y_max]`` [m] of the blocks of columns
    ``j0 .. j1`` and rows ``i0 .. i1`` of a grid of ``n_rows`` east-west streets (clipped to
    the grid: ``j >= 0``, ``0 <= i <= n_rows - 2``), row by row."""
    i1 = n_rows - 2 if i1 is None else min(i1, n_rows - 2)
    i0, j0 = max(i0, 0), max(j0, 0)
    if block <= 2 * setback or i1 < i0 or j1 < j0:
        return np.zeros((0, 4))
    i, j = np.meshgrid(np.arange(i0, i1 + 1), np.arange(j0, j1 + 1), indexing="ij")
    i, j = i.ravel().astype(np.float64), j.ravel().astype(np.float64)
    return np.stack([j * block + setback, i * block + setback,
                     (j + 1) * block - setback, (i + 1) * block - setback], -1)


def footprints(grid: Grid) -> np.ndarray:
    """Footprints ``(K, 4)`` of the grid's boxes, box ``k = i cols + j`` (the arithmetic of
    :func:`line_of_sight_cols`)."""
    return block_footprints(grid.block, grid.rows + 1, grid.setback, 0, grid.cols - 1)


def height_cols(p, u):
    """A building height [m] from a uniform ``u`` on [0, 1) (``building_height_range``)."""
    return p.bld_h_lo + (p.bld_h_hi - p.bld_h_lo) * u


def boxes(footprints_: np.ndarray, heights: np.ndarray) -> np.ndarray:
    """Boxes ``(..., K, 5)`` ``[x_min, y_min, x_max, y_max, height]`` from footprints ``(K, 4)``
    and heights ``(..., K)``."""
    fp = np.broadcast_to(footprints_, heights.shape + (4,))
    return np.concatenate([fp, heights[..., None]], axis=-1)


def segment_hits_box_cols(xp, cx, cy, cz, px, py, x0, y0, x1, y1, h):
    """Whether the segment from the camera ``(cx, cy, cz)`` (``cz > 0``) to the ground point
    ``(px, py, 0)`` passes through the inside of the box ``[x0, x1] x [y0, y1] x [0, h]``.

    The slab test: the segment is ``c + t (p - c)``, ``t`` in ``[0, 1]``; each axis admits an
    interval of ``t`` and the segment enters the box if their intersection has positive length
    (grazing an edge or a face does not block).
    """
    dx = px - cx
    dy = py - cy
    sx = xp.where(dx < 0.0, xp.minimum(dx, -_TINY), xp.maximum(dx, _TINY))
    sy = xp.where(dy < 0.0, xp.minimum(dy, -_TINY), xp.maximum(dy, _TINY))
    ax = (x0 - cx) / sx
    bx = (x1 - cx) / sx
    ay = (y0 - cy) / sy
    by = (y1 - cy) / sy
    # z(t) = cz (1 - t) <= h  <=>  t >= 1 - h / cz; z >= 0 holds on the whole segment.
    lo = xp.maximum(xp.maximum(xp.minimum(ax, bx), xp.minimum(ay, by)), xp.maximum(1.0 - h / cz, 0.0))
    hi = xp.minimum(xp.minimum(xp.maximum(ax, bx), xp.maximum(ay, by)), 1.0)
    return lo < hi


def line_of_sight_cols(xp, p, cx, cy, cz, px, py, heights):
    """Whether the segment from the camera ``(cx, cy, cz)`` to the ground point ``(px, py)``
    clears every building.

    Only the part of the segment below the tallest possible roof (``t >= 1 - h_max / cz``) can
    enter a box, so only the boxes of the grid cells its planar bounding box covers are tested
    (with NumPy columns, the cells any sub-env's segment covers: the slab test is exact, so
    testing more boxes changes nothing).

    Args:
        heights: the episode's heights, ``heights[k]`` the column (or value) of box ``k``.
    """
    t0 = xp.maximum(1.0 - p.bld_h_hi / cz, 0.0)
    qx = cx + t0 * (px - cx)
    qy = cy + t0 * (py - cy)
    j0, j1 = xp.span(xp.minimum(qx, px) / p.bld_block, xp.maximum(qx, px) / p.bld_block)
    i0, i1 = xp.span(xp.minimum(qy, py) / p.bld_block, xp.maximum(qy, py) / p.bld_block)
    j0, i0 = max(j0, 0), max(i0, 0)
    j1, i1 = min(j1, p.bld_cols - 1), min(i1, p.bld_rows - 1)
    blocked = False
    for i in range(i0, i1 + 1):
        y0 = i * p.bld_block + p.bld_setback
        y1 = (i + 1) * p.bld_block - p.bld_setback
        for j in range(j0, j1 + 1):
            x0 = j * p.bld_block + p.bld_setback
            x1 = (j + 1) * p.bld_block - p.bld_setback
            blocked = blocked | segment_hits_box_cols(xp, cx, cy, cz, px, py, x0, y0, x1, y1,
                                                      heights[i * p.bld_cols + j])
    return xp.where(blocked, False, True)
