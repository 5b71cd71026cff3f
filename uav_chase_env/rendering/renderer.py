"""Top-down pygame view of a chase: road map, prey, measurements, prediction, chaser, footprint.

The renderer draws the geometry on a canvas ``supersample`` times larger than the output and
smooth-scales it down (cheap anti-aliasing for every shape), then writes the text at the
output resolution so it stays sharp. ``rgb_array`` never initialises pygame's video system,
so it needs no display and leaves ``SDL_VIDEODRIVER`` alone; ``human`` opens a window.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uav_chase_env.config import ChaseConfig
from uav_chase_env.rendering._pygame import import_pygame
from uav_chase_env.rendering.frame import check_frame
from uav_chase_env.rendering.geometry import (
    ROAD_HALF_WIDTH,
    RoadGrid,
    View,
    footprint_polygon,
    grid_lines,
    nice_length,
)

RENDER_MODES = ("rgb_array", "human")

# Palette (RGB). Chosen to stay distinguishable after GIF quantisation.
GROUND = (233, 229, 218)
NEUTRAL_GROUND = (226, 231, 222)
GRID_MINOR = (212, 218, 208)
GRID_MAJOR = (190, 197, 186)
BUILDING = (208, 199, 184)
BUILDING_EDGE = (186, 176, 160)
#: Real buildings (``occlusion=True``) are shaded from LOW_BUILDING to TALL_BUILDING by height.
LOW_BUILDING = (200, 190, 172)
TALL_BUILDING = (104, 92, 80)
BLOCKED_SIGHT = (210, 40, 40)
ROAD = (160, 160, 158)
ROAD_LINE = (236, 236, 230)
PREY = (15, 15, 15)
MEAS = (236, 128, 20)
PRED = (196, 0, 180)
CHASER = (25, 80, 200)
IN_VIEW = (30, 160, 60)
OUT_OF_VIEW = (210, 40, 40)
TEXT = (25, 25, 25)
PANEL = (255, 255, 255, 205)

# Chaser trail length cap (points): a 40 s chase at 10 Hz is 400; this bounds memory for
# arbitrarily long runs without affecting the default episode.
MAX_TRAIL = 5000


class ChaseRenderer:
    """Draw frames (see :mod:`uav_chase_env.rendering.frame`) of one chase.

    Args:
        config: the env's :class:`ChaseConfig` (airframe, scenario, map, ``dt``, altitude band).
        render_mode: ``"rgb_array"`` (``render`` returns an ``(height, width, 3)`` uint8 array)
            or ``"human"`` (a window, paced at ``1 / dt`` frames per second; returns ``None``).
        width, height: output size [px].
        view_width_m: ground distance across the image [m]; the view follows the chaser and
            widens when the camera footprint would not fit (its diameter stays within 80 % of
            the image height).
        supersample: drawing resolution factor (1 = no anti-aliasing, faster).
        inset_m: ground size of the close-up around the true prey [m] (top right); ``0`` for
            no close-up.

    Raises:
        ValueError: on an unknown ``render_mode`` or a bad size.
        RenderDependencyMissing: (an ``ImportError``) when pygame is not installed.
        RuntimeError: for ``"human"`` when no display can be opened.
    """

    def __init__(
        self,
        config: ChaseConfig,
        render_mode: str,
        width: int = 640,
        height: int = 400,
        view_width_m: float = 220.0,
        supersample: int = 2,
        inset_m: float = 40.0,
    ) -> None:
        if render_mode not in RENDER_MODES:
            raise ValueError(f"invalid render_mode={render_mode!r}: must be one of {list(RENDER_MODES)}")
        for name, v, lo in (("width", width, 64), ("height", height, 64), ("supersample", supersample, 1)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"invalid {name}={v!r}: must be an integer >= {lo}")
        if not (isinstance(view_width_m, (int, float)) and math.isfinite(view_width_m) and view_width_m > 0):
            raise ValueError(f"invalid view_width_m={view_width_m!r}: must be a finite number > 0")
        if not (isinstance(inset_m, (int, float)) and math.isfinite(inset_m) and inset_m >= 0):
            raise ValueError(f"invalid inset_m={inset_m!r}: must be a finite number >= 0 (0 = no close-up)")
        self._pg = import_pygame()
        self.config = config
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        self.view_width_m = float(view_width_m)
        self.ss = int(supersample)
        self.fps = max(1, int(round(1.0 / config.dt)))
        self.road = RoadGrid.from_options(config.scenario_options) if config.scenario == "paper" else None
        self.fixed_wing = config.airframe == "fixed_wing"
        pg = self._pg
        pg.font.init()
        self._font = pg.font.Font(None, max(12, round(self.height / 17)))
        self._small = pg.font.Font(None, max(10, round(self.height / 23)))
        w2, h2 = self.width * self.ss, self.height * self.ss
        self._canvas = pg.Surface((w2, h2), 0, 32)
        self._out = pg.Surface((self.width, self.height), 0, 32)
        self.inset_m = float(inset_m)
        self.inset_px = round(0.36 * min(self.width, self.height)) if inset_m > 0 else 0
        if self.inset_px:
            self._inset_canvas = pg.Surface((self.inset_px * self.ss,) * 2, 0, 32)
            self._inset = pg.Surface((self.inset_px,) * 2, 0, 32)
        self._window = None
        self._clock = None
        self._window_closed = False
        self.reset()

    # ------------------------------------------------------------------ lifecycle
    def reset(self) -> None:
        """Forget the trails (called by the env on reset)."""
        # Trails are lists of segments: a gap in the rendered steps starts a new segment, so
        # sparse render() calls never draw straight chords across the skipped steps.
        self._chaser_trail: list[list[tuple[float, float]]] = []
        self._prey_trail: list[list[tuple[float, float]]] = []
        self._n_trail = 0
        self._last_t = -math.inf
        self._heading = 0.0
        self._prey_heading = 0.0

    def close(self) -> None:
        """Close the window (if one is open). Safe to call more than once."""
        if self._window is not None:
            self._pg.display.quit()
            self._window = None
            self._clock = None

    # ------------------------------------------------------------------ drawing
    def render(self, frame: dict[str, Any]) -> np.ndarray | None:
        """Draw ``frame``: an ``(H, W, 3)`` uint8 array for ``rgb_array``, ``None`` for ``human``."""
        check_frame(frame)
        self._update_trails(frame)
        self._draw(frame)
        if self.render_mode == "rgb_array":
            # Row-major RGB bytes: the same pixels as transposing surfarray.pixels3d, faster.
            buf = self._pg.image.tobytes(self._out, "RGB")
            return np.frombuffer(buf, dtype=np.uint8).reshape(self.height, self.width, 3).copy()
        self._show()
        return None

    def _update_trails(self, frame: dict[str, Any]) -> None:
        t = float(frame.get("t", self._last_t + 1.0))
        if t < self._last_t:  # a new episode without reset(): start the trails afresh
            self.reset()
        if t > self._last_t:
            c = np.asarray(frame["chaser_pos"], dtype=np.float64)
            p = np.asarray(frame["prey_pos"], dtype=np.float64)
            if not self._chaser_trail or t - self._last_t > 1.5 * self.config.dt:
                self._chaser_trail.append([])
                self._prey_trail.append([])
            self._chaser_trail[-1].append((float(c[0]), float(c[1])))
            self._prey_trail[-1].append((float(p[0]), float(p[1])))
            self._n_trail += 1
            if self._n_trail > MAX_TRAIL:  # drop the oldest segment
                self._n_trail -= len(self._chaser_trail[0])
                del self._chaser_trail[0], self._prey_trail[0]
            self._last_t = t

    def _draw(self, f: dict[str, Any]) -> None:
        s = self.ss
        chaser = np.asarray(f["chaser_pos"], dtype=np.float64)
        prey = np.asarray(f["prey_pos"], dtype=np.float64)[:2]
        width_m = max(self.view_width_m, 2.5 * float(f["fov_radius"]) * self.width / self.height)
        view = View.following(chaser[:2], width_m, self.width * s, self.height * s)
        track = f.get("prey_track")
        if track is not None and "step" in f:
            prey_segments = [np.asarray(track, dtype=np.float64)[: int(f["step"]) + 1]]
        else:
            prey_segments = [np.asarray(seg) for seg in self._prey_trail]
        self._draw_scene(self._canvas, view, f, chaser, prey, prey_segments)
        self._pg.transform.smoothscale(self._canvas, (self.width, self.height), self._out)
        if self.inset_px:
            # Close-up around the true prey: at the main scale the measurements, the prediction
            # and the vehicle sit within a few pixels of each other.
            iview = View.following(prey, self.inset_m, self.inset_px * s, self.inset_px * s)
            self._draw_scene(self._inset_canvas, iview, f, chaser, prey, prey_segments)
            self._pg.transform.smoothscale(self._inset_canvas, (self.inset_px, self.inset_px), self._inset)
        self._draw_text(self._out, f, chaser, prey, view)

    def _draw_scene(self, canvas, view: View, f: dict[str, Any], chaser: np.ndarray, prey: np.ndarray,
                    prey_segments: list[np.ndarray]) -> None:
        pg, s = self._pg, self.ss
        self._draw_ground(canvas, view, f.get("buildings"))

        # Camera footprint (translucent fill, solid rim) under everything that moves. The
        # translucent layer only covers the disc's bounding box: a full-canvas alpha blit would
        # cost more than the rest of the frame.
        colour = IN_VIEW if f["in_fov"] else OUT_OF_VIEW
        centre = view.to_px(chaser[:2])
        bore = f.get("camera_dir")
        if bore is not None and tuple(np.asarray(bore, dtype=np.float64)) != (0.0, 0.0, -1.0):
            # A tilted cone: its true ground conic, clipped a view's diagonal away.
            x0, y0, x1, y1 = view.bounds
            far = math.hypot(x1 - x0, y1 - y0)
            poly = view.to_px(footprint_polygon(chaser, bore, float(f.get("fov_deg", self.config.fov_deg)),
                                                far))
            self._translucent_polygon(canvas, poly, colour)
            pg.draw.polygon(canvas, colour, poly, max(1, 2 * s))
        else:
            r_px = max(1.0, float(f["fov_radius"]) * view.px_per_m)
            self._translucent_disc(canvas, centre, r_px, colour)
            pg.draw.circle(canvas, colour, centre, r_px, max(1, 2 * s))
        if f.get("line_of_sight_clear") is False:  # a building hides the prey: the blocked ray
            pg.draw.line(canvas, BLOCKED_SIGHT, centre, view.to_px(prey), max(1, s))

        # Trails: the prey's true path so far (thick black, as in the paper's figures), the
        # chaser's (thin blue).
        for seg in prey_segments:
            self._polyline(canvas, view, seg, PREY, 3 * s)
        for seg in self._chaser_trail:
            self._polyline(canvas, view, np.asarray(seg), CHASER, max(1, round(1.5 * s)))

        # Waypoint command: thin line from the chaser to a small ring.
        wp = f.get("waypoint")
        if wp is not None:
            wpx = view.to_px(np.asarray(wp, dtype=np.float64)[:2])
            pg.draw.line(canvas, CHASER, centre, wpx, max(1, s))
            pg.draw.circle(canvas, CHASER, wpx, 4 * s, max(1, s))

        # Measurements (delayed, noisy), newest first: older ones fade towards white.
        meas = f.get("measurements")
        meas = np.zeros((0, 2)) if meas is None else np.asarray(meas, dtype=np.float64).reshape(-1, 2)
        k = meas.shape[0]
        for j in range(k - 1, 0, -1):
            fade = 0.7 * j / max(1, k - 1)
            col = tuple(round(c + (255 - c) * fade) for c in MEAS)
            pg.draw.circle(canvas, col, view.to_px(meas[j]), 2.8 * s)
        if k:
            pg.draw.circle(canvas, (110, 55, 0), view.to_px(meas[0]), 4.0 * s)
            pg.draw.circle(canvas, MEAS, view.to_px(meas[0]), 3.1 * s)

        # The policy's prediction of where the prey is now (delay compensated), joined to the
        # newest measurement it extrapolates from.
        pred = f.get("prediction")
        if pred is not None:
            pred = np.asarray(pred, dtype=np.float64).reshape(-1, 2)
            if k:
                pg.draw.line(canvas, PRED, view.to_px(meas[0]), view.to_px(pred[-1]), max(1, s))
            for q in pred:
                self._diamond(canvas, view.to_px(q), 5 * s, PRED)

        self._draw_prey(canvas, view, prey, prey_segments[-1] if prey_segments else np.zeros((0, 2)))
        # The chaser last (it flies above everything); the hover icon is hollow so the prey and
        # the markers under it stay visible.
        self._draw_chaser(canvas, view, chaser, f.get("chaser_vel"))

    def _translucent_disc(self, surf, centre: np.ndarray, r: float, colour, alpha: int = 46) -> None:
        pg = self._pg
        x0, y0 = max(0, math.floor(centre[0] - r)), max(0, math.floor(centre[1] - r))
        x1 = min(surf.get_width(), math.ceil(centre[0] + r) + 1)
        y1 = min(surf.get_height(), math.ceil(centre[1] + r) + 1)
        if x1 <= x0 or y1 <= y0:
            return
        layer = pg.Surface((x1 - x0, y1 - y0), pg.SRCALPHA, 32)
        pg.draw.circle(layer, (*colour, alpha), (centre[0] - x0, centre[1] - y0), r)
        surf.blit(layer, (x0, y0))

    def _translucent_polygon(self, surf, pts: np.ndarray, colour, alpha: int = 46) -> None:
        """A translucent polygon, its layer clipped to the canvas and the polygon's box."""
        pg = self._pg
        x0, y0 = max(0, math.floor(pts[:, 0].min())), max(0, math.floor(pts[:, 1].min()))
        x1 = min(surf.get_width(), math.ceil(pts[:, 0].max()) + 1)
        y1 = min(surf.get_height(), math.ceil(pts[:, 1].max()) + 1)
        if x1 <= x0 or y1 <= y0:
            return
        layer = pg.Surface((x1 - x0, y1 - y0), pg.SRCALPHA, 32)
        pg.draw.polygon(layer, (*colour, alpha), pts - [x0, y0])
        surf.blit(layer, (x0, y0))

    def _draw_buildings(self, surf, view: View, boxes: np.ndarray) -> None:
        """The episode's buildings in view, darker the taller (relative to the height range)."""
        pg, s = self._pg, self.ss
        lo, hi = self.config.building_height_range
        bx0, by0, bx1, by1 = view.bounds
        seen = (boxes[:, 2] >= bx0) & (boxes[:, 0] <= bx1) & (boxes[:, 3] >= by0) & (boxes[:, 1] <= by1)
        for x0, y0, x1, y1, h in boxes[seen].tolist():
            w = 0.0 if hi <= lo else min(max((h - lo) / (hi - lo), 0.0), 1.0)
            col = tuple(round(a + (b - a) * w) for a, b in zip(LOW_BUILDING, TALL_BUILDING, strict=True))
            rect = self._rect(view, x0, y0, x1, y1)
            pg.draw.rect(surf, col, rect)
            pg.draw.rect(surf, BUILDING_EDGE, rect, max(1, s))

    def _draw_ground(self, surf, view: View, boxes: np.ndarray | None = None) -> None:
        pg, s = self._pg, self.ss
        if self.road is None:
            surf.fill(NEUTRAL_GROUND)
            for spacing, colour, w in ((10.0, GRID_MINOR, 1), (50.0, GRID_MAJOR, 1)):
                xs, ys = grid_lines(view.bounds, spacing)
                for x in xs:
                    px = view.to_px(np.array([x, 0.0]))[0]
                    pg.draw.line(surf, colour, (px, 0), (px, view.height), w * s)
                for y in ys:
                    py = view.to_px(np.array([0.0, y]))[1]
                    pg.draw.line(surf, colour, (0, py), (view.width, py), w * s)
            return
        surf.fill(GROUND)
        b = view.bounds
        if boxes is not None and len(boxes):
            self._draw_buildings(surf, view, np.asarray(boxes, dtype=np.float64))
        else:  # the blocks without modelled buildings: decoration
            for x0, y0, x1, y1 in self.road.blocks(b):
                rect = self._rect(view, x0, y0, x1, y1)
                pg.draw.rect(surf, BUILDING, rect)
                pg.draw.rect(surf, BUILDING_EDGE, rect, max(1, s))
        streets = self.road.streets(b)
        half = ROAD_HALF_WIDTH
        for x0, y0, x1, y1 in streets:  # asphalt, widened by the half width at both ends
            pg.draw.rect(surf, ROAD, self._rect(view, min(x0, x1) - half, min(y0, y1) - half,
                                                 max(x0, x1) + half, max(y0, y1) + half))
        for x0, y0, x1, y1 in streets:  # centre lines
            pg.draw.line(surf, ROAD_LINE, view.to_px(np.array([x0, y0])), view.to_px(np.array([x1, y1])),
                         max(1, s // 2))

    @staticmethod
    def _rect(view: View, x0: float, y0: float, x1: float, y1: float):
        (px0, py1), (px1, py0) = view.to_px(np.array([[x0, y0], [x1, y1]]))
        return (round(px0), round(py0), max(1, round(px1 - px0)), max(1, round(py1 - py0)))

    def _polyline(self, surf, view: View, pts: np.ndarray, colour, width: int) -> None:
        if pts.ndim != 2 or pts.shape[0] < 2:
            return
        px = view.to_px(pts)
        self._pg.draw.lines(surf, colour, False, px, width)
        # Round joints: pygame's wide lines leave notches at sharp corners.
        if width > 2:
            for p in px[1:-1:2]:
                self._pg.draw.circle(surf, colour, p, width / 2)

    def _diamond(self, surf, c: np.ndarray, r: float, colour) -> None:
        pts = [(c[0], c[1] - r), (c[0] + r, c[1]), (c[0], c[1] + r), (c[0] - r, c[1])]
        self._pg.draw.polygon(surf, (255, 255, 255), pts, 0)
        inner = [(c[0], c[1] - 0.72 * r), (c[0] + 0.72 * r, c[1]), (c[0], c[1] + 0.72 * r),
                 (c[0] - 0.72 * r, c[1])]
        self._pg.draw.polygon(surf, colour, inner, 0)

    def _shape(self, c: np.ndarray, heading: float, body: np.ndarray,
               scale: float | None = None) -> np.ndarray:
        """Screen polygon of ``body`` ((n, 2), px, x forward, y left) at ``c`` facing ``heading``."""
        k = self.ss if scale is None else scale
        ch, sh = math.cos(heading), math.sin(heading)
        x = body[:, 0] * ch - body[:, 1] * sh
        y = body[:, 0] * sh + body[:, 1] * ch
        return np.stack([c[0] + x * k, c[1] - y * k], 1)  # screen y points down

    def _draw_prey(self, surf, view: View, prey: np.ndarray, past: np.ndarray) -> None:
        if past.ndim == 2 and past.shape[0] >= 2:
            d = past[-1] - past[-2]
            if np.hypot(*d) > 1e-6:
                self._prey_heading = math.atan2(d[1], d[0])
        car = np.array([[7.0, 3.5], [7.0, -3.5], [-7.0, -3.5], [-7.0, 3.5]])
        c = view.to_px(prey)
        self._pg.draw.polygon(surf, (255, 255, 255), self._shape(c, self._prey_heading, car * 1.35))
        self._pg.draw.polygon(surf, PREY, self._shape(c, self._prey_heading, car))
        nose = np.array([[7.0, 2.5], [7.0, -2.5], [3.5, -2.5], [3.5, 2.5]])
        self._pg.draw.polygon(surf, (120, 120, 120), self._shape(c, self._prey_heading, nose))

    def _draw_chaser(self, surf, view: View, chaser: np.ndarray, vel) -> None:
        pg = self._pg
        if vel is not None:
            v = np.asarray(vel, dtype=np.float64)
            if np.hypot(v[0], v[1]) > 0.3:  # keep the last heading while hovering
                self._heading = math.atan2(v[1], v[0])
        c = view.to_px(chaser[:2])
        h = self._heading
        if self.fixed_wing:
            plane = np.array([[11, 0], [5, 2], [3, 13], [-1, 13], [-1, 2], [-7, 1.5], [-9, 6], [-11, 6],
                              [-10, 0], [-11, -6], [-9, -6], [-7, -1.5], [-1, -2], [-1, -13], [3, -13],
                              [5, -2]], dtype=np.float64)
            pg.draw.polygon(surf, (255, 255, 255), self._shape(c, h, plane * 1.2))
            pg.draw.polygon(surf, CHASER, self._shape(c, h, plane))
            return
        s = self.ss
        arm = 8.0
        tips = [self._shape(c, h + a, np.array([[arm, 0.0]]))[0]
                for a in (0.25 * math.pi, 0.75 * math.pi, 1.25 * math.pi, 1.75 * math.pi)]
        for colour, extra in (((255, 255, 255), 1.2 * s), (CHASER, 0.0)):  # white halo, then blue
            for tip in tips:
                pg.draw.line(surf, colour, c + 0.45 * (tip - c), tip, round(1.6 * s + 2 * extra))
                pg.draw.circle(surf, colour, tip, 4.0 * s + extra, round(1.4 * s + 2 * extra))
        body = np.array([[4.0, 0.0], [-2.5, 2.8], [-2.5, -2.8]])
        pg.draw.polygon(surf, (255, 255, 255), self._shape(c, h, body * 1.35))
        pg.draw.polygon(surf, CHASER, self._shape(c, h, body))

    def _draw_arrow(self, out, view: View, prey: np.ndarray, dist: float) -> None:
        """Arrow at the image edge towards an off-image prey, with its distance (output pixels)."""
        p, ang = view.edge_point(prey, margin_px=14 * self.ss)
        p = p / self.ss
        # `ang` is a screen angle; _shape expects a world heading (y up).
        tri = np.array([[9.0, 0.0], [-7.0, 7.0], [-7.0, -7.0]])
        self._pg.draw.polygon(out, (255, 255, 255), self._shape(p, -ang, tri * 1.3, 1.0))
        self._pg.draw.polygon(out, OUT_OF_VIEW, self._shape(p, -ang, tri, 1.0))
        # Label beside the arrow, on the side towards the image centre.
        q = p + 0.3 * (np.array([self.width, self.height]) / 2 - p)
        img = self._small.render(f"prey {dist:.0f} m", True, OUT_OF_VIEW)
        r = img.get_rect(center=(round(q[0]), round(q[1])))
        self._panel(out, r.inflate(6, 2))
        out.blit(img, r)

    # ------------------------------------------------------------------ text overlay
    def _blit_text(self, surf, text: str, pos, colour=TEXT, font=None, anchor: str = "topleft") -> Any:
        img = (font or self._font).render(text, True, colour)
        rect = img.get_rect(**{anchor: (round(pos[0]), round(pos[1]))})
        surf.blit(img, rect)
        return rect

    def _panel(self, surf, rect) -> None:
        pg = self._pg
        panel = pg.Surface((rect[2], rect[3]), pg.SRCALPHA, 32)
        panel.fill(PANEL)
        surf.blit(panel, (rect[0], rect[1]))

    def _draw_text(self, out, f: dict[str, Any], chaser: np.ndarray, prey: np.ndarray, view: View) -> None:
        pg = self._pg
        pad = max(4, self.height // 80)
        line = self._font.get_linesize()
        dist = float(np.hypot(*(chaser[:2] - prey)))
        t = float(f.get("t", 0.0))
        if f["in_fov"] and f.get("line_of_sight_clear") is False:
            status = ("hidden", OUT_OF_VIEW)  # in the cone, behind a building
        else:
            status = ("in view", IN_VIEW) if f["in_fov"] else ("out of view", OUT_OF_VIEW)
        rows = [
            (f"t {t:5.1f} s", TEXT),
            (f"altitude {chaser[2]:5.1f} m", TEXT),
            (f"distance {dist:5.1f} m", TEXT),
            status,
        ]
        # Fixed width (widest plausible row) so the panel does not jitter in a video.
        w = max(self._font.size("distance 9999.9 m")[0], *(self._font.size(r[0])[0] for r in rows)) + 2 * pad
        sline = self._small.get_linesize()
        bar_h = sline + 2 * pad  # the scale bar row under the readout
        self._panel(out, (pad, pad, w, len(rows) * line + pad + bar_h))
        for i, (txt, col) in enumerate(rows):
            self._blit_text(out, txt, (2 * pad, 1.5 * pad + i * line), col)

        # Scale bar: the longest 1-2-5 length that fits in the panel.
        px_per_m = view.px_per_m / self.ss
        length = nice_length((w - 2 * pad) / px_per_m)
        bar = length * px_per_m
        x0, y0 = 2 * pad, pad + len(rows) * line + pad + bar_h - pad
        pg.draw.line(out, TEXT, (x0, y0), (x0 + bar, y0), 3)
        for x in (x0, x0 + bar):
            pg.draw.line(out, TEXT, (x, y0 - 5), (x, y0 + 1), 2)
        self._blit_text(out, f"{length:g} m", (x0 + bar / 2, y0 - 3), TEXT, self._small, "midbottom")

        name = ("fixed wing" if self.fixed_wing else "hover") + f" | {self.config.scenario}"
        self._blit_text(out, name, (self.width - 2 * pad, 1.5 * pad), TEXT, self._small, "topright")

        # Legend (bottom right).
        sline = self._small.get_linesize()
        items = [("prey (truth)", PREY, "car"), ("measured (delayed)", MEAS, "dot")]
        if f.get("prediction") is not None:
            items.append(("predicted", PRED, "diamond"))
        items.append(("UAV + camera", CHASER, "uav"))
        lw = max(self._small.size(it[0])[0] for it in items) + 4 * pad + 10
        lh = len(items) * sline + 2 * pad
        lx, ly = self.width - pad - lw, self.height - pad - lh
        self._panel(out, (lx, ly, lw, lh))
        for i, (txt, col, kind) in enumerate(items):
            cy = ly + pad + (i + 0.5) * sline
            cx = lx + pad + 6
            if kind == "dot":
                pg.draw.circle(out, col, (cx, cy), 3.5)
            elif kind == "diamond":
                pg.draw.polygon(out, col, [(cx, cy - 5), (cx + 5, cy), (cx, cy + 5), (cx - 5, cy)])
            elif kind == "car":
                pg.draw.rect(out, col, (cx - 6, cy - 3, 12, 6))
            else:
                pg.draw.circle(out, IN_VIEW, (cx, cy), 6, 2)
                pg.draw.circle(out, col, (cx, cy), 3)
            self._blit_text(out, txt, (cx + 12, cy), TEXT, self._small, "midleft")

        if self.inset_px:
            n = self.inset_px
            x, y = self.width - pad - n, 2 * pad + self._small.get_linesize()
            pg.draw.rect(out, (255, 255, 255), (x - 3, y - 3, n + 6, n + 6))
            out.blit(self._inset, (x, y))
            pg.draw.rect(out, TEXT, (x - 1, y - 1, n + 2, n + 2), 1)
            self._blit_text(out, f"close-up {self.inset_m:g} m", (x + n / 2, y + n + 3), TEXT, self._small,
                            "midtop")

        if not view.contains(prey, margin_px=4 * self.ss):
            self._draw_arrow(out, view, prey, dist)

    # ------------------------------------------------------------------ window
    def _show(self) -> None:
        pg = self._pg
        if self._window_closed:
            return
        if self._window is None:
            try:
                pg.display.init()
                self._window = pg.display.set_mode((self.width, self.height))
            except pg.error as e:
                raise RuntimeError(
                    f"render_mode='human' could not open a window ({e}); use render_mode='rgb_array' "
                    "on a machine without a display (or set SDL_VIDEODRIVER=dummy)"
                ) from None
            pg.display.set_caption("uav_chase_env")
            self._clock = pg.time.Clock()
        if pg.event.get(pg.QUIT):  # the user closed the window: stop drawing, keep the env running
            self.close()
            self._window_closed = True
            return
        self._window.blit(self._out, (0, 0))
        pg.display.flip()
        self._clock.tick(self.fps)
