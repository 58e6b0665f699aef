"""ColorTracker: colour-based target localisation (paper section 2.1, Fig. 1A)."""
from __future__ import annotations

import math

import cv2
import numpy as np

from ikaros_py import Output, Parameter, Transient

from .localiser import Localiser

STRIPE_BYTES = 1 << 20   # work-buffer bytes per stripe: well inside a 2 MB L2 cache


class ColorTracker(Localiser):
    """Finds the target by its colour: rgI transform, per-pixel classification, clustering.

    1. rgI: I = R + G + B (0..765), r = R/I, g = G/I (chromaticity, unitless, 0..1;
       black maps to r = g = 1/3).
    2. A pixel is target colour when its (r, g) lies within `tolerance` (Euclidean
       distance in the rg plane) of the target's (r0, g0), taken from `target_rgb`, and
       I >= min_intensity; black (I = 0) never is.
    3. Target pixels are grouped into 8-connected clusters (optionally joining clusters
       at most merge_distance apart); the largest is the target.
    Image frame: x right, y down, pixels; the image is RGB (not OpenCV's BGR).
    """

    target_rgb = Parameter(default=[220, 30, 30], type="array", shape=(3,), min=0, max=255,
                           doc="[R, G, B] 0..255 of the target; only its chromaticity (r0, g0) is used")
    tolerance = Parameter(default=0.06, doc="radius (> 0) around (r0, g0) in the rg chromaticity plane")
    min_intensity = Parameter(default=60.0, min=0.0, max=765.0,
                              doc="darker pixels (R+G+B, 0..765) are not target colour: their "
                                  "chromaticity is noise")
    clean = Parameter(default=False, doc="remove 1-2 px specks from the mask (3x3 morphological opening)")

    mask = Output(shape=Localiser.mask.shape, dtype="uint8",
                  doc="255 = target colour: the classified pixels that are clustered (after the opening "
                      "when clean is true)")
    _rgb, _abc, _plane, _bright = (Transient(doc="scratch of the classification") for _ in range(4))

    def init(self):
        rgb = self.target_rgb
        if not rgb.any():
            raise self.parameter_error("target_rgb", f"must not be all zero (black has no chromaticity), "
                                                     f"got {rgb.tolist()}")
        if not self.tolerance > 0:
            raise self.parameter_error("tolerance", f"must be > 0, got {self.tolerance}")
        h, w = self.mask.shape
        r0, g0 = rgb[0] / rgb.sum(), rgb[1] / rgb.sum()
        tol = self.tolerance
        # For I > 0:  |(r, g) - (r0, g0)| <= tol  <=>  (R - r0 I)^2 + (G - g0 I)^2 <= (tol I)^2,
        # so one 3x3 colour transform gives a = R - r0 I, b = G - g0 I, c = tol I per pixel.
        self._abc_matrix = np.array([[1 - r0, -r0, -r0],
                                     [-g0, 1 - g0, -g0],
                                     [tol, tol, tol]], np.float32)
        self._d_row = np.array([[1, 1, -1]], np.float32)     # a^2 + b^2 - c^2  (<= 0: in the disc)
        self._c2_row = np.array([[0, 0, 1]], np.float32)     # c^2 = (tol I)^2
        # I is a whole number, so I >= min_intensity <=> I >= ceil(min_intensity) (at least 1:
        # black is never target); compare c^2 half a grey level below that, safe from rounding.
        i_min = max(math.ceil(self.min_intensity), 1) - 0.5
        self._c2_min = float((tol * i_min) ** 2)
        # The classification runs stripe by stripe, each small enough for its float32 work
        # buffers to stay in the L2 cache: measured on 640x480, one thread, ~0.65 ms in
        # stripes of ~50 rows against ~1.2 ms in whole-frame passes (memory-bound).
        rows = int(np.clip(STRIPE_BYTES // (30 * w), 8, h))   # ~30 bytes of buffers per pixel
        self._rgb = np.empty((rows, w, 3), np.float32)
        self._abc = np.empty((rows, w, 3), np.float32)
        self._plane = np.empty((rows, w), np.float32)
        self._bright = np.empty((rows, w), np.uint8)
        self._stripes = []
        for top in range(0, h, rows):
            n = min(rows, h - top)
            self._stripes.append((top, top + n, self._rgb[:n], self._abc[:n], self._plane[:n],
                                  self._bright[:n], self.mask[top:top + n]))
        self._kernel = np.ones((3, 3), np.uint8)
        self.init_clusters()

    def tick(self):
        # Classification as float32 OpenCV passes (SIMD), exact up to float32 rounding (checked
        # against the exact rational test on all 2^24 colours: differences only for colours
        # exactly on the tolerance circle).  Slower alternatives measured on whole 640x480
        # frames, one thread: these passes ~1.2 ms; a 3->2 channel transform + inRange ~2.7 ms
        # (no SIMD path for 2 output channels); split + magnitude + compare ~1.5 ms; an
        # exact 24-bit lookup table ~1.5 ms (16 MB); a 5-bit-per-channel lookup table indexed
        # with numpy ~1.4 ms, and not exact.
        image = self.image
        abc_matrix, d_row, c2_row, c2_min = self._abc_matrix, self._d_row, self._c2_row, self._c2_min
        for top, bottom, rgb, abc, plane, bright, mask in self._stripes:
            np.copyto(rgb, image[top:bottom])                   # uint8 -> float32
            cv2.transform(rgb, abc_matrix, dst=abc)             # a, b, c
            cv2.multiply(abc, abc, dst=abc)                     # a^2, b^2, c^2
            cv2.transform(abc, d_row, dst=plane)
            cv2.compare(plane, 0.0, cv2.CMP_LE, dst=mask)       # inside the tolerance circle
            cv2.transform(abc, c2_row, dst=plane)
            cv2.compare(plane, c2_min, cv2.CMP_GE, dst=bright)  # bright enough
            cv2.bitwise_and(mask, bright, dst=mask)
        if self.clean:
            cv2.morphologyEx(self.mask, cv2.MORPH_OPEN, self._kernel, dst=self.mask)
        self._clusters.update(self.mask, self.position, self.certainty, self.positions, self.certainties)
