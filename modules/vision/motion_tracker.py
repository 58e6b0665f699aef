"""MotionTracker: motion-based target localisation (paper section 2.1, Fig. 1B)."""
from __future__ import annotations

import cv2
import numpy as np

from ikaros_py import Output, Parameter, State, Transient

from .localiser import Localiser


class MotionTracker(Localiser):
    """Finds the target as the largest region of change in the image.

    1. grey = luminance of the RGB image (0..255);
    2. change = |grey - reference|, the reference being the previous frame (mode
       "frame") or a slowly adapting background (mode "background": a running average,
       background += adaptation * (grey - background) every tick);
    3. changed pixels: change > threshold grey levels; then an optional 2x2 opening
       removes isolated pixels and 1-px lines (sensor noise, flicker) and an optional
       dilation grows what is left;
    4. changed pixels are grouped into 8-connected clusters, and clusters whose bounding
       boxes are at most merge_distance apart into one: a moving uniform object changes
       only its leading and trailing edge, whose centroid together is the midpoint of
       its old and new position (a large, slow object may still show as two edges).
       The largest cluster is the target.
    On the first tick there is no reference yet: nothing is found (certainty 0).
    Image frame: x right, y down, pixels; the image is RGB (not OpenCV's BGR).
    """

    mode = Parameter(default="frame", choices=["frame", "background"],
                     doc="reference for change: the previous frame, or an adapting background")
    threshold = Parameter(default=25, min=0, max=255, doc="grey levels: larger changes count as motion",
                          unit="grey levels")
    adaptation = Parameter(default=0.05, doc="mode background: fraction (0..1] of the way the background "
                                             "moves towards the current frame per tick", unit="1/tick")
    clean = Parameter(default=True, doc="remove isolated changed pixels and 1-px lines (2x2 "
                                        "morphological opening; keeps 2-px edges of slow motion)")
    dilate = Parameter(default=0, min=0, doc="pixels: grow changed regions by this radius (square) after "
                                             "cleaning, joining nearby pieces pixel-wise (0 = off)", unit="px")
    # merge_distance on by default: a moving uniform object shows as its leading and trailing
    # edge, about its length apart.  32 px joins them for objects up to ~30 px long (the
    # TrackScene car, 24 px: median error 10.7 px unmerged, 2.0 px merged, ~half a step behind).
    merge_distance = Parameter(default=32.0, min=0.0, doc=Localiser.merge_distance.doc, unit="px")

    mask = Output(shape=Localiser.mask.shape, dtype="uint8",
                  doc="255 = changed pixel: the thresholded, cleaned and dilated change that is clustered")
    _previous = State(doc="mode frame: the last frame, grey (the reference)")
    _background = State(doc="mode background: the running average, grey")
    _started = State(doc="whether a reference frame exists")
    _grey, _change, _eroded = (Transient(doc="scratch") for _ in range(3))

    def init(self):
        if not 0.0 < self.adaptation <= 1.0:
            raise self.parameter_error("adaptation", f"must be in (0, 1], got {self.adaptation}")
        h, w = self.mask.shape
        self._grey = np.empty((h, w), np.uint8)
        self._previous = np.empty((h, w), np.uint8)      # mode frame: last tick's grey
        self._background = np.empty((h, w), np.float32)  # mode background: running average
        self._change = np.empty((h, w), np.uint8)
        self._eroded = np.empty((h, w), np.uint8)
        self._open_kernel = np.ones((2, 2), np.uint8)
        # A square kernel: OpenCV dilates with it in separable passes, ~0.08 ms at radius 6 on
        # 640x480 against ~0.4 ms for a disc, and joins the same edge pairs (measured).
        d = 2 * self.dilate + 1
        self._dilate_kernel = np.ones((d, d), np.uint8)
        self._started = False
        self.init_clusters()

    def tick(self):
        grey = self._grey
        cv2.cvtColor(self.image, cv2.COLOR_RGB2GRAY, dst=grey)
        if not self._started:              # no reference yet: remember this frame, report nothing
            self._started = True
            np.copyto(self._previous, grey)
            np.copyto(self._background, grey)
            self.mask[...] = 0
            self._clusters.nothing_found(self.certainty, self.positions, self.certainties)
            return
        if self.mode == "frame":
            cv2.absdiff(grey, self._previous, dst=self._change)
            # This frame is the next one's reference: swap the work buffers instead of copying.
            self._grey, self._previous = self._previous, grey
        else:
            # Compare with the background before it takes in this frame, so a new object
            # does not first dilute its own change.
            cv2.convertScaleAbs(self._background, dst=self._change)
            cv2.absdiff(grey, self._change, dst=self._change)
            cv2.accumulateWeighted(grey, self._background, self.adaptation)
        cv2.threshold(self._change, self.threshold, 255, cv2.THRESH_BINARY, dst=self.mask)
        if self.clean:
            # Opening with a 2x2 square.  OpenCV's morphologyEx uses one anchor for both
            # halves, which shifts an even kernel's opening by a pixel; these anchors do not.
            cv2.erode(self.mask, self._open_kernel, dst=self._eroded, anchor=(0, 0))
            cv2.dilate(self._eroded, self._open_kernel, dst=self.mask, anchor=(1, 1))
        if self.dilate:
            cv2.dilate(self.mask, self._dilate_kernel, dst=self.mask)
        self._clusters.update(self.mask, self.position, self.certainty, self.positions, self.certainties)
