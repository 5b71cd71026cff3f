"""Pure NumPy geometry of the top-down view: the camera transform and the ground map.

Nothing here imports pygame, so it is cheap to import and easy to test.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Half the drawn width of a street [m] (a two-lane road).
ROAD_HALF_WIDTH = 4.0
#: Distance from a street's centre line to the buildings of a block [m].
BUILDING_SETBACK = 9.0


@dataclass(frozen=True)
class View:
    """A window of the ground of ``width_m`` metres across, centred on ``center`` (world).

    Pixels: x to the right (east), y downwards (so world north is up on screen).

    Attributes:
        center: ``(2,)`` world point at the middle of the image [m].
        px_per_m: scale [px/m].
        width, height: image size [px].
    """

    center: tuple[float, float]
    px_per_m: float
    width: int
    height: int

    @classmethod
    def following(cls, center_xy: np.ndarray, width_m: float, width: int, height: int) -> View:
        """The view of ``width_m`` metres across centred on ``center_xy``."""
        c = np.asarray(center_xy, dtype=np.float64)
        return cls((float(c[0]), float(c[1])), width / float(width_m), int(width), int(height))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """World ``(x_min, y_min, x_max, y_max)`` of the image [m]."""
        hw, hh = 0.5 * self.width / self.px_per_m, 0.5 * self.height / self.px_per_m
        cx, cy = self.center
        return cx - hw, cy - hh, cx + hw, cy + hh

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """Pixel coordinates ``(..., 2)`` (float) of world points ``(..., 2)``."""
        p = np.asarray(xy, dtype=np.float64)
        out = np.empty(p.shape, dtype=np.float64)
        out[..., 0] = 0.5 * self.width + (p[..., 0] - self.center[0]) * self.px_per_m
        out[..., 1] = 0.5 * self.height - (p[..., 1] - self.center[1]) * self.px_per_m
        return out

    def contains(self, xy: np.ndarray, margin_px: float = 0.0) -> bool:
        """Whether world point ``xy`` is on the image, at least ``margin_px`` from its edges."""
        px = self.to_px(np.asarray(xy, dtype=np.float64)[:2])
        return bool(
            margin_px <= px[0] <= self.width - margin_px and margin_px <= px[1] <= self.height - margin_px
        )

    def edge_point(self, xy: np.ndarray, margin_px: float) -> tuple[np.ndarray, float]:
        """Where the ray from the image centre to off-image point ``xy`` leaves the image.

        Returns:
            The pixel point ``margin_px`` inside the border on that ray, and the ray's screen
            angle [rad] (0 = right, positive = clockwise on screen, i.e. ``atan2(dy_px, dx_px)``).
        """
        px = self.to_px(np.asarray(xy, dtype=np.float64)[:2])
        c = np.array([0.5 * self.width, 0.5 * self.height])
        d = px - c
        ang = math.atan2(d[1], d[0])
        hx, hy = 0.5 * self.width - margin_px, 0.5 * self.height - margin_px
        s = min(hx / abs(d[0]) if d[0] else math.inf, hy / abs(d[1]) if d[1] else math.inf)
        return c + d * min(s, 1.0), ang


def nice_length(target_m: float) -> float:
    """The round length (1, 2, 2.5, 4 or 5 times a power of ten) closest below ``target_m``."""
    if target_m <= 0:
        raise ValueError(f"target_m must be > 0, got {target_m}")
    exp = 10.0 ** math.floor(math.log10(target_m))
    for f in (5.0, 4.0, 2.5, 2.0, 1.0):
        if f * exp <= target_m:
            return f * exp
    return exp  # pragma: no cover - unreachable: 1 * exp <= target_m always


def grid_lines(bounds: tuple[float, float, float, float], spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """World coordinates of the vertical (x = const) and horizontal (y = const) grid lines in view."""
    x0, y0, x1, y1 = bounds
    xs = np.arange(math.ceil(x0 / spacing), math.floor(x1 / spacing) + 1) * spacing
    ys = np.arange(math.ceil(y0 / spacing), math.floor(y1 / spacing) + 1) * spacing
    return xs, ys


@dataclass(frozen=True)
class RoadGrid:
    """The paper scenario's street grid (see ``uav_chase_env.core.scenarios.paper_tracks``).

    East-west streets at ``y = i * block`` for ``i < n_rows`` run from the west edge ``x = 0``
    eastwards without end; north-south streets at ``x = j * block`` (``j >= 0``) join the
    lowest and the highest of them.
    """

    block: float
    n_rows: int

    @classmethod
    def from_options(cls, options: Mapping[str, Any]) -> RoadGrid:
        """The grid of validated ``scenario_options`` of the ``paper`` scenario."""
        return cls(float(options["block"]), int(options["n_rows"]))

    @property
    def top(self) -> float:
        """y of the northernmost street [m]."""
        return (self.n_rows - 1) * self.block

    def streets(self, bounds: tuple[float, float, float, float]) -> list[tuple[float, float, float, float]]:
        """Street centre-line segments ``(x0, y0, x1, y1)`` overlapping ``bounds`` [m], clipped."""
        bx0, by0, bx1, by1 = bounds
        pad = ROAD_HALF_WIDTH
        out: list[tuple[float, float, float, float]] = []
        if bx1 < -pad:
            return out
        xa, xb = max(0.0, bx0 - pad), bx1 + pad
        for i in range(self.n_rows):
            y = i * self.block
            if by0 - pad <= y <= by1 + pad:
                out.append((xa, y, xb, y))
        if self.n_rows > 1:
            ya, yb = max(0.0, by0 - pad), min(self.top, by1 + pad)
            if ya <= yb:
                j0 = max(0, math.ceil((bx0 - pad) / self.block))
                j1 = math.floor((bx1 + pad) / self.block)
                for j in range(j0, j1 + 1):
                    out.append((j * self.block, ya, j * self.block, yb))
        return out

    def blocks(self, bounds: tuple[float, float, float, float]) -> list[tuple[float, float, float, float]]:
        """Building footprints ``(x0, y0, x1, y1)`` between the streets, overlapping ``bounds``."""
        bx0, by0, bx1, by1 = bounds
        s = BUILDING_SETBACK
        out: list[tuple[float, float, float, float]] = []
        if self.block <= 2 * s:
            return out
        j0 = max(0, math.floor(bx0 / self.block))
        j1 = math.floor(bx1 / self.block)
        i0 = max(0, math.floor(by0 / self.block))
        i1 = min(self.n_rows - 2, math.floor(by1 / self.block))
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                out.append((j * self.block + s, i * self.block + s,
                            (j + 1) * self.block - s, (i + 1) * self.block - s))
        return out
