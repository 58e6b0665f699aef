"""Localiser: the base class of the image trackers that end in clustering a mask.

ColorTracker and MotionTracker take an RGB image, mark target pixels in a mask and
leave the rest to :class:`~ikaros_py.modules.vision.clustering.ClusterTracker`: they
share the image input, the mask and the four tracker outputs, and the clustering
parameters, declared here once.  Image frame: pixels, x right, y down.
"""
from __future__ import annotations

from ikaros_py import Input, Module, Output, Parameter, State

from ..rules import paper, rules_parameter
from .clustering import ClusterTracker

__all__ = ["Localiser"]


def _slots_shape(module):
    """(max_targets, 2)"""
    return (_slot_count(module)[0], 2)


def _slot_count(module):
    """(max_targets,)"""
    n = module.max_targets
    if n < 1:
        raise module.parameter_error("max_targets", f"must be at least 1, got {n}")
    return (n,)


def _image_plane(module):
    """(H, W) of image"""
    return tuple(module.input_shape("image")[:2])


class Localiser(Module):
    """Base class: image in; a uint8 mask of marked pixels, clustered, out.

    A subclass fills ``self.mask`` (255 = marked) in its ``tick`` and then calls
    ``self._clusters.update(...)``; ``init_clusters()`` (from its ``init``) sets up the
    clustering with these parameters and writes the initial outputs.  A subclass may
    redeclare ``mask`` (its doc) or ``merge_distance`` (its default).
    """

    image = Input(shape=(None, None, 3), dtype="uint8", doc="RGB image (H, W, 3), row 0 at the top")

    min_area = Parameter(default=20, min=0, doc="pixels: smaller clusters are ignored (specks, noise)", unit="pixels")
    merge_distance = Parameter(default=0.0, min=0.0,
                               doc="pixels: clusters whose bounding boxes are at most this far apart are one "
                                   "target (its pieces); 0 = off, every connected component is a cluster", unit="px")
    expected_area = Parameter(default=0.0, min=0.0, doc="pixels: area of a fully visible target, for certainty; "
                                                        "0 = automatic, from the recent areas (area_window, "
                                                        "area_quantile)", unit="pixels")
    rules = rules_parameter()
    area_window = Parameter(default=50, min=0, default_when=paper(0),
                            doc="frames (with a cluster): with expected_area 0, the expected area is a quantile "
                                "of the largest cluster's area over this many recent frames, so a cut or a "
                                "burst of camera motion is forgotten after them (at 25 frames/s, 2 s); 0 = the "
                                "largest area ever seen", unit="frames")
    area_quantile = Parameter(default=0.8, min=0.0, max=1.0,
                              doc="which quantile of the recent areas is the expected area (0.8: a target "
                                  "partly hidden in a fifth of the recent frames still counts as fully visible)")
    max_targets = Parameter(default=1, doc="number of target slots in positions/certainties (>= 1)")
    match_radius = Parameter(default=64.0, min=0.0, doc="pixels: a cluster farther than this from a tracked "
                                                        "target's last position is a new target (0 = any "
                                                        "distance); used when max_targets > 1", unit="px")

    position = Output(shape=(2,), doc="[x, y] pixels (image frame, x right, y down) of the largest cluster's "
                                      "centroid; the last position while nothing is found (initially the "
                                      "image centre)")
    certainty = Output(shape=(1,), doc="largest cluster's area / expected_area, saturating at 1; 0 when no "
                                       "cluster is found")
    positions = Output(shape=_slots_shape, doc="multi-target: [x, y] pixels of the largest max_targets clusters, "
                                               "each kept in its slot by nearest previous position; a slot "
                                               "whose target vanished keeps its last position")
    certainties = Output(shape=_slot_count, doc="certainty of each slot of positions (0 for a vanished target)")
    mask = Output(shape=_image_plane, dtype="uint8", doc="255 = marked pixel: what is clustered")

    _clusters = State(doc="the clustering's memory: expected-area window, target slots (ClusterTracker)")

    def init_clusters(self) -> None:
        """Set up ``self._clusters`` for the image size and write the initial outputs.
        (max_targets >= 1 is checked by the shape rule of positions, before init.)"""
        h, w = self.mask.shape
        self._clusters = ClusterTracker((h, w), self.min_area, self.expected_area, self.max_targets,
                                        self.match_radius, self.merge_distance, self.area_window,
                                        self.area_quantile)
        self._clusters.reset_outputs(self.position, self.certainty, self.positions, self.certainties)
