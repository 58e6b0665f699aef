"""TrackScene: a rendered toy-car track with tunnels, the synthetic stand-in for the
paper's video of section 2 (Fig. 2), with exact ground truth."""
from __future__ import annotations

import math

import cv2
import numpy as np

from ikaros_py import Module, Output, Parameter, State, Transient

from ..geometry import ClosedPolyline

# Scene colours (RGB).  None of them is red-ish in rg chromaticity, so a colour
# tracker looking for the car sees only the car.
BACKGROUND_RGB = (200, 214, 196)      # light grey-green table
TRACK_RGB = (150, 150, 150)           # grey road
TUNNEL_RGB = (92, 70, 52)             # dark brown occluder
# Distractor colours, used in this order after dropping any close to car_color.
DISTRACTOR_RGB = [(40, 90, 220), (235, 205, 40), (40, 170, 70), (40, 190, 200), (150, 60, 200)]
MIN_CHROMA_DISTANCE = 0.2             # rg-chromaticity distance distractor <-> car
NOISE_BANK = 4                        # pregenerated noise frames ...
NOISE_PAD = 32                        # ... each this many pixels larger, cut at a random offset
SUPERSAMPLE = 4                       # the tunnel mask is drawn at 4x and area-averaged
SHIFT = 4                             # OpenCV fixed-point drawing: 1/16 pixel


def _image_shape(module):
    """(height, width, 3)"""
    return (module.height, module.width, 3)       # ints >= 1: checked by their declarations


def _chromaticity(rgb) -> np.ndarray:
    rgb = np.asarray(rgb, dtype=np.float64)
    return rgb[:2] / max(rgb.sum(), 1e-9)


def default_track(width: int, height: int) -> list[list[float]]:
    """The default track: a stadium (two horizontal straights joined by semicircles)
    centred in a width x height image.

    Lap fraction 0 is the left end of the bottom straight; the car drives right along
    the bottom (y large), up the right bend, left along the top and down the left bend
    (counter-clockwise as seen on screen).  The bottom straight spans fractions 0 to
    about 0.26 at the default 640 x 480, so the default tunnel [0.07, 0.19] hides the
    car in the middle of it, moving left to right.
    """
    cx, cy = width / 2.0, height / 2.0
    r = 0.22 * min(height, 0.75 * width)
    half = max(0.0, width / 2.0 - r - 0.06 * width)     # half length of a straight
    n = max(8, int(math.pi * r / 4.0))                  # bend sampled every ~4 px
    pts = [[cx - half, cy + r], [cx + half, cy + r]]
    for k in range(1, n + 1):                            # right bend, bottom -> top
        th = math.pi / 2 - math.pi * k / n
        pts.append([cx + half + r * math.cos(th), cy + r * math.sin(th)])
    pts.append([cx - half, cy - r])
    for k in range(1, n):                                # left bend, top -> bottom
        th = 1.5 * math.pi - math.pi * k / n
        pts.append([cx - half + r * math.cos(th), cy + r * math.sin(th)])
    if half == 0.0:                                      # a circle: drop repeated points
        pts = [p for i, p in enumerate(pts) if i == 0 or p != pts[i - 1]]
    return pts


class TrackScene(Module):
    """A stationary camera's view of a toy car driving laps on a closed track, with
    tunnels that hide it (paper section 2, Fig. 2), plus exact ground truth.

    Frames: pixels, image frame (x right, y down, origin at the top-left pixel's
    centre); ``image`` is RGB.  The track is a closed polyline; the car moves along it
    by arc length, ``speed`` pixels per tick.  Tunnels are dark bands drawn over the
    car, like a real occluder, between lap fractions: a tracker sees only pixels, and
    the car's visible area shrinks as it enters.  Each tick shows the current state,
    then the car advances (tick 0 shows the car at ``start``).

    Geometry helpers (attributes, after init): ``lap_length`` (pixels),
    ``point_at(fraction) -> (x, y)``, ``heading_at(fraction) -> (dx, dy)`` (unit
    direction of travel), ``in_tunnel(fraction) -> bool``, ``tunnel_intervals``
    (list of (start, end) fractions), ``tunnel_entries`` / ``tunnel_exits`` (the
    (x, y) points at each tunnel's start / end fraction), ``track_points`` ((n, 2)
    array, the polyline), ``tunnel_width`` and ``track_width`` as used (pixels),
    and the live state ``fraction`` (lap fraction shown this tick), ``travelled``
    (arc length driven so far, pixels) and ``distractor_positions`` ((n, 2) array).

    A tunnel's ground truth ``occluded`` is defined by its lap-fraction interval only.
    Its band is ``tunnel_width`` wide around the track, so on a hairpin whose strands
    are closer than that the band covers both strands (one solid block).
    """

    width = Parameter(default=640, min=1, unit="px", doc="image width, pixels")
    height = Parameter(default=480, min=1, unit="px", doc="image height, pixels")
    track = Parameter(default=None, type="list", items="float", shape=(None, 2), unit="px",
                      doc="closed polyline of [x, y] waypoints, pixels, image frame (closed from the last "
                          "point back to the first); default: a stadium-shaped oval centred in the image")
    tunnels = Parameter(default=[[0.07, 0.19]], type="list", items="float", shape=(None, 2), min=0.0, max=1.0,
                        doc="list of [start, end] lap fractions (0..1) covered by a tunnel; start > end wraps "
                            "past 0; default: one tunnel over the default track's bottom straight", unit="laps")
    speed = Parameter(default=4.0, type="array", min=0.0, unit="px/tick",
                      doc="pixels of arc per tick: a number, or a speed profile, values at equally spaced lap "
                          "fractions k/n, linearly interpolated, periodic")
    car_color = Parameter(default=[220, 30, 30], type="list", items="int", shape=(3,), min=0, max=255, doc="car colour [R, G, B], 0..255")
    car_size = Parameter(default=24.0, min=2.0, unit="px", doc="car length, pixels (the car is a rectangle 0.6x as wide)")
    track_width = Parameter(default=0.0, min=0.0, unit="px", doc="width of the grey road, pixels (0: 1.25 x car_size)")
    tunnel_width = Parameter(default=0.0, min=0.0, unit="px",
                             doc="width of the tunnel band, pixels (0: 2 x car_size, which also covers both "
                                 "strands of a hairpin about 40 px apart at the default car_size)")
    noise = Parameter(default=0.0, min=0.0, doc="std of per-pixel Gaussian sensor noise, grey levels",
                      unit="grey levels")
    lighting = Parameter(default=0.0, min=0.0, max=0.95,
                         doc="amplitude of a slow sinusoidal brightness drift, a fraction (0.2: +-20%)")
    lighting_period = Parameter(default=400.0, min=1.0, unit="ticks", doc="period of the brightness drift, ticks")
    distractors = Parameter(default=0, min=0,
                            doc="number of other coloured balls (blue, yellow, green, ...) bouncing around "
                                "the image; their colours are far from car_color in rg chromaticity")
    start = Parameter(default=0.0, min=0.0, max=1.0, doc="lap fraction where the car starts", unit="laps")

    image = Output(shape=_image_shape, dtype="uint8", doc="the camera image, (height, width, 3) RGB")
    true_position = Output(shape=(2,), doc="car centre [x, y], pixels, image frame")
    occluded = Output(shape=(1,), doc="1.0 while the car centre is inside a tunnel interval, else 0.0")
    lap = Output(shape=(1,), doc="completed laps (0 during the first lap)")

    travelled = State(doc="arc length the car has driven since the start, pixels")
    fraction = State(doc="lap fraction where the car is (0..1)")
    distractor_positions = State(doc="(n, 2) distractor centres, pixels")
    _distractor_v = State(doc="(n, 2) distractor velocities, pixels per tick")
    _under = Transient(doc="scratch: road and moving objects before the tunnels are drawn")

    # -- set-up -------------------------------------------------------------------------
    def init(self):
        self._check_parameters()
        self.track_width = float(self.track_width) or 1.25 * self.car_size
        self.tunnel_width = float(self.tunnel_width) or 2.0 * self.car_size
        self.tunnel_entries = [self.point_at(a) for a, _ in self.tunnel_intervals]
        self.tunnel_exits = [self.point_at(b) for _, b in self.tunnel_intervals]
        self._render_static()
        self._car_rgb = tuple(float(c) for c in self.car_color)
        self._car_half = (0.5 * self.car_size, 0.3 * self.car_size)
        self._init_distractors()
        self._init_noise()
        self.travelled = 0.0
        self.fraction = float(self.start) % 1.0

    def _check_parameters(self):
        pts = self.track if self.track is not None else default_track(self.width, self.height)
        try:
            self.track_line = ClosedPolyline(pts, min_points=3)
        except ValueError as exc:
            raise self.parameter_error("track", f"{exc} ([x, y] points)") from None
        self.track_points = self.track_line.points
        self.lap_length = self.track_line.length

        tunnels = self.tunnels
        for a, b in tunnels:
            if a == b or {a, b} == {0.0, 1.0}:
                raise self.parameter_error("tunnels", f"[{a}, {b}] is empty or covers the whole lap")
        self.tunnel_intervals = [(float(a), float(b)) for a, b in tunnels]

        speed = np.asarray(self.speed, dtype=np.float64)
        if speed.ndim > 1 or speed.size == 0:
            raise self.parameter_error("speed", "must be a non-negative number or a non-empty list of "
                                                f"non-negative numbers, got {speed.tolist()!r}")
        self._profile = speed.reshape(-1).tolist()

    def _render_static(self):
        """Background, road and tunnels, drawn once; plus the tunnel's alpha mask."""
        h, w = self.height, self.width
        self._road = np.empty((h, w, 3), np.uint8)
        self._road[...] = BACKGROUND_RGB
        pts = np.round(self.track_points * (1 << SHIFT)).astype(np.int32)
        cv2.polylines(self._road, [pts], True, TRACK_RGB, max(1, int(round(self.track_width))),
                      cv2.LINE_AA, SHIFT)

        # Tunnel coverage: quads per segment (butt ends at the tunnel's fractions) and
        # round joins at inner vertices (see below), drawn hard-edged at SUPERSAMPLE x and
        # area-averaged, so the coverage is exact and seam-free.
        fine = np.zeros((h * SUPERSAMPLE, w * SUPERSAMPLE), np.uint8)
        half = 0.5 * self.tunnel_width

        def to_fine(p):    # pixel coordinates -> fixed-point coordinates of the fine grid
            return np.round(((np.asarray(p) + 0.5) * SUPERSAMPLE - 0.5) * (1 << SHIFT)).astype(np.int32)

        for a, b in self.tunnel_intervals:
            path = self._sub_polyline(a, b)
            for p, q in zip(path[:-1], path[1:]):
                d = q - p
                n = np.hypot(*d)
                if n == 0:
                    continue
                normal = np.array([-d[1], d[0]]) / n * half
                quad = np.array([p + normal, q + normal, q - normal, p - normal])
                cv2.fillConvexPoly(fine, to_fine(quad), 255, cv2.LINE_8, SHIFT)
            # Joins: the pie slices between the two segments' normals only.  A full disc
            # at a vertex near the tunnel's end would poke out past the butt end (a tunnel
            # mouth starting a car length early, with `occluded` still 0).
            radius = int(round(half * SUPERSAMPLE * (1 << SHIFT)))
            for prev, p, nxt in zip(path[:-2], path[1:-1], path[2:]):
                d1, d2 = p - prev, nxt - p
                if not (np.any(d1) and np.any(d2)):
                    continue
                a1 = math.degrees(math.atan2(d1[0], -d1[1]))     # angle of the normal (-dy, dx)
                a2 = math.degrees(math.atan2(d2[0], -d2[1]))
                turn = (a2 - a1 + 180.0) % 360.0 - 180.0
                centre = tuple(int(v) for v in to_fine(p))
                for side in (0.0, 180.0):
                    cv2.ellipse(fine, centre, (radius, radius), 0.0, a1 + side, a1 + side + turn, 255, -1,
                                cv2.LINE_8, SHIFT)
        cover = cv2.resize(fine, (w, h), interpolation=cv2.INTER_AREA)
        self._alpha_u8 = cover
        self._alpha = (cover.astype(np.float32) / np.float32(255.0))[:, :, None]
        self._tunnel_rgb = np.array(TUNNEL_RGB, np.float32)
        self._background = np.empty_like(self._road)
        self._composite(self._road, self._alpha, self._background)
        self._under = self._road.copy()     # road + moving objects, before the tunnels

    def _composite(self, under, alpha, out):
        """out = round(under * (1 - alpha) + tunnel * alpha): the same arithmetic for the
        static background and for each tick's patches, so untouched pixels match exactly."""
        f = under.astype(np.float32)
        f += (self._tunnel_rgb - f) * alpha
        f += np.float32(0.5)
        np.copyto(out, f, casting="unsafe")

    def _init_distractors(self):
        n = self.distractors
        car = _chromaticity(self.car_color)
        colors = [c for c in DISTRACTOR_RGB
                  if np.linalg.norm(_chromaticity(c) - car) >= MIN_CHROMA_DISTANCE] or DISTRACTOR_RGB
        self._distractor_rgb = [colors[i % len(colors)] for i in range(n)]
        self._distractor_r = 0.4 * self.car_size
        r = self._distractor_r
        lo, hi = np.array([r, r]), np.array([self.width - r, self.height - r])
        hi = np.maximum(hi, lo + 1.0)
        self.distractor_positions = lo + self.rng.random((n, 2)) * (hi - lo)
        mean_speed = max(1.0, float(np.mean(self._profile)))
        angle = self.rng.random(n) * 2 * np.pi
        magnitude = mean_speed * (0.5 + self.rng.random(n))
        self._distractor_v = np.stack([np.cos(angle), np.sin(angle)], axis=1) * magnitude[:, None]
        self._box_lo, self._box_hi = lo, hi

    def _init_noise(self):
        self._noise_bank = None
        if self.noise > 0:
            h, w = self.height + NOISE_PAD, self.width + NOISE_PAD
            self._noise_bank = np.empty((NOISE_BANK, h, w, 3), np.int16)
            for k in range(NOISE_BANK):
                frame = self.rng.standard_normal((h, w, 3), dtype=np.float32)
                frame *= np.float32(self.noise)
                np.clip(np.rint(frame, out=frame), -255, 255, out=frame)
                self._noise_bank[k] = frame

    # -- geometry helpers ---------------------------------------------------------------
    def _point_at_arc(self, s: float):
        return self.track_line.point_at(s)

    def point_at(self, fraction: float):
        """The track point (x, y), pixels, at lap ``fraction`` (taken modulo 1)."""
        return self._point_at_arc(fraction * self.lap_length)

    def heading_at(self, fraction: float):
        """Unit direction of travel (dx, dy) of the track segment at lap ``fraction``."""
        return self.track_line.direction_at(fraction * self.lap_length)

    def in_tunnel(self, fraction: float) -> bool:
        """Whether lap ``fraction`` (modulo 1) lies inside a tunnel interval (ends included)."""
        f = fraction % 1.0
        for a, b in self.tunnel_intervals:
            if (a <= f <= b) if a < b else (f >= a or f <= b):
                return True
        return False

    def _sub_polyline(self, a: float, b: float) -> list:
        """Track points from lap fraction a forward to b (wrapping past 0 when a > b)."""
        return self.track_line.between(a * self.lap_length, b * self.lap_length)

    # -- per tick -----------------------------------------------------------------------
    def tick(self):
        L = self.lap_length
        s = (self.start * L + self.travelled) % L
        self.fraction = f = s / L
        x, y = self._point_at_arc(s)
        self.true_position[0] = x
        self.true_position[1] = y
        self.occluded[0] = 1.0 if self.in_tunnel(f) else 0.0
        self.lap[0] = math.floor(self.travelled / L + 1e-9)

        np.copyto(self.image, self._background)
        np.copyto(self._under, self._road)
        boxes = []
        if self.distractors:
            boxes += self._draw_distractors()
        boxes.append(self._draw_car(s, x, y))
        for box in boxes:
            if box is not None:
                self._patch(*box)

        if self.lighting > 0:
            gain = 1.0 + self.lighting * math.sin(2 * math.pi * self.tick_index / self.lighting_period)
            cv2.convertScaleAbs(self.image, dst=self.image, alpha=gain)
        if self._noise_bank is not None:
            k = int(self.rng.integers(NOISE_BANK))
            dy, dx = (int(v) for v in self.rng.integers(0, NOISE_PAD + 1, size=2))
            noise = self._noise_bank[k, dy:dy + self.height, dx:dx + self.width]
            cv2.add(self.image, noise, dst=self.image, dtype=cv2.CV_8U)   # saturating

        # Advance for the next tick, at the speed of the profile where the car is now.
        self.travelled += self._speed_at(f)

    def _speed_at(self, f: float) -> float:
        p = self._profile
        if len(p) == 1:
            return p[0]
        u = f * len(p)
        i = int(u) % len(p)
        t = u - math.floor(u)
        return p[i] * (1.0 - t) + p[(i + 1) % len(p)] * t

    def _draw_car(self, s, x, y):
        # Heading from the chord over the car's length: smooth through bends and hairpins.
        h = 0.5 * self.car_size
        x0, y0 = self._point_at_arc(s - h)
        x1, y1 = self._point_at_arc(s + h)
        dx, dy = x1 - x0, y1 - y0
        n = math.hypot(dx, dy)
        if n < 1e-9:
            dx, dy = self.heading_at(s / self.lap_length)
        else:
            dx, dy = dx / n, dy / n
        a, b = self._car_half
        ux, uy, vx, vy = a * dx, a * dy, -b * dy, b * dx
        corners = np.array([[x + ux + vx, y + uy + vy], [x + ux - vx, y + uy - vy],
                            [x - ux - vx, y - uy - vy], [x - ux + vx, y - uy + vy]])
        cv2.fillConvexPoly(self._under, np.round(corners * (1 << SHIFT)).astype(np.int32),
                           self._car_rgb, cv2.LINE_AA, SHIFT)
        return self._box(corners[:, 0].min(), corners[:, 1].min(), corners[:, 0].max(), corners[:, 1].max())

    def _draw_distractors(self):
        pos, vel, lo, hi = self.distractor_positions, self._distractor_v, self._box_lo, self._box_hi
        pos += vel
        # Bounce off the image borders (reflect position and velocity).
        for axis in (0, 1):
            low = pos[:, axis] < lo[axis]
            pos[low, axis] = 2 * lo[axis] - pos[low, axis]
            vel[low, axis] *= -1
            high = pos[:, axis] > hi[axis]
            pos[high, axis] = 2 * hi[axis] - pos[high, axis]
            vel[high, axis] *= -1
        np.clip(pos, lo, hi, out=pos)
        r = self._distractor_r
        boxes = []
        for (px, py), color in zip(pos.tolist(), self._distractor_rgb):
            cv2.circle(self._under, (int(round(px * 16)), int(round(py * 16))), int(round(r * 16)),
                       color, -1, cv2.LINE_AA, SHIFT)
            boxes.append(self._box(px - r, py - r, px + r, py + r))
        return boxes

    def _box(self, x0, y0, x1, y1):
        """Pixel box around a drawn shape (+2 px for antialiasing), clipped; None if outside."""
        c0, r0 = max(0, int(math.floor(x0)) - 2), max(0, int(math.floor(y0)) - 2)
        c1, r1 = min(self.width, int(math.ceil(x1)) + 3), min(self.height, int(math.ceil(y1)) + 3)
        return (r0, r1, c0, c1) if c0 < c1 and r0 < r1 else None

    def _patch(self, r0, r1, c0, c1):
        """Redraw the image inside one box: moving objects under the tunnel layer."""
        under = self._under[r0:r1, c0:c1]
        out = self.image[r0:r1, c0:c1]
        if self._alpha_u8[r0:r1, c0:c1].any():
            self._composite(under, self._alpha[r0:r1, c0:c1], out)
        else:
            np.copyto(out, under)
