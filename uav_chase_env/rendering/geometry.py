"""Pure NumPy geometry of the top-down view: the camera transform and the ground map.

Nothing here imports pygame, so it is cheap to import and easy to test.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_chase_env.core.buildings import BUILDING_SETBACK, block_footprints, grid_setback

__all__ = ["BUILDING_SETBACK", "ROAD_HALF_WIDTH", "RoadGrid", "View", "footprint_polygon", "grid_lines",
           "nice_length"]

#: Half the drawn width of a street [m] (a two-lane road).
ROAD_HALF_WIDTH = 4.0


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
    setback: float = BUILDING_SETBACK

    @classmethod
    def from_options(cls, options: Mapping[str, Any]) -> RoadGrid:
        """The grid of validated ``scenario_options`` of the ``paper`` scenario (its buildings
        where ``core.buildings`` puts them)."""
        return cls(float(options["block"]), int(options["n_rows"]), grid_setback(options))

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
        fp = block_footprints(self.block, self.n_rows, self.setback, math.floor(bx0 / self.block),
                              math.floor(bx1 / self.block), math.floor(by0 / self.block),
                              math.floor(by1 / self.block))
        return [tuple(row) for row in fp.tolist()]


def footprint_polygon(camera_pos: np.ndarray, boresight: np.ndarray, fov_deg: float, far: float,
                      n: int = 96) -> np.ndarray:
    """The ground footprint of a camera cone as a polygon ``(n, 2)`` [m].

    The cone's rim rays ``cos(a) b + sin(a) (cos(phi) e1 + sin(phi) e2)`` (``a = fov / 2``,
    ``e1, e2`` orthonormal to the boresight ``b``) meet the ground on the cone's conic: a circle
    for a nadir camera, an ellipse when tilted, an open parabola/hyperbola once the rim reaches
    the horizon. Rays that meet the ground farther than ``far`` metres from the point beneath
    the camera, or never, are clipped to ``far`` along their ground direction, which closes the
    open conics.

    Args:
        camera_pos: ``(3,)`` camera position [m] (altitude > 0).
        boresight: ``(3,)`` unit boresight.
        fov_deg: full cone angle [deg].
        far: clipping distance [m].
        n: polygon vertices.
    """
    c = np.asarray(camera_pos, dtype=np.float64)
    b = np.asarray(boresight, dtype=np.float64)
    helper = np.array([1.0, 0.0, 0.0]) if abs(b[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(b, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(b, e1)
    half = math.radians(fov_deg) / 2.0
    phi = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    rays = (math.cos(half) * b[None] + math.sin(half) * (np.cos(phi)[:, None] * e1[None]
                                                        + np.sin(phi)[:, None] * e2[None]))
    down = -rays[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(down > 0, c[2] / down * np.hypot(rays[:, 0], rays[:, 1]), np.inf)
    horiz = rays[:, :2] / np.maximum(np.hypot(rays[:, 0], rays[:, 1]), 1e-12)[:, None]
    return c[None, :2] + horiz * np.minimum(reach, far)[:, None]
