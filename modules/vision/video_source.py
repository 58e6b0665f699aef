"""VideoSource: frames from a video file or a camera, as RGB images."""
from __future__ import annotations

import os
import stat

# FFmpeg prints its own complaints about a bad file to stderr, before our one-line error
# says the same with the graph's file:line; keep its log quiet unless the user set a level.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

import cv2  # noqa: E402
import numpy as np

from ikaros_py import Module, Output, Parameter, State, Transient


def _open(module):
    """Open the capture and read the first frame (once), caching both on the module.

    Called by the image shape rule, because the image size must be known when the
    graph is built, before init.
    """
    if getattr(module, "_cap", None) is not None:
        return
    path, camera = module.path, module.camera
    if path and camera >= 0:
        raise module.parameter_error("camera", f"is {camera} but path is also set ({path}); give one of them")
    if not path and camera < 0:
        raise module.parameter_error("path", "is empty and no camera is set: give a video file "
                                             "(path: video.mp4) or a camera index (camera: 0)")
    if path:
        # Relative paths are relative to the current working directory.  URLs and
        # image-sequence patterns (img_%04d.png) go to OpenCV as they are.
        if "://" not in path and "%" not in path and not os.path.isfile(path):
            raise module.parameter_error("path", f"{_not_a_file(path)}: {path}")
        cap = cv2.VideoCapture(path)
        what = path
    else:
        cap = cv2.VideoCapture(camera)
        what = f"camera {camera}"
    if not cap.isOpened():
        cap.release()
        param = "path" if path else "camera"
        raise module.parameter_error(param, f"cannot be opened as a video: {what}")
    ok, frame = cap.read()
    if not ok or frame is None or frame.ndim != 3 or frame.shape[2] != 3:
        cap.release()
        param = "path" if path else "camera"
        raise module.parameter_error(param, f"gives no readable frame (corrupt or empty video?): {what}")
    module._cap, module._what, module._pending = cap, what, frame


def _not_a_file(path) -> str:
    """What a path that is not a regular file is (OpenCV would block on a FIFO)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "names a file that does not exist"
    except OSError as exc:
        return f"names a file that cannot be read ({exc.strerror or exc})"
    if stat.S_ISDIR(mode):
        return "names a directory, not a video file"
    if stat.S_ISFIFO(mode):
        return "names a FIFO (named pipe), not a video file"
    return "names something that is not a regular file (a device or socket)"


def _image_shape(module):
    """(height, width, 3) of the video, or width/height when set"""
    _open(module)
    h0, w0 = module._pending.shape[:2]
    w, h = module.width, module.height
    if w and not h:                      # one side given: keep the aspect ratio
        h = max(1, round(h0 * w / w0))
    elif h and not w:
        w = max(1, round(w0 * h / h0))
    return (h or h0, w or w0, 3)


class VideoSource(Module):
    """Frames from a video file or a camera, one per tick, as RGB images.

    ``image`` is (height, width, 3) uint8 RGB (OpenCV's BGR converted), pixels in the
    image frame (x right, y down).  The file is opened when the graph is built, so a
    missing or unreadable file is a graph error naming the path.  Without ``loop``,
    the tick that shows the last frame ends the run cleanly: a file of N frames gives
    exactly N ticks.  With ``loop`` the video restarts and ``frame`` restarts at 0.
    """

    path = Parameter(default="", doc="video file (relative to the current directory); '' = use camera")
    camera = Parameter(default=-1, doc="camera index for cv2.VideoCapture (-1 = not used)")
    loop = Parameter(default=False, doc="restart the file at its end instead of ending the run")
    width = Parameter(default=0, min=0,
                      doc="output width, pixels (0 = the video's own; only height set: keep the aspect ratio)",
                      unit="px")
    height = Parameter(default=0, min=0,
                       doc="output height, pixels (0 = the video's own; only width set: keep the aspect ratio)",
                       unit="px")

    image = Output(shape=_image_shape, dtype="uint8", doc="the current frame, (height, width, 3) RGB")
    frame = Output(shape=(1,), doc="index of the frame shown (0-based; restarts at 0 when looping)")
    _index = State(doc="the frame shown next (its position in the file; restored by reading up to it)")
    _finished = State(doc="whether the file has ended")
    _bgr = Transient(doc="the frame read ahead (re-read from the file after a load)")
    _small = Transient(doc="scratch: the resized frame")
    _resize = Transient(doc="whether frames are resized (set again when a frame is read)")
    _pending = Transient(doc="the first frame, read when the graph is built (the read-ahead buffer after)")

    def init(self):
        _open(self)
        h, w = self.image.shape[:2]
        self._resize = self._pending.shape[:2] != (h, w)
        # Preallocated work buffers: the read-ahead BGR frame and, if resizing, the
        # resized BGR frame.
        self._bgr = self._pending
        self._small = np.empty((h, w, 3), np.uint8) if self._resize else None
        self._index = 0
        self._finished = False

    def tick(self):
        if self._finished:
            return                        # the run was asked to stop; keep the last frame
        self._show(self._bgr)
        self.frame[0] = self._index
        self._index += 1
        # Read one frame ahead, so the tick that shows the last frame is the one that stops.
        ok, frame = self._cap.read(self._bgr)
        if not ok and self.loop and self.path:
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, frame = self._cap.read(self._bgr)
            self._index = 0
        if not ok:
            self._finished = True
            self.request_stop(f"end of video {self._what}")
            return
        if frame is not self._bgr:        # OpenCV reallocated (a size change mid-stream)
            self._bgr = frame
            self._resize = frame.shape[:2] != self.image.shape[:2]
            if self._resize and self._small is None:
                self._small = np.empty(self.image.shape, np.uint8)

    def state_restored(self):
        """Open the file anew and read it frame by frame up to the frame shown next (exact,
        where seeking in a compressed video may not be); a camera has no position."""
        if self._finished or not self.path:
            return
        self._cap.release()
        self._cap = cv2.VideoCapture(self.path)
        ok, frame = self._cap.read(self._bgr)            # frame 0
        for _ in range(self._index):
            ok, frame = self._cap.read(self._bgr)
        if not ok or frame is not self._bgr:
            raise RuntimeError(f"cannot read {self._what} up to frame {self._index} again after loading the state")

    def _show(self, bgr):
        if self._resize:
            h, w = self.image.shape[:2]
            cv2.resize(bgr, (w, h), dst=self._small, interpolation=cv2.INTER_AREA)
            bgr = self._small
        cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB, dst=self.image)

    def close(self):
        cap = getattr(self, "_cap", None)
        if cap is not None:
            cap.release()
            self._cap = None
