"""Spatial clustering of a binary mask: the last localisation step of both trackers.

ColorTracker (target-colour pixels) and MotionTracker (changed pixels) end the same way
(paper section 2.1): group the marked pixels of a uint8 mask into connected clusters,
take the largest as the target, and code how sure the detection is as a certainty in
[0, 1].  This file holds that shared step:

* :func:`find_clusters` - connected components (8-connectivity) with area and centroid,
  optionally merging clusters whose bounding boxes nearly touch (one target seen as
  several pieces: the two edges of a moving object in a frame difference, a car
  behind a pole);
* :class:`SlotKeeper` - the multi-target variant: up to ``max_targets`` clusters, each
  keeping its output slot from frame to frame by nearest previous position;
* :class:`ClusterTracker` - both of the above plus the certainty rule, writing a
  tracker's outputs in place;
The ports and parameters the two tracker modules declare alike are their base class,
:class:`~ikaros_py.modules.vision.localiser.Localiser`.

Coordinates are pixels in the image frame: x to the right (column), y down (row), the
centre of pixel (row i, column j) at (x, y) = (j, i), as OpenCV reports centroids.
Areas are pixel counts.
"""
from __future__ import annotations

import cv2
import numpy as np

from ikaros_py import State, Transient


# Grana's BBDT labelling: measured on 640x480 masks with one OpenCV thread (OpenCV 5.1),
# connectedComponentsWithStats takes ~0.55 ms with BBDT against ~1.55 ms with the default
# (Spaghetti), whose statistics pass is slow.  The clusters are the same (numbered
# differently, which the sorting by area below makes irrelevant).
CCL_ALGORITHM = cv2.CCL_BBDT

_has_nonzero = getattr(cv2, "hasNonZero", None) or (lambda m: cv2.countNonZero(m) > 0)
_NO_AREAS = np.zeros(0, np.int64)
_NO_CENTROIDS = np.zeros((0, 2), np.float64)


def find_clusters(mask: np.ndarray, min_area: int, labels: np.ndarray, merge_distance: float = 0.0):
    """The 8-connected clusters of the non-zero pixels of ``mask``, largest first.

    ``mask`` is (H, W) uint8; ``labels`` a preallocated int32 work buffer of at least
    H*W elements (its contents are scratch).  Returns ``(areas, centroids)``: areas (n,)
    in pixels and centroids (n, 2) as [x, y] pixels, sorted by decreasing area (equal areas
    in OpenCV's label order), only clusters of at least ``min_area`` pixels.

    With ``merge_distance`` > 0 (pixels), clusters of at least ``min_area`` pixels whose
    bounding boxes are at most that far apart (the larger of the horizontal and vertical
    gap between the boxes), directly or through other such clusters, become one cluster:
    areas add up, the centroid is the centroid of all their pixels.

    Only the bounding box of the marked pixels is labelled (found with one cheap pass);
    every cluster lies inside it, so the clusters are exactly those of the whole mask,
    and a mask with only a target in it costs a fraction of the full labelling.
    """
    if not _has_nonzero(mask):
        return _NO_AREAS, _NO_CENTROIDS
    x, y, w, h = cv2.boundingRect(mask)
    # BBDT labels 2x2 blocks; with an odd width or height its statistics pass is 2-3x
    # slower (measured), so widen the box to even sides where the mask allows.
    x, w = _even_span(x, w, mask.shape[1])
    y, h = _even_span(y, h, mask.shape[0])
    roi_labels = labels[: w * h].reshape(h, w)   # contiguous, no allocation
    n, _, stats, centroids = cv2.connectedComponentsWithStatsWithAlgorithm(
        mask[y:y + h, x:x + w], 8, cv2.CV_32S, CCL_ALGORITHM, labels=roi_labels)
    areas = stats[1:, cv2.CC_STAT_AREA]          # row 0 is the background
    keep = np.flatnonzero(areas >= min_area)
    if keep.size == 0:
        return _NO_AREAS, _NO_CENTROIDS
    kept_areas = areas[keep].astype(np.int64)
    centres = centroids[1:][keep]
    if merge_distance > 0 and keep.size > 1:
        kept_areas, centres = _merge_near(stats[1:][keep], kept_areas, centres, merge_distance)
    order = np.argsort(-kept_areas, kind="stable")
    centres = centres[order]
    centres[:, 0] += x
    centres[:, 1] += y
    return kept_areas[order], centres


def _merge_near(stats, areas, centres, distance):
    """Merge clusters (rows of OpenCV stats, areas, centroids) with boxes <= distance apart."""
    left = stats[:, cv2.CC_STAT_LEFT]
    top = stats[:, cv2.CC_STAT_TOP]
    right = left + stats[:, cv2.CC_STAT_WIDTH]             # exclusive
    bottom = top + stats[:, cv2.CC_STAT_HEIGHT]
    # Empty columns (rows) between two boxes; negative where they overlap.
    gap_x = np.maximum(left[:, None] - right[None, :], left[None, :] - right[:, None])
    gap_y = np.maximum(top[:, None] - bottom[None, :], top[None, :] - bottom[:, None])
    near = np.maximum(gap_x, gap_y) <= distance
    k = len(areas)
    root = list(range(k))                                   # union-find over near pairs

    def find(i):
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i

    for i, j in zip(*np.nonzero(np.triu(near, 1))):
        ri, rj = find(int(i)), find(int(j))
        if ri != rj:
            root[max(ri, rj)] = min(ri, rj)
    group = np.array([find(i) for i in range(k)])
    if np.all(group == np.arange(k)):
        return areas, centres
    ids, group = np.unique(group, return_inverse=True)
    merged_areas = np.bincount(group, weights=areas, minlength=len(ids))
    merged = np.empty((len(ids), 2))
    merged[:, 0] = np.bincount(group, weights=areas * centres[:, 0], minlength=len(ids)) / merged_areas
    merged[:, 1] = np.bincount(group, weights=areas * centres[:, 1], minlength=len(ids)) / merged_areas
    return merged_areas.astype(np.int64), merged


def _even_span(start: int, length: int, size: int) -> tuple[int, int]:
    """Grow [start, start + length) by one pixel to an even length if it fits in size."""
    if length % 2:
        if start + length < size:
            length += 1
        elif start > 0:
            start -= 1
            length += 1
    return start, length


class SlotKeeper:
    """Keeps up to ``n`` targets in fixed output slots by nearest previous position.

    Each frame gets at most ``n`` cluster centroids (pixels, largest cluster first):

    1. clusters are matched to the slots that held a target in the previous frame,
       nearest pair first (greedy on the tiny distance matrix), if no farther apart
       than ``match_radius`` pixels (0 = any distance);
    2. each remaining cluster, largest first, takes a free slot, in this order: a slot
       whose target vanished within ``match_radius`` of the cluster (the target is back:
       nearest first); a never-used slot; a slot whose target vanished farther away
       (nearest first); only when none is left, an unmatched slot that was tracking
       something in the previous frame (nearest first).

    A slot that gets no cluster keeps its last position with certainty 0.
    """

    pos = State(doc="(n, 2) each slot's last position, pixels")
    active = State(doc="(n,) held a target in the previous frame")
    used = State(doc="(n,) ever held a target")

    def __init__(self, n: int, match_radius: float, start: np.ndarray):
        self.n = int(n)
        self.match_radius = float(match_radius)
        self.pos = np.tile(np.asarray(start, np.float64), (self.n, 1))   # (n, 2) [x, y] pixels
        self.active = np.zeros(self.n, bool)   # held a target in the previous frame
        self.used = np.zeros(self.n, bool)     # ever held a target

    def assign(self, centroids: np.ndarray) -> list[int]:
        """Slot index of each of ``centroids`` (k <= n rows, largest cluster first); updates
        the slots' last positions and states."""
        k, n = len(centroids), self.n
        slot_of = [-1] * k
        if k == 0:
            self.active[:] = False
            return slot_of
        if n == 1:
            slot_of[0] = 0
        else:
            diff = centroids[:, None, :] - self.pos[None, :, :]
            dist = np.sqrt((diff * diff).sum(axis=2))            # (k, n) pixels
            taken = [False] * n
            radius = self.match_radius if self.match_radius > 0 else np.inf
            pairs = sorted((dist[i, j], i, j) for i in range(k) for j in range(n)
                           if self.active[j] and dist[i, j] <= radius)
            for _, i, j in pairs:
                if slot_of[i] < 0 and not taken[j]:
                    slot_of[i], taken[j] = j, True
            for i in range(k):
                if slot_of[i] < 0:
                    j = min((j for j in range(n) if not taken[j]),
                            key=lambda j: (self._preference(j, dist[i, j], radius), dist[i, j], j))
                    slot_of[i], taken[j] = j, True
        self.active[:] = False
        for i, j in enumerate(slot_of):
            self.pos[j] = centroids[i]
            self.active[j] = self.used[j] = True
        return slot_of

    def _preference(self, j: int, dist: float, radius: float) -> int:
        """Rank of free slot j for an unmatched cluster at ``dist`` pixels (lower first)."""
        if self.active[j]:
            return 3
        if not self.used[j]:
            return 1
        return 0 if dist <= radius else 2


class ClusterTracker:
    """Mask -> clusters -> the tracker outputs (best target and target slots), in place.

    ``image_shape`` is (H, W).  ``expected_area`` (pixels) is the area of a fully
    visible target; 0 means automatic (below).  A cluster's certainty is its area /
    expected area, saturating at 1, so a target sliding into a tunnel fades out
    gradually instead of switching off.

    Automatic expected area: the ``area_quantile`` quantile of the largest cluster's
    area over the last ``area_window`` frames that had a cluster.  A robust statistic
    of recent areas: a cut or a burst of camera motion (one frame of change all over
    the image) is outvoted and forgotten after ``area_window`` detections, where
    the largest area ever seen would set the scale for the rest of the video.
    ``area_window`` 0: the largest area seen so far (the earlier rule).
    """

    largest_seen = State(doc="the largest cluster area seen, pixels")
    _areas = State(doc="ring of recent largest areas, pixels")
    _n_areas = State(doc="areas taken in so far")
    slots = State(doc="the target slots (SlotKeeper)")
    _sorted, _labels = Transient(doc="scratch"), Transient(doc="scratch")

    def __init__(self, image_shape, min_area: int, expected_area: float, max_targets: int,
                 match_radius: float, merge_distance: float = 0.0, area_window: int = 0,
                 area_quantile: float = 0.8):
        h, w = int(image_shape[0]), int(image_shape[1])
        self.centre = np.array([(w - 1) / 2.0, (h - 1) / 2.0])  # image centre, [x, y] pixels
        self.min_area = int(min_area)
        self.merge_distance = float(merge_distance)
        self.expected_area = float(expected_area)
        self.largest_seen = 0                                     # pixels (automatic mode)
        self.area_window = int(area_window)
        self._areas = np.zeros(max(self.area_window, 1))          # ring of recent largest areas
        self._sorted = np.zeros_like(self._areas)                 # scratch for the quantile
        self._n_areas = 0
        self._quantile = float(area_quantile)
        self.max_targets = int(max_targets)
        self.slots = SlotKeeper(max_targets, match_radius, self.centre)
        self._labels = np.empty(h * w, np.int32)                  # labelling scratch

    def reset_outputs(self, position, certainty, positions, certainties) -> None:
        """Initial outputs: every position at the image centre, certainty 0."""
        position[...] = self.centre
        positions[...] = self.centre
        certainty[...] = 0.0
        certainties[...] = 0.0

    def update(self, mask, position, certainty, positions, certainties) -> None:
        """Cluster ``mask`` and write the four outputs (shapes (2,), (1,), (n, 2), (n,))."""
        areas, centroids = find_clusters(mask, self.min_area, self._labels, self.merge_distance)
        areas, centroids = areas[: self.max_targets], centroids[: self.max_targets]
        if areas.size:
            self.largest_seen = max(self.largest_seen, int(areas[0]))
            expected = self.expected_area if self.expected_area > 0 else self.automatic_area(areas[0])
            certs = np.minimum(areas / expected, 1.0)
            position[...] = centroids[0]
            certainty[0] = certs[0]
        else:
            certs = areas
            certainty[0] = 0.0          # position holds the last value
        self.write_slots(centroids, certs, positions, certainties)

    def automatic_area(self, area: float) -> float:
        """Take in this frame's largest area; the expected area (pixels) of the automatic mode."""
        if self.area_window <= 0:
            return float(self.largest_seen)
        w = self.area_window
        self._areas[self._n_areas % w] = area
        self._n_areas += 1
        n = min(self._n_areas, w)
        part = self._sorted[:n]
        np.copyto(part, self._areas[:n])
        k = min(int(self._quantile * (n - 1) + 0.5), n - 1)      # nearest-rank quantile
        part.partition(k)                                          # in place: no allocation
        return max(float(part[k]), 1.0)

    def nothing_found(self, certainty, positions, certainties) -> None:
        """A frame without detections (e.g. no previous frame yet): certainties 0."""
        certainty[0] = 0.0
        self.write_slots(_NO_CENTROIDS, _NO_AREAS, positions, certainties)

    def write_slots(self, centroids, certs, positions, certainties) -> None:
        slot_of = self.slots.assign(centroids)
        certainties[...] = 0.0
        for i, j in enumerate(slot_of):
            certainties[j] = certs[i]
        positions[...] = self.slots.pos


# -- the ports and parameters both trackers declare -------------------------------------
