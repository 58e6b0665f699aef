"""LastSeenTracker: the simplest baseline, holding each target where it was last seen."""
from __future__ import annotations

import numpy as np

from .tracker_ports import TargetTracker


class LastSeenTracker(TargetTracker):
    """Baseline tracker: a hidden target is predicted where it was last seen.

    What a system without any knowledge of the target can do (paper section 1).
    Same ports and visibility hysteresis as AttentiveTracker. certainty: the input
    certainty while visible, alpha**T while hidden (T = ticks since the last
    sighting). attention: the visible target closest to the current focus, else
    the last-seen place of the most recently hidden target (center if none was
    ever seen). expected_appearance = prediction; time_to_appearance = -1.
    """

    def track(self, targets):
        np.copyto(self.prediction, targets.last_seen)    # = the detection while visible; center if never seen
        self.hidden_decay()
        np.copyto(self.expected_appearance, self.prediction)

    def attend_hidden(self, targets):
        k = self.most_recently_hidden()
        self.attention[...] = targets.center if k < 0 else targets.last_seen[k]
