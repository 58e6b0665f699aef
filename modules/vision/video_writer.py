"""VideoWriter: writes the annotated video of the paper's Fig. 2."""
from __future__ import annotations

import math
import os

import cv2
import numpy as np

from ikaros_py import GraphError, Input, Module, Parameter, State, Transient

CODECS = {".mp4": "mp4v", ".avi": "MJPG"}
PATH_BGR = (0, 0, 0)            # predicted path: black line
MARK_BGR = (255, 255, 255)      # current prediction (cross) and attention (circle): white
CROSS_HALF = 8                  # cross arm length, pixels
CIRCLE_RADIUS = 18              # attention circle radius, pixels
SHIFT = 4                       # OpenCV fixed-point drawing: 1/16 pixel
LIMIT = 1e5                     # clip far-off coordinates so fixed-point ints cannot overflow


def _fixed(x, y):
    x, y = min(max(x, -LIMIT), LIMIT), min(max(y, -LIMIT), LIMIT)
    return (int(round(x * (1 << SHIFT))), int(round(y * (1 << SHIFT))))


class VideoWriter(Module):
    """Writes each tick's image to a video file, annotated as in the paper's Fig. 2.

    Drawn over the frame: the previously predicted path (black line through the last
    ``trail`` predictions of target 0), the current prediction of every target (white
    cross) and the attended location (white circle).  Positions are pixels in the
    image frame (x right, y down); non-finite positions (NaN: no prediction) are not
    drawn.  The codec follows the extension: .mp4 -> mp4v, .avi -> MJPG.  With an
    empty ``path`` the module does nothing, so a graph can hold a writer that writes
    only when asked (``--set writer.path=out.mp4``).  A path written in a graph file
    itself must be relative and lands inside the run's record directory.
    """

    image = Input(shape=(None, None, 3), dtype="uint8", doc="the frame, (H, W, 3) RGB")
    prediction = Input(optional=True,
                       doc="predicted target position(s), pixels: (2,) for one target or (n, 2)")
    attention = Input(shape=(2,), optional=True, doc="the attended location [x, y], pixels")

    path = Parameter(default="", doc="output video file, .mp4 or .avi ('' = write nothing)")
    fps = Parameter(default=25.0, min=0.1, doc="frame rate written into the file, frames per second", unit="frames/s")
    trail = Parameter(default=200, min=0, doc="number of past predictions (target 0) forming the predicted path")

    frames_written = State(doc="frames written so far")
    _trail = State(doc="ring of target 0's last `trail` predictions (the predicted path)")
    _trail_pos = State(doc="the trail's row written next")
    _trail_n = State(doc="predictions in the trail")
    _writer = Transient(doc="the open video file: after a load it is opened anew (a video file cannot be "
                            "appended to), so it holds the frames from the loaded tick on")
    written_path = Transient(doc="the file written")
    _work = Transient(doc="scratch: the BGR frame drawn on")

    def init(self):
        self._writer = None
        self.frames_written = 0
        if self.prediction is not None:
            shape = self.prediction.shape
            if not (shape == (2,) or (len(shape) == 2 and shape[1] == 2)):
                raise GraphError(f"input 'prediction' must have shape (2,) or (n, 2), got {shape}")
        self._trail = np.zeros((max(1, self.trail), 2))     # ring buffer of target-0 predictions
        self._trail_pos = 0
        self._trail_n = 0
        if not self.path:
            return
        ext = os.path.splitext(self.path)[1].lower()
        if ext not in CODECS:
            raise self.parameter_error("path", f"has extension '{ext}'; use .mp4 or .avi: {self.path}")
        self._codec = CODECS[ext]
        self._work = np.empty(self.image.shape, np.uint8)   # BGR frame drawn on, then written

    def _open(self):
        """Open the file at the first tick: only then is the record directory known, inside
        which a path named by a graph file must lie (Module.output_path)."""
        path = str(self.output_path("path"))
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise self.parameter_error("path", f"is in a folder that does not exist: {path}")
        h, w = self.image.shape[:2]
        writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*self._codec), float(self.fps), (w, h))
        if not writer.isOpened():
            raise self.parameter_error("path", f"cannot be opened for writing ({self._codec}): {path}")
        self._writer = writer
        self.written_path = path

    def tick(self):
        if not self.path:
            return
        if self._writer is None:
            self._open()
        cv2.cvtColor(self.image, cv2.COLOR_RGB2BGR, dst=self._work)
        self.remember_prediction()
        self.draw(self._work)
        self._writer.write(self._work)
        self.frames_written += 1

    def remember_prediction(self):
        """Add target 0's current prediction to the trail (the predicted path)."""
        if self.prediction is None or self.trail == 0:
            return
        first = self.prediction.reshape(-1, 2)[0]
        if np.all(np.isfinite(first)):
            self._trail[self._trail_pos] = first
            self._trail_pos = (self._trail_pos + 1) % self.trail
            self._trail_n = min(self._trail_n + 1, self.trail)

    def draw(self, bgr: np.ndarray) -> None:
        """Draw the predicted path (from the trail so far), the current prediction
        crosses and the attention circle onto the BGR frame ``bgr``, in place."""
        if self._trail_n >= 2:
            n = self._trail_n
            ordered = np.roll(self._trail, -self._trail_pos, axis=0) if n == self.trail else self._trail[:n]
            pts = np.round(np.clip(ordered, -LIMIT, LIMIT) * (1 << SHIFT)).astype(np.int32)
            cv2.polylines(bgr, [pts], False, PATH_BGR, 2, cv2.LINE_AA, SHIFT)
        if self.prediction is not None:
            for x, y in self.prediction.reshape(-1, 2).tolist():
                if math.isfinite(x) and math.isfinite(y):
                    cv2.line(bgr, _fixed(x - CROSS_HALF, y), _fixed(x + CROSS_HALF, y), MARK_BGR, 2,
                             cv2.LINE_AA, SHIFT)
                    cv2.line(bgr, _fixed(x, y - CROSS_HALF), _fixed(x, y + CROSS_HALF), MARK_BGR, 2,
                             cv2.LINE_AA, SHIFT)
        if self.attention is not None:
            x, y = float(self.attention[0]), float(self.attention[1])
            if math.isfinite(x) and math.isfinite(y):
                cv2.circle(bgr, _fixed(x, y), CIRCLE_RADIUS << SHIFT, MARK_BGR, 2, cv2.LINE_AA, SHIFT)

    def close(self):
        if getattr(self, "_writer", None) is not None:
            self._writer.release()
            self._writer = None
